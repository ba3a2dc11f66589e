"""The package's top-level names."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import cip_bt


@pytest.mark.parametrize("name", cip_bt.__all__)
def test_top_level_names_resolve(name):
    assert getattr(cip_bt, name).__name__ == name


def test_the_records_and_every_error_are_exported_under_one_base():
    from cip_bt import errors

    assert {"AnomalyRecord", "FaultRecord", "DecisionRecord"} <= set(cip_bt.__all__)
    assert set(errors.__all__) <= set(cip_bt.__all__)
    for name in errors.__all__:
        kind = getattr(cip_bt, name)
        assert issubclass(kind, errors.CipBtError) or issubclass(kind, Warning), name
    assert issubclass(cip_bt.GraphFileError, cip_bt.GraphError)
    for name, builtin in [("GraphError", ValueError), ("SessionError", RuntimeError)]:
        assert issubclass(getattr(cip_bt, name), builtin)


def test_the_library_exports_nothing_of_the_simulation_or_the_experiments():
    modules = set(cip_bt._EXPORTS.values())
    assert all(m.split(".")[1] not in ("sim", "teaching", "study", "demo", "cli") for m in modules)
    assert "make_world" not in cip_bt.__all__


def test_the_package_is_typed():
    assert (Path(cip_bt.__file__).parent / "py.typed").is_file()


def test_unknown_name_raises():
    with pytest.raises(AttributeError, match="no attribute 'Nothing'"):
        cip_bt.Nothing  # noqa: B018


def test_import_is_cheap():
    code = "import sys, cip_bt; print('pybullet' in sys.modules, 'py_trees' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


ROOT = Path(__file__).resolve().parents[1]

_CHECK_INSTALLED = """
import sys
from pathlib import Path
import cip_bt
from cip_bt.data import shipped_tree
from cip_bt.graph import TaskGraph
from cip_bt.sim.config import DEFAULT_ROBOT, load_robot_config

site = Path(sys.argv[1]).resolve()
assert Path(cip_bt.__file__).resolve().is_relative_to(site), cip_bt.__file__
assert (Path(cip_bt.__file__).parent / "py.typed").is_file()
assert DEFAULT_ROBOT.resolve().is_relative_to(site), DEFAULT_ROBOT
config = load_robot_config()
graph = TaskGraph.load(shipped_tree("box-sorting"))
print(config.impedance.translational_stiffness, graph.name, len(graph.decisions))
"""


@pytest.mark.slow
def test_a_regular_install_finds_the_robot_and_the_shipped_trees(tmp_path):
    # build from a copy, so the build leaves the source tree as it is
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    for name in ("cip_bt", "robots", "trees"):  # robots/ and trees/ map into cip_bt.data
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    site = tmp_path / "site"
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site)]
    subprocess.run([*pip, str(source)], check=True, capture_output=True, timeout=600)
    shutil.rmtree(source)  # nothing may come from the sources from here on
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site)}

    def run(*args: str) -> str:
        done = subprocess.run(
            [sys.executable, *args],
            cwd=elsewhere,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    assert run("-m", "cip_bt.cli", "--version") == f"cip-bt {cip_bt.__version__}\n"
    assert run("-c", _CHECK_INSTALLED, str(site)).split() == ["1200.0", "box-sorting", "1"]
    listed = run("-m", "cip_bt.cli", "trees").split()
    assert listed[:2] == ["box-sorting", str(site / "cip_bt" / "data" / "trees" / "box-sorting")]
    run("-m", "cip_bt.cli", "render", "box-sorting", "--out", "pictures")
    assert (elsewhere / "pictures" / "task_graph.dot").exists()
