"""The cip-bt command: help, error paths, and the subcommands on a shipped graph."""

from __future__ import annotations

import hashlib
import io
import re
import shutil
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import cip_bt
from cip_bt.cli import EXIT_ERROR, EXIT_OK, build_parser, main
from cip_bt.data import shipped_tree, shipped_trees
from cip_bt.graph import TaskGraph
from cip_bt.sim.config import DEFAULT_ROBOT

ROOT = Path(__file__).resolve().parents[1]
BOX_SORTING = shipped_tree("box-sorting")


def cli(*args: str, stdin: str | None = None, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cip_bt.cli", *args],
        capture_output=True,
        text=True,
        input=stdin,
        cwd=cwd,
        timeout=600,
    )


def test_version_is_the_packages(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out == f"cip-bt {cip_bt.__version__}\n"
    assert cip_bt.__version__ == version("cip-bt")  # one source: pyproject reads it


def test_trees_lists_the_shipped_graphs(capsys):
    assert main(["trees"]) == EXIT_OK
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(shipped_trees())
    assert {"box-sorting", "reorientation", "contact-sorting"} <= set(shipped_trees())
    assert lines[0].split()[1] == str(BOX_SORTING)


def test_a_shipped_graph_is_named_by_its_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no folder box-sorting here
    assert main(["render", "box-sorting", "--out", str(tmp_path / "pictures")]) == EXIT_OK
    assert (tmp_path / "pictures" / "task_graph.dot").exists()
    # without --out the pictures go to out/NAME, and the name still means the shipped graph
    assert main(["render", "box-sorting"]) == EXIT_OK
    assert (tmp_path / "out" / "box-sorting" / "task_graph.dot").exists()
    assert not (tmp_path / "box-sorting").exists()
    assert main(["render", "box-sorting"]) == EXIT_OK


def test_a_folder_wins_over_a_shipped_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "box-sorting").mkdir()  # an empty folder of that name: it is what is meant
    assert main(["render", "box-sorting"]) == EXIT_ERROR
    assert "box-sorting/graph.yaml" in capsys.readouterr().err


@pytest.mark.parametrize(
    "command", ["demo", "teach", "run", "render", "trees", "study", "evaluate"]
)
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as done:
        build_parser().parse_args([command, "--help"])
    assert done.value.code == 0
    assert "usage: cip-bt " + command in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["run", "no/such/graph", "--scene", "box-sorting", "--condition", "wide-light"],
            "no graph folder at no/such/graph, and no shipped task graph of that name "
            "(shipped: box-sorting, colour-sorting, contact-sorting, reorientation)",
        ),
        (
            ["run", str(BOX_SORTING), "--scene", "kitchen", "--condition", "wide-light"],
            "unknown scene 'kitchen'; valid scenes: box-sorting, reorientation, contact-sorting",
        ),
        (
            ["run", str(BOX_SORTING), "--scene", "box-sorting", "--condition", "round"],
            "unknown condition 'round' for scene box-sorting; valid conditions: wide-light",
        ),
        (["render", "no/such/graph"], "no graph folder at no/such/graph"),
        (["teach", "--scene", "kitchen"], "unknown scene 'kitchen'"),
    ],
)
def test_errors_are_one_clear_line(args, message, capsys):
    assert main(args) == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert message in err


def test_a_broken_graph_file_is_one_line(tmp_path, capsys):
    (tmp_path / "graph.yaml").write_text("schema_version: 7\n")
    (tmp_path / "models.npz").write_bytes(b"")
    assert main(["render", str(tmp_path)]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "schema_version 7 is not known" in err and err.count("\n") == 1


# a schema 1 folder (graph.yaml with models_sha256, models.npz), as the first saves wrote
SCHEMA1 = Path(__file__).parent / "data" / "schema1-box-sorting"


def _copy_graph(tmp_path) -> Path:
    folder = tmp_path / "graph"
    shutil.copytree(SCHEMA1, folder)
    return folder


def _set_models(folder: Path, data: bytes) -> None:
    # models.npz replaced, with a matching checksum, so the archive itself is read
    (folder / "models.npz").write_bytes(data)
    text = (folder / "graph.yaml").read_text(encoding="utf-8")
    digest = hashlib.sha256(data).hexdigest()
    text = re.sub(r"models_sha256: \w+", f"models_sha256: {digest}", text)
    (folder / "graph.yaml").write_text(text, encoding="utf-8")


def _one_line_error(args, capsys) -> str:
    assert main(args) == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_a_graph_yaml_that_is_not_utf8_is_named(tmp_path, capsys):
    folder = _copy_graph(tmp_path)
    (folder / "graph.yaml").write_bytes(b"name: \xff\xfe box\n")
    err = _one_line_error(["render", str(folder)], capsys)
    assert f"{folder / 'graph.yaml'}: " in err and "UTF-8" in err


def test_a_models_npz_from_another_save_is_named(tmp_path, capsys):
    folder = _copy_graph(tmp_path)
    other = next((SCHEMA1.parent / "schema2-reach").glob("models-*.npz"))
    shutil.copy(other, folder / "models.npz")
    err = _one_line_error(["render", str(folder)], capsys)
    assert f"{folder / 'models.npz'}: " in err


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_a_corrupt_models_npz_is_named(tmp_path, capsys, damage):
    folder = _copy_graph(tmp_path)
    data = (folder / "models.npz").read_bytes()
    _set_models(folder, data[: len(data) // 2] if damage == "truncated" else b"\x00" * 64)
    err = _one_line_error(["render", str(folder)], capsys)
    assert f"{folder / 'models.npz'}: " in err


@pytest.mark.parametrize("command", ["run", "teach"])
def test_a_bad_robot_file_is_named_with_its_field(tmp_path, capsys, command):
    robot = tmp_path / "robot.yaml"
    text = DEFAULT_ROBOT.read_text(encoding="utf-8")
    robot.write_text(text.replace("time_step: 0.001", "time_step: 10.0"), encoding="utf-8")
    args = {
        "run": ["run", "box-sorting", "--scene", "box-sorting", "--condition", "wide-light"],
        "teach": ["teach", "--scene", "box-sorting", "--out", str(tmp_path / "out")],
    }[command]
    err = _one_line_error([*args, "--robot", str(robot)], capsys)
    assert f"{robot}: physics.time_step: expected a finite number in [0.0001, 0.01]" in err
    assert not (tmp_path / "out").exists()


def test_a_missing_robot_file_is_named(tmp_path, capsys):
    robot = tmp_path / "none.yaml"
    args = ["run", "box-sorting", "--scene", "box-sorting", "--condition", "wide-light"]
    err = _one_line_error([*args, "--robot", str(robot)], capsys)
    assert f"{robot}: no such robot description" in err


def test_render_writes_the_pictures(tmp_path, capsys):
    assert main(["render", str(BOX_SORTING), "--out", str(tmp_path)]) == EXIT_OK
    for name in ("task_graph.svg", "task_graph.png", "behaviour_tree.svg", "behaviour_tree.dot"):
        assert (tmp_path / name).exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("graph", "condition", "branch"),
    [(str(BOX_SORTING), "small-heavy", "s2"), ("box-sorting", "wide-light", "s1B")],
)
def test_run_executes_the_shipped_box_sorting_graph(tmp_path, graph, condition, branch):
    done = cli(
        "run",
        graph,
        "--scene",
        "box-sorting",
        "--condition",
        condition,
        "--robot",
        str(DEFAULT_ROBOT),
        cwd=tmp_path,
    )
    assert done.returncode == EXIT_OK, done.stderr
    assert f"ds1 -> {branch}" in done.stdout and "goal reached" in done.stdout


@pytest.mark.slow
def test_teach_dialog_through_standard_input(tmp_path):
    # run the heavy box, answer "refine automatically", run it again, quit
    answers = "wide-heavy\na\nwide-heavy\nq\n"
    done = cli("teach", "--scene", "box-sorting", "--out", str(tmp_path), stdin=answers)
    assert done.returncode == EXIT_OK, done.stderr
    out = done.stdout
    assert "The robot stopped: anomaly in action s1" in out
    assert "caused by the wrench" in out
    assert "refined with the robot's completion" in out
    assert "wide-heavy: task success" in out
    assert (tmp_path / "graph" / "graph.yaml").exists()
    assert (tmp_path / "task_graph.dot").exists()


def _first_graph(folder: Path) -> TaskGraph:
    graph = TaskGraph.load(folder)
    assert list(graph.actions) == ["s1"] and graph.revision == 1
    return graph


@pytest.mark.slow
def test_teach_saves_when_the_input_ends(tmp_path):
    # standard input ends after the first demonstration: what was taught is kept
    done = cli("teach", "--scene", "box-sorting", "--out", str(tmp_path), stdin="")
    assert done.returncode == EXIT_OK, done.stderr
    assert "graph revision 1: created s1" in done.stdout
    assert f"the input ended; saving what was taught to {tmp_path / 'graph'}" in done.stderr
    assert f"saved to {tmp_path / 'graph'}" in done.stdout
    _first_graph(tmp_path / "graph")


class _CtrlC(io.StringIO):
    """Standard input whose person presses Ctrl-C at the first question."""

    def readline(self, *args):
        raise KeyboardInterrupt


@pytest.mark.slow
def test_teach_saves_on_ctrl_c(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdin", _CtrlC())
    assert main(["teach", "--scene", "box-sorting", "--out", str(tmp_path)]) == EXIT_ERROR
    captured = capsys.readouterr()
    assert f"interrupted; saving what was taught to {tmp_path / 'graph'}" in captured.err
    assert f"saved to {tmp_path / 'graph'}" in captured.out
    _first_graph(tmp_path / "graph")
