"""mypy finds no error in cip_bt.web even with untyped definitions disallowed (the rest
of cip_bt, checked by tests/test_types.py, is followed silently)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_mypy_finds_no_error_in_the_web_app(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--follow-imports=silent", "--disallow-untyped-defs",
         "--cache-dir",
         str(tmp_path), "cip_bt/web"],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.startswith("Success: no issues found")
