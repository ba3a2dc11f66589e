"""The demos beyond the paper, end to end in simulation (slow): box-sorting-3 teaches one
decision state with three branches, late-part a loop back through a merge node."""

from __future__ import annotations

import json

import pytest

from cip_bt.demo import PLANS, run_demo
from cip_bt.graph import DEFAULT_PARAMETERS, DEFAULT_RETRIES, TaskGraph
from cip_bt.sim import make_world
from cip_bt.task_tree import TaskTree
from cip_bt.teaching import execute

pytestmark = pytest.mark.slow

E = int(DEFAULT_PARAMETERS["consecutive"])


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    out = tmp_path_factory.mktemp("box-sorting-3")
    return run_demo(out=out, seed=0, echo=None, scene="box-sorting-3"), out


@pytest.fixture(scope="module")
def late(tmp_path_factory):
    out = tmp_path_factory.mktemp("late-part")
    return run_demo(out=out, seed=0, echo=None, scene="late-part"), out


def test_three_widths_make_one_decision_state_with_three_branches(three):
    result, _ = three
    graph = result.graph
    (decision,) = graph.decisions
    assert decision.modalities == ("gripper",) and decision.split_action == "s1"
    assert [a.name for a in graph.outgoing(decision.id)] == ["s1B", "s2", "s3"]
    assert graph.merges == [] and graph.back_edges == []
    branch = next(e for e in graph.edits if e.kind == "add_branch")
    assert branch.details["decision"] == decision.id and branch.details["action"] == "s3"
    assert branch.anomaly["t_thresh"] < E  # sensed before the branch moved on
    assert branch.anomaly["action"] in ("s1B", "s2")


def test_three_widths_are_sorted_each_by_its_own_branch(three):
    result, _ = three
    branches = {"wide": "s1B", "small": "s2", "medium": "s3"}
    assert [e.condition for e in result.evaluation] == list(PLANS["box-sorting-3"].conditions)
    for execution in result.evaluation:
        assert execution.success and execution.anomaly is None, execution.describe()
        assert execution.path == [branches[execution.condition.split("-")[0]]]
        (choice,) = execution.decisions
        others = [d for name, d in choice.distances.items() if name != choice.chosen]
        assert choice.distances[choice.chosen] < min(others)
    assert result.summary()["all_succeeded"]


def test_the_late_part_is_taught_as_a_loop_back_through_a_merge_node(late):
    result, _ = late
    graph = result.graph
    (merge,) = graph.merges
    (back,) = graph.back_edges
    assert merge.split_action == "s1A" and back.target == merge.id
    assert back.retries == DEFAULT_RETRIES and back.source == graph.decisions[0].id
    assert [a.name for a in graph.incoming(merge.id)] == ["s1AA", back.name]
    log = result.session.log
    (offer,) = [e.data for e in log.of("merge_offer")]
    assert offer["loop"] and offer["into"] == "s1A" and max(offer["ratios"].values()) <= 1.0
    assert [e.data["accept"] for e in log.of("merge_answer")] == [True]
    assert result.session.summary()["merges"] == 1


def test_the_late_part_is_found_on_the_next_try(late):
    result, _ = late
    by_condition = {e.condition: e for e in result.evaluation}
    on_time, late_run = by_condition["on-time"], by_condition["late"]
    assert on_time.success and on_time.path == ["s1B"] and on_time.retries == []
    assert late_run.success and late_run.path == [result.graph.back_edges[0].name, "s1B"]
    assert [(r.loop, r.retry) for r in late_run.retries] == [("m1", 1)]
    assert late_run.retry_limit is None and late_run.anomaly is None
    assert result.summary()["all_succeeded"]


def test_the_saved_loop_reloads_and_runs_the_same(late):
    result, out = late
    graph = TaskGraph.load(out / "graph")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["back_edges"][0]["retries"] == DEFAULT_RETRIES
    assert summary["merge_nodes"][0]["kind"] == "merge"
    with make_world("late-part", condition="late", seed=7) as world:
        runs = []
        for candidate in (result.graph, graph):
            world.reset("late", 7)
            execution = execute(TaskTree(candidate, world.robot), world)
            runs.append((execution.success, execution.path, execution.ticks))
    assert runs[0] == runs[1] and runs[0][0]
