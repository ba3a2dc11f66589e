"""The package's top-level names."""

from __future__ import annotations

import subprocess
import sys

import pytest

import cip_bt


@pytest.mark.parametrize("name", [n for n in cip_bt.__all__ if n != "make_world"])
def test_top_level_names_resolve(name):
    assert getattr(cip_bt, name).__name__ == name


def test_unknown_name_raises():
    with pytest.raises(AttributeError, match="no attribute 'Nothing'"):
        cip_bt.Nothing  # noqa: B018


def test_import_is_cheap():
    code = "import sys, cip_bt; print('pybullet' in sys.modules, 'py_trees' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
