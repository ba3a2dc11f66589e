"""The scriptable cip-bt: run --json, render without a robot, scene warnings, datasets."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from py_trees.common import Status

from cip_bt.cli import EXIT_ERROR, EXIT_GOAL_NOT_REACHED, EXIT_OK, main, run_record
from cip_bt.data import shipped_tree
from cip_bt.graph import TaskGraph
from cip_bt.records import AnomalyRecord, DecisionRecord, FaultRecord
from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.teaching import Execution

ROOT = Path(__file__).resolve().parents[1]


def cli(*args: str, stdin: str | None = None, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cip_bt.cli", *args],
        capture_output=True,
        text=True,
        input=stdin,
        cwd=cwd,
        timeout=600,
    )


def test_run_record_holds_the_outcome_as_plain_values():
    graph = TaskGraph.load(shipped_tree("box-sorting"))
    anomaly = AnomalyRecord(
        "s1A",
        10,
        39,
        20,
        "wrench",
        {"pose": 0.5, "wrench": 2.0, "gripper": 0.1},
        np.zeros((40, 15)),
    )
    execution = Execution(
        condition="wide-heavy",
        seed=3,
        status=Status.FAILURE,
        success=False,
        ticks=40,
        anomaly=anomaly,
        fault=FaultRecord("track s1A", 39, "held", call="hold"),
        decisions=[DecisionRecord("ds1", "gripper", "s2", {"s1B": 2.0, "s2": 1.0}, (0.04, 0.0))],
    )
    record = run_record(execution, graph=graph, scene="box-sorting", wall_s=0.25, code=1)
    assert json.loads(json.dumps(record)) == record
    assert record["path"] == ["s2"] and record["success"] is False
    assert record["anomaly"] == anomaly.to_dict()
    assert record["fault"] == {"node": "track s1A", "step": 39, "reason": "held", "call": "hold"}
    assert record["duration"] == {"simulated_s": 0.8, "wall_s": 0.25}
    assert record["exit_code"] == 1 and record["status"] == "FAILURE"
    assert (record["graph"], record["revision"], record["seed"]) == ("box-sorting", 4, 3)


@pytest.mark.slow
def test_run_json_prints_one_object_and_keeps_the_exit_code(tmp_path):
    done = cli(
        "run",
        "box-sorting",
        "--scene",
        "box-sorting",
        "--condition",
        "small-heavy",
        "--json",
        cwd=tmp_path,
    )
    assert done.returncode == EXIT_OK, done.stderr
    record = json.loads(done.stdout)  # the whole of standard output is one object
    assert record["success"] is True and record["path"] == ["s2"]
    assert record["anomaly"] is None and record["fault"] is None
    assert record["duration"]["simulated_s"] == record["ticks"] / CONTROL_RATE_HZ
    assert record["duration"]["wall_s"] > 0 and record["exit_code"] == EXIT_OK
    assert "warning" not in done.stderr


@pytest.mark.slow
def test_a_graph_of_another_scene_warns_and_runs(tmp_path):
    done = cli(
        "run",
        "reorientation",
        "--scene",
        "box-sorting",
        "--condition",
        "wide-light",
        "--json",
        cwd=tmp_path,
    )
    assert (
        "warning: graph 'reorientation' was taught in scene 'reorientation', not in "
        "'box-sorting' (--scene)"
    ) in done.stderr
    record = json.loads(done.stdout)
    assert done.returncode == record["exit_code"] == EXIT_GOAL_NOT_REACHED
    assert record["success"] is False and record["anomaly"]["action"] == "s1A"


def test_render_needs_no_robot(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "cip_bt.testing", None)  # no FakeRobot to be had
    assert main(["render", "box-sorting", "--out", str(tmp_path)]) == EXIT_OK
    source = (tmp_path / "behaviour_tree.dot").read_text()
    for name in ("ds1", "guard s1A", "guard s1B", "guard s2", "end after s2"):
        assert name in source


def test_dataset_export_and_import_round_trip(tmp_path, capsys):
    pytest.importorskip("h5py")
    file = tmp_path / "box.h5"
    assert main(["dataset", "export", "box-sorting", str(file)]) == EXIT_OK
    out = capsys.readouterr().out
    assert out.startswith(f"wrote {file}: 9 demos of 3 actions (s1A 3, s1B 3, s2 3)")
    assert main(["dataset", "import", str(file), "--out", str(tmp_path / "graph")]) == EXIT_OK
    out = capsys.readouterr().out
    assert "  robot0_eef_quat (N, 4), order xyzw -> qw, qx, qy, qz" in out
    assert "restored exactly from the stored models and trials" in out
    shipped, imported = (
        TaskGraph.load(p) for p in (shipped_tree("box-sorting"), tmp_path / "graph")
    )
    for name, action in shipped.actions.items():
        for got, want in zip(imported.action(name).model.trials, action.model.trials, strict=True):
            assert np.array_equal(got, want)
    assert imported.edits == shipped.edits


def test_dataset_import_errors_are_one_line(tmp_path, capsys):
    h5py = pytest.importorskip("h5py")
    file = tmp_path / "lift.h5"
    with h5py.File(file, "w") as f:
        obs = f.create_group("data/demo_0/obs")
        obs["robot0_eef_pos"] = np.zeros((60, 3))
        obs["robot0_eef_quat"] = np.tile([0.0, 0.0, 0.0, 1.0], (60, 1))
    assert main(["dataset", "import", str(file), "--out", str(tmp_path / "g")]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"{file}: data/demo_0/obs: no key for fx..tz" in err
    args = ["dataset", "import", str(file), "--out", str(tmp_path / "g"), "--fill", "wrench"]
    assert main(args) == EXIT_ERROR
    assert "--fill 'wrench': expected NAME=NUMBER" in capsys.readouterr().err
    assert not (tmp_path / "g").exists()


def test_dataset_import_fills_only_when_asked(tmp_path, capsys):
    h5py = pytest.importorskip("h5py")
    from cip_bt.learning.synthetic import grasp

    trial = grasp(seed=0)
    file = tmp_path / "lift.h5"
    with h5py.File(file, "w") as f:
        obs = f.create_group("data/demo_0/obs")
        f["data"].attrs["env_args"] = json.dumps(
            {"env_name": "Lift", "env_type": 1, "env_kwargs": {}}
        )
        obs["robot0_eef_pos"] = trial[:, :3]
        obs["robot0_eef_quat"] = trial[:, [4, 5, 6, 3]]
        obs["robot0_gripper_qpos"] = np.stack([trial[:, 13] / 2, -trial[:, 13] / 2], axis=1)
    args = [
        "dataset",
        "import",
        str(file),
        "--out",
        str(tmp_path / "g"),
        "--rate",
        "50",
        "--fill",
        "wrench=0",
        "--fill",
        "h=-1",
    ]
    assert main(args) == EXIT_OK
    out = capsys.readouterr().out
    assert "  fx..tz: filled with 0 (fill wrench=0)" in out
    assert (
        "  robot0_gripper_qpos (N, 2), two finger positions -> g = qpos[:, 0] - qpos[:, 1]" in out
    )
    assert "encoded again: ActionModel.fit" in out
    assert TaskGraph.load(tmp_path / "g").paths() == [["s1"]]


@pytest.mark.slow
def test_teach_starts_from_the_recorded_demonstration(tmp_path):
    pytest.importorskip("h5py")
    from cip_bt.dataset import export_dataset, read_dataset

    file = export_dataset(TaskGraph.load(shipped_tree("box-sorting")), tmp_path / "box.h5")
    done = cli(
        "teach",
        "--scene",
        "box-sorting",
        "--from-dataset",
        str(file),
        "--out",
        str(tmp_path / "out"),
        stdin="q\n",
    )
    assert done.returncode == EXIT_OK, done.stderr
    assert f"the first demonstration is recorded from {file} (11.4 s)" in done.stdout
    assert "scripted demonstrator" not in done.stdout
    taught = TaskGraph.load(tmp_path / "out" / "graph").action("s1").model
    first = read_dataset(file).first_demonstration()
    assert taught.n_steps == len(first) == 568
    assert np.allclose(taught.trials[0], first, atol=1e-12)
    assert "warning" not in done.stderr


@pytest.mark.slow
def test_teach_warns_of_a_recording_from_another_scene(tmp_path):
    pytest.importorskip("h5py")
    from cip_bt.dataset import export_dataset

    file = export_dataset(TaskGraph.load(shipped_tree("box-sorting")), tmp_path / "box.h5")
    done = cli(
        "teach",
        "--scene",
        "reorientation",
        "--from-dataset",
        str(file),
        "--out",
        str(tmp_path / "out"),
        stdin="",
    )
    assert (
        f"warning: the recording {file} was taught in scene 'box-sorting', not in "
        "'reorientation' (--scene)"
    ) in done.stderr
    assert done.returncode == EXIT_OK, done.stderr


@pytest.mark.parametrize("action", ["export", "import"])
def test_dataset_actions_have_help(action, capsys):
    from cip_bt.cli import build_parser

    with pytest.raises(SystemExit) as done:
        build_parser().parse_args(["dataset", action, "--help"])
    assert done.value.code == 0
    assert f"usage: cip-bt dataset {action}" in capsys.readouterr().out
