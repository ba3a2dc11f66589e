"""mypy finds no error in any package of cip_bt (configured in pyproject.toml, [tool.mypy])."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_mypy_finds_no_error_in_cip_bt(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path), "cip_bt"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if "No module named mypy" in result.stderr:
        pytest.fail("mypy is missing: install the dev extra (scripts/setup-env.sh)")
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.startswith("Success: no issues found")
    checked = int(result.stdout.split(" in ")[1].split()[0])
    assert checked == len(list((ROOT / "cip_bt").rglob("*.py")))  # every module
