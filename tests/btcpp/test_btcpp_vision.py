"""A graph taught with a camera runs alike in py_trees, BehaviorTree.CPP and from its XML."""

from __future__ import annotations

import pytest

pytest.importorskip("behaviortreepy")

from cip_bt.btcpp.compare import run_btcpp, run_from_xml, run_py_trees  # noqa: E402
from cip_bt.data import shipped_tree  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.testing import FakeRobot  # noqa: E402

SEEN = {"red": ((0.728, 0.136), "s1B"), "blue": ((0.125, 0.207), "s2")}


@pytest.mark.parametrize("colour", SEEN)
def test_the_vision_decision_is_the_same_in_every_runtime(colour):
    graph = TaskGraph.load(shipped_tree("colour-sorting"))
    (cr, cg), branch = SEEN[colour]
    outcomes = []
    for run in (run_py_trees, run_btcpp, run_from_xml):
        robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
        robot.override("cr", cr).override("cg", cg)
        outcomes.append(run(graph, robot, step=robot.step))
    assert {o.status for o in outcomes} == {"SUCCESS"}
    assert {o.path for o in outcomes} == {(branch,)}
    assert len({o.ticks for o in outcomes}) == 1
