"""The box-sorting experiment of Sect. 5, end to end in simulation (slow)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from cip_bt.demo import CONDITIONS, run_demo
from cip_bt.graph import TaskGraph
from cip_bt.sim import make_world
from cip_bt.task_tree import TaskTree
from cip_bt.teaching import execute

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return run_demo(out=out, seed=0, echo=None), out


def test_graph_has_one_gripper_decision_between_s1a_s1b_and_s2(demo):
    result, _ = demo
    graph = result.graph
    (decision,) = graph.decisions
    assert decision.modality == "gripper" and decision.split_action == "s1"
    assert set(graph.actions) == {"s1A", "s1B", "s2"}
    assert sorted(graph.paths()) == [["s1A", "s1B"], ["s1A", "s2"]]


def test_the_teaching_went_as_in_the_paper(demo):
    result, _ = demo
    log = result.session.log
    anomalies = [e.data for e in log.of("anomaly")]
    choices = [e.data["choice"] for e in log.of("choice")]
    # a heavy wide box: wrench, refined by the robot; a small box: gripper, extended
    assert anomalies[0]["modality"] == "wrench" and choices[0] == "refine_auto"
    assert anomalies[1]["modality"] == "gripper" and choices[1] == "extend"
    assert all(a["t_thresh"] < a["t_anomaly"] for a in anomalies)
    # the initial demonstration and the new action's: the robot did the rest
    assert log.count("demonstration") == 2
    assert log.count("edit") == 1 + len(choices)


def test_all_four_boxes_are_sorted_without_anomaly(demo):
    result, _ = demo
    assert [e.condition for e in result.evaluation] == list(CONDITIONS)
    for execution in result.evaluation:
        assert execution.success, execution.describe()
        assert execution.anomaly is None and execution.fault is None
        branch = "s1B" if execution.condition.startswith("wide") else "s2"
        assert execution.path == [branch]


def test_refinement_widened_sigma_fz_so_both_weights_pass(demo):
    result, _ = demo
    sigma = result.sigma_fz()
    # two light boxes encode little more than the 1 N floor; a third trial with a box
    # 4.9 N heavier spreads f_z by about 2.3 N more (Fig. 6g)
    assert sigma["s1 as first encoded"] < 1.5
    assert sigma["s1B"] > 2.0 * sigma["s1 as first encoded"]
    assert result.graph.action("s1B").origin == "split"
    assert len(result.graph.action("s1B").model.trials) == 3


def test_saved_graph_reloads_and_decides_the_same(demo):
    result, out = demo
    loaded = TaskGraph.load(out / "graph")
    for condition in ("wide-heavy", "small-light"):
        decisions = []
        for graph in (result.graph, loaded):
            with make_world("box-sorting", condition=condition, seed=99) as world:
                run = execute(TaskTree(graph, world.robot), world)
            decisions.append([d.to_dict() for d in run.decisions])
            assert run.success
        assert decisions[0] == decisions[1]


def test_outputs_are_written(demo):
    result, out = demo
    listed = [Path(f) for files in result.files.values() for f in files]
    assert all(path.is_file() for path in listed)
    graph = sorted(Path(f).name for f in result.files["graph"])
    assert graph[0] == "graph.yaml" and re.fullmatch(r"models-[0-9a-f]+\.npz", graph[1])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all_succeeded"] is True
    assert set(summary["final_evaluation"]) == set(CONDITIONS)
    assert summary["decision_states"][0]["modality"] == "gripper"
    assert summary["demonstrations_asked"] == 2
    for name in ("task_graph", "behaviour_tree"):
        for suffix in (".dot", ".svg", ".png"):
            assert (out / f"{name}{suffix}").stat().st_size > 0
    plots = sorted(p.name for p in (out / "plots").iterdir())
    assert "action_s1B.png" in plots and "action_s1_first.png" in plots
    assert any(p.startswith("anomaly_") and "gripper" in p for p in plots)


def test_the_same_seed_gives_the_same_session(demo, tmp_path):
    result, _ = demo
    again = run_demo(seed=0, echo=None)
    for name, action in result.graph.actions.items():
        assert np.array_equal(again.graph.action(name).model.mean, action.model.mean)
    assert [e.text for e in again.session.log.entries] == [
        e.text for e in result.session.log.entries
    ]
