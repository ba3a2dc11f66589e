"""The wheel carries every package and the shipped files: robots/ and trees/ at the
repository's top are mapped into it as cip_bt.data's package data."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import tomllib

from cip_bt.data import ROBOTS_DIR, TREES_DIR, shipped_trees

ROOT = Path(__file__).resolve().parents[1]
IGNORED = shutil.ignore_patterns("__pycache__")
SETUPTOOLS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_of_cip_bt_is_listed_for_the_wheel():
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in ROOT.glob("cip_bt/**/__init__.py")
    }
    mapped = set(SETUPTOOLS["package-dir"])
    assert set(SETUPTOOLS["packages"]) == found | mapped
    assert {k: ROOT / v for k, v in SETUPTOOLS["package-dir"].items()} == {
        "cip_bt.data.robots": ROBOTS_DIR,
        "cip_bt.data.trees": TREES_DIR,
    }


def test_a_checkout_finds_the_shipped_files_at_its_top():
    assert ROBOTS_DIR == ROOT / "robots" and (ROBOTS_DIR / "panda.yaml").is_file()
    assert TREES_DIR == ROOT / "trees"
    assert sorted(shipped_trees()) == [
        "box-sorting",
        "colour-sorting",
        "contact-sorting",
        "reorientation",
    ]
    assert not (ROOT / "cip_bt" / "data" / "trees").exists()  # one copy


@pytest.mark.slow
def test_the_wheel_holds_the_robots_and_trees_once(tmp_path):
    source = tmp_path / "source"  # a copy: an in-tree build would leave build/ behind
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "cip_bt", "robots", "trees"):
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy
        copy(ROOT / name, source / name, **({"ignore": IGNORED} if name == "cip_bt" else {}))
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path), str(source)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    (wheel,) = tmp_path.glob("cip_bt-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "cip_bt/data/robots/panda.yaml" in names
    for name, folder in shipped_trees().items():
        for file in folder.iterdir():
            assert f"cip_bt/data/trees/{name}/{file.name}" in names
    assert not any(n.startswith(("robots/", "trees/")) for n in names)
    assert "cip_bt/graph/task_graph.py" in names and "cip_bt/py.typed" in names
