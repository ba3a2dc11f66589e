"""The examples run as users would run them."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_embed_in_host_tree(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["embed_in_host_tree.py"])
    module = runpy.run_path(str(EXAMPLES / "embed_in_host_tree.py"), run_name="example")
    assert module["main"]([]) == 0
    out = capsys.readouterr().out
    assert "wide: host SUCCESS" in out and "ds1 -> s1B" in out
    assert "small: host SUCCESS" in out and "ds1 -> s2" in out
