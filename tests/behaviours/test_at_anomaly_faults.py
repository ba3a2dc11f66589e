"""The policies' row of the fault matrix (tests/fault_matrix.py): a robot fault while a
policy moves the robot is contained: the branch fails, the robot is held once more, the
fault is on the board naming the policy, the policy's record says it stopped, and
nothing raises out of ``BehaviourTree.tick()``. A ``hold`` that raises at the anomaly
itself is a fault beside the anomaly: the policy does not move a robot whose hold
failed."""

from __future__ import annotations

import py_trees
import pytest
from fault_matrix import Misbehaving
from py_trees.common import Status
from status_table import ANOMALY_AT, push_down

from cip_bt.behaviours import TaskBoard, unique_namespace
from cip_bt.compiler import compile_tree
from cip_bt.graph import TaskGraph
from cip_bt.policies import NamedPose, TaskPolicies

IN_MOTION = ANOMALY_AT + 10
CELLS = [("measure", "raises"), ("measure", "nan"), ("measure", "shape"),
         ("command", "raises")]


@pytest.fixture()
def board():
    board = TaskBoard(unique_namespace("test/policy-faults"))
    yield board
    board.close()


def _tree(s1_model, robot, board, policy):
    chosen = TaskPolicies(default=policy, poses={"reject": NamedPose((0.3, 0.2, 0.15)),
                                                 "safe": NamedPose((0.2, 0.0, 0.4))})
    return compile_tree(TaskGraph.from_action(s1_model), robot, board=board, policies=chosen)


def _run(root, robot) -> None:
    tree = py_trees.trees.BehaviourTree(root)
    for _ in range(2000):
        tree.tick()  # must not raise
        if root.status != Status.RUNNING:
            return
        robot.step()


@pytest.mark.parametrize("policy", ["reject", "retreat"])
@pytest.mark.parametrize("call, kind", CELLS, ids=[f"{c}-{k}" for c, k in CELLS])
def test_a_fault_in_motion_is_contained(s1_model, board, policy, call, kind):
    robot = Misbehaving(s1_model.mean[0], call=call, kind=kind, at=IN_MOTION)
    push_down(robot)
    root = _tree(s1_model, robot, board, policy)
    _run(root, robot)
    node = {"reject": "reject to reject", "retreat": "retreat to safe"}[policy]
    assert root.status == Status.FAILURE
    assert (board.fault.node, board.fault.call, board.fault.step) == (node, call, 10)
    assert robot.hold_attempts == [ANOMALY_AT, IN_MOTION]
    assert board.policy.status == "stopped"
    # the tracker commanded ticks 0-79, the policy from the tick after its claim on
    assert len(robot.commands) == IN_MOTION


@pytest.mark.parametrize("policy", ["reject", "retreat"])
def test_a_hold_that_raises_at_the_anomaly_keeps_the_policy_off(s1_model, board, policy):
    robot = Misbehaving(s1_model.mean[0], call="hold", kind="raises")
    push_down(robot)
    root = _tree(s1_model, robot, board, policy)
    _run(root, robot)
    assert root.status == Status.FAILURE
    assert board.anomaly.t_anomaly == ANOMALY_AT and board.fault.call == "hold"
    assert board.policy is None and robot.hold_attempts == [ANOMALY_AT]
    assert len(robot.commands) == ANOMALY_AT + 1
