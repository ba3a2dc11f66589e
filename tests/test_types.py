"""mypy finds no error in the library (configured in pyproject.toml, [tool.mypy])."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "cip_bt"
NOT_LIBRARY = {"__main__", "cli", "demo", "evaluation", "sim", "study", "teaching"}
"""The command line (with ``python -m cip_bt``) and the experiments: checked by their own
tests, not by mypy."""


def library() -> list[str]:
    """The library's modules and packages, as paths for mypy."""
    entries = sorted(
        p for p in PACKAGE.iterdir() if p.suffix == ".py" or (p / "__init__.py").is_file()
    )
    return [str(p.relative_to(ROOT)) for p in entries if p.stem not in NOT_LIBRARY]


def test_the_library_is_what_it_should_be():
    found = library()
    for name in ("cip_bt/__init__.py", "cip_bt/graph", "cip_bt/learning", "cip_bt/btcpp"):
        assert name in found
    assert not any(Path(p).stem in NOT_LIBRARY for p in found)


def test_mypy_finds_no_error_in_the_library(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path), *library()],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if "No module named mypy" in result.stderr:
        pytest.fail("mypy is missing: install the dev extra (scripts/setup-env.sh)")
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.startswith("Success: no issues found")
