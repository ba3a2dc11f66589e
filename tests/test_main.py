"""``python -m cip_bt`` is the ``cip-bt`` command."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import cip_bt

ROOT = Path(__file__).resolve().parents[1]


def test_python_m_cip_bt_is_the_command():
    done = subprocess.run(
        [sys.executable, "-m", "cip_bt", "--version"],
        cwd=tempfile.gettempdir(),
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"cip-bt {cip_bt.__version__}"


def test_importing_it_runs_nothing():
    done = subprocess.run(
        [sys.executable, "-c", "import cip_bt.__main__"],
        cwd=tempfile.gettempdir(),
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0 and done.stdout == "", done.stdout + done.stderr
