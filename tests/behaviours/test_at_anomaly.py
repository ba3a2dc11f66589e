"""The policies at an anomaly, as compiled: the statuses of the task, its guard, its
tracker and the policy after every tick, through an anomaly and the policy's motion to
its end (FAILURE, the robot held), an anomaly the policy is not for, a fault, and
preemption and shutdown mid-motion (INVALID, held); a restart at step 0 after each."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from status_table import ANOMALY_AT, F, N, R, S, nodes, push_down, run, runs, tick

from cip_bt.audit import SafetyAudit
from cip_bt.behaviours import BoardRecords, TaskBoard, unique_namespace
from cip_bt.compiler import compile_tree
from cip_bt.graph import TaskGraph
from cip_bt.policies import NamedPose, TaskPolicies
from cip_bt.state import GRASP_STATUS, GRIPPER_WIDTH, NO_OBJECT, POSITION
from cip_bt.testing import FakeRobot

REJECT = (0.3, 0.2, 0.15)
SAFE = (0.2, -0.1, 0.4)
NAMES = ["task at anomalies", "guard s1", "track s1"]


@pytest.fixture()
def board():
    board = TaskBoard(unique_namespace("test/policy"))
    yield board
    board.close()


def policies(default: str, **overrides: str) -> TaskPolicies:
    return TaskPolicies(
        default=default, actions=overrides,
        poses={"reject": NamedPose(REJECT), "safe": NamedPose(SAFE, (0.0, 1.0, 0.0, 0.0))},
    )


def build(s1_model, robot, board, chosen: TaskPolicies):
    graph = TaskGraph.from_action(s1_model)
    root = compile_tree(graph, robot, board=board, policies=chosen)
    return root, graph


def test_hold_everywhere_compiles_the_tree_alone(s1_model, robot, board):
    root, _ = build(s1_model, robot, board, policies("hold"))
    assert root.name == "s1"  # no policy node: the guard holds, as ever


def test_reject_takes_the_robot_after_the_anomaly_and_fails_at_the_start(
    s1_model, robot, board
):
    audit = SafetyAudit(robot)
    root, _ = build(s1_model, audit, board, policies("reject"))
    policy = nodes(root, ["reject to reject"])[0]
    audit.watch(board_records(board))
    watched = [*nodes(root, NAMES), policy]
    push_down(robot)
    table = runs(run(root, robot, watched))
    assert table[0] == ((R, R, R, N), ANOMALY_AT)
    # the anomaly's tick: the guard fails, the policy claims the robot without a command;
    # from the next tick on the selector has left the task's branch (INVALID)
    assert table[1] == ((R, F, N, R), 1)
    assert table[2][0] == (R, N, N, R) and table[3:] == [((F, N, N, F), 1)]
    commands_at_claim = ANOMALY_AT + 1
    assert board.policy.status == "done" and board.policy.pose == "start"
    assert len(board.policy.measurements) == table[1][1] + table[2][1] + 1
    # held at the anomaly and at the end, nothing else; no command nothing allowed
    assert robot.holds[0] == ANOMALY_AT and len(robot.holds) == 2
    assert audit.events == []
    targets = np.array(robot.commands[commands_at_claim - 1 :])
    opened = np.flatnonzero(targets[:, GRASP_STATUS] == NO_OBJECT)
    reject_at = targets[opened[0] - 1, POSITION]
    np.testing.assert_allclose(reject_at, REJECT, atol=1e-9)
    np.testing.assert_allclose(targets[-1, :7], s1_model.mean[0, :7], atol=1e-9)
    robot.clear()
    assert tick(root, robot, watched, 1) == [(R, R, R, N)]  # a new run at step 0
    np.testing.assert_array_equal(robot.commands[-1], s1_model.mean[1])


def test_retreat_keeps_the_gripper_as_the_action_last_commanded_it(s1_model, robot, board):
    root, _ = build(s1_model, robot, board, policies("retreat"))
    push_down(robot)
    run(root, robot, nodes(root, NAMES))
    after = np.array(robot.commands[ANOMALY_AT + 1 :])
    kept = s1_model.mean[ANOMALY_AT + 1, [GRIPPER_WIDTH, GRASP_STATUS]]
    np.testing.assert_array_equal(after[:, [GRIPPER_WIDTH, GRASP_STATUS]],
                                  np.broadcast_to(kept, (len(after), 2)))
    np.testing.assert_allclose(robot.state[POSITION], SAFE, atol=1e-9)
    # the same orientation, on the hemisphere of the hand's (q and -q are one rotation)
    assert abs(np.dot(robot.state[3:7], (0.0, 1.0, 0.0, 0.0))) == pytest.approx(1.0)
    assert board.policy.to_dict()["policy"] == "retreat"


def test_an_action_that_holds_gets_no_motion(extended_graph, s1_model, board):
    robot = FakeRobot(initial=s1_model.mean[0])
    root = compile_tree(extended_graph, robot, board=board,
                        policies=policies("reject", s1A="hold"))
    policy = nodes(root, ["reject to reject"])[0]
    assert policy.actions == {"s1B", "s2"}
    push_down(robot)
    table = runs(run(root, robot, [root, policy]))
    assert table[-1] == ((F, F), 1)  # the anomaly in s1A: the policy fails at once
    assert board.anomaly.action == "s1A" and board.policy is None
    assert len(robot.commands) == board.anomaly.t_anomaly + 1 and len(robot.holds) == 1


def test_an_override_of_an_action_holds_for_its_parts(extended_graph):
    chosen = policies("hold", s1="retreat").resolve(extended_graph)
    assert chosen == {"s1A": "retreat", "s1B": "retreat", "s2": "hold"}
    with pytest.raises(ValueError, match="actions.s9: .* has no action 's9' and had none"):
        policies("hold", s9="reject").resolve(extended_graph)


def test_a_fault_is_held_where_it_happened(s1_model, robot, board):
    root, _ = build(s1_model, robot, board, policies("reject"))
    policy = nodes(root, ["reject to reject"])[0]
    robot.fail(at=40, error=OSError("bus"))
    table = runs(run(root, robot, [*nodes(root, NAMES), policy]))
    assert table == [((R, R, R, N), 40), ((F, F, F, F), 1)]
    assert board.fault.call == "measure" and board.policy is None
    assert robot.holds == [40] and len(robot.commands) == 40


@pytest.mark.parametrize("how", ["preempt", "shutdown"])
def test_stopped_mid_motion_it_holds_and_says_so(s1_model, robot, board, how):
    root, _ = build(s1_model, robot, board, policies("reject"))
    policy = nodes(root, ["reject to reject"])[0]
    watched = [*nodes(root, NAMES), policy]
    push_down(robot)
    tick(root, robot, watched, ANOMALY_AT + 1 + 20)
    assert policy.status == R
    holds = len(robot.holds)
    if how == "preempt":
        root.stop(py_trees.common.Status.INVALID)
    else:
        py_trees.trees.BehaviourTree(root).shutdown()
    assert [n.status for n in watched] == [N, N, N, N]
    assert len(robot.holds) == holds + 1 and board.policy.status == "stopped"
    robot.clear()
    assert tick(root, robot, watched, 1) == [(R, R, R, N)]


def test_a_command_after_the_anomaly_without_a_policy_is_a_safety_event(s1_model, robot, board):
    audit = SafetyAudit(robot)
    root, _ = build(s1_model, audit, board, policies("hold"))
    audit.watch(board_records(board))
    push_down(robot)
    run(root, robot, [root])
    assert audit.events == []
    audit.command(robot.measure())  # a host that moves the robot on its own
    assert [(e.action, e.t_anomaly) for e in audit.events] == [("s1", ANOMALY_AT)]
    audit.release(board.anomaly)
    audit.command(robot.measure())  # once a person released it, it may
    assert len(audit.events) == 1 and audit.commands == ANOMALY_AT + 1 + 2


class board_records(BoardRecords):  # noqa: N801 - what a SafetyAudit watches
    def __init__(self, board: TaskBoard) -> None:
        self.board = board


def test_without_an_anomaly_the_policy_never_runs(s1_model, robot, board):
    root, _ = build(s1_model, robot, board, policies("reject"))
    policy = nodes(root, ["reject to reject"])[0]
    table = runs(run(root, robot, [*nodes(root, NAMES), policy]))
    assert table == [((R, R, R, N), s1_model.n_steps - 1), ((S, S, S, N), 1)]
    assert robot.holds == [] and board.policy is None
