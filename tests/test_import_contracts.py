"""The layering declared in pyproject.toml ([tool.importlinter]) holds: ``lint-imports``
keeps every contract, and it does see imports made inside functions and for types."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: import-linter brings tomli
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")


def lint_imports(cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    if not LINT_IMPORTS.is_file():
        pytest.fail(f"{LINT_IMPORTS} is missing: install the dev extra (scripts/setup-env.sh)")
    return subprocess.run(
        [str(LINT_IMPORTS), "--no-cache", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONPATH": str(cwd)},
    )


def test_every_import_contract_is_kept():
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    names = [contract["name"] for contract in contracts["contracts"]]
    assert {c["type"] for c in contracts["contracts"]} >= {
        "layers",
        "forbidden",
        "acyclic_siblings",
    }
    result = lint_imports(ROOT)
    output = " ".join(result.stdout.split())  # lint-imports wraps long names
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"Contracts: {len(names)} kept, 0 broken." in output
    for name in names:
        assert f"{name} KEPT" in output or f"{name}KEPT" in output, name


def test_lint_imports_counts_deferred_and_type_checking_imports(tmp_path):
    package = tmp_path / "circled"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "low.py").write_text("def f():\n    from circled import high\n")
    (package / "high.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from circled import low\n"
    )
    (tmp_path / ".importlinter").write_text(
        "[importlinter]\nroot_package = circled\n\n"
        "[importlinter:contract:circles]\nname = No circles\ntype = acyclic_siblings\n"
        "ancestors =\n    circled\n\n"
        "[importlinter:contract:layers]\nname = High above low\ntype = layers\n"
        "layers =\n    circled.high\n    circled.low\n"
    )
    result = lint_imports(tmp_path)
    assert result.returncode == 1, result.stdout + result.stderr
    output = " ".join(result.stdout.split())
    assert "No circles BROKEN" in output and "High above low BROKEN" in output
    assert "circled.low -> circled.high" in output
