"""The shipped box-sorting graph in BehaviorTree.CPP, in the simulated cell."""

from __future__ import annotations

import pytest

bt = pytest.importorskip("behaviortreepy")

from cip_bt.btcpp import register, to_xml  # noqa: E402
from cip_bt.sim import make_world  # noqa: E402
from cip_bt.task_tree import TaskTree  # noqa: E402
from cip_bt.teaching import execute  # noqa: E402
from cip_bt.teaching.execution import settle  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize(("condition", "branch"), [("wide-heavy", "s1B"), ("small-light", "s2")])
def test_simulated_box_sorting_decides_as_in_py_trees(box_graph, condition, branch):
    with make_world("box-sorting", condition=condition, seed=0) as world:
        reference = execute(TaskTree(box_graph, world.robot), world)
        world.reset(condition, seed=0)
        factory = bt.BehaviorTreeFactory()
        nodes = register(factory, box_graph, world.robot)
        tree = factory.create_tree_from_text(to_xml(box_graph))
        status, ticks = bt.NodeStatus.RUNNING, 0
        while status == bt.NodeStatus.RUNNING and ticks < 5000:
            status = tree.tick_once()
            ticks += 1
            if status == bt.NodeStatus.RUNNING:
                world.step()
        settle(world)
        success = world.success()
    assert reference.success and reference.path == [branch]
    assert status == bt.NodeStatus.SUCCESS and success
    assert [d.chosen for d in nodes.trace] == reference.path
    assert nodes.trace[0].distances == pytest.approx(reference.decisions[0].distances)
    assert ticks == reference.ticks
    assert nodes.anomaly is None and nodes.fault is None
