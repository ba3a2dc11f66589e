"""The cip-bt command: help, error paths, and the subcommands on a shipped graph."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from cip_bt.cli import EXIT_ERROR, EXIT_OK, build_parser, main

ROOT = Path(__file__).resolve().parents[1]
BOX_SORTING = ROOT / "cip_bt" / "data" / "trees" / "box-sorting"


def cli(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cip_bt.cli", *args],
        capture_output=True, text=True, input=stdin, cwd=ROOT, timeout=600,
    )


@pytest.mark.parametrize("command", ["demo", "teach", "run", "render", "study"])
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as done:
        build_parser().parse_args([command, "--help"])
    assert done.value.code == 0
    assert "usage: cip-bt " + command in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "no/such/graph", "--scene", "box-sorting", "--condition", "wide-light"],
         "no graph folder at no/such/graph"),
        (["run", str(BOX_SORTING), "--scene", "kitchen", "--condition", "wide-light"],
         "unknown scene 'kitchen'; valid scenes: box-sorting, reorientation, contact-sorting"),
        (["run", str(BOX_SORTING), "--scene", "box-sorting", "--condition", "round"],
         "unknown condition 'round' for scene box-sorting; valid conditions: wide-light"),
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


def test_render_writes_the_pictures(tmp_path, capsys):
    assert main(["render", str(BOX_SORTING), "--out", str(tmp_path)]) == EXIT_OK
    for name in ("task_graph.svg", "task_graph.png", "behaviour_tree.svg", "behaviour_tree.dot"):
        assert (tmp_path / name).exists()


@pytest.mark.slow
@pytest.mark.parametrize(("condition", "branch"), [("small-heavy", "s2"), ("wide-light", "s1B")])
def test_run_executes_the_shipped_box_sorting_graph(condition, branch):
    done = cli("run", str(BOX_SORTING), "--scene", "box-sorting", "--condition", condition)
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
