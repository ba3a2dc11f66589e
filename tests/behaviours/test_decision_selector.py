"""DecisionSelector: one branch per run, chosen on entry (Eq. 6); statuses of every child
at every tick, INVALID included, against py_trees' own Selector."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from cip_bt.behaviours import DecisionSelector, TaskBoard, unique_namespace
from cip_bt.state import GRIPPER_WIDTH, STATE_DIM
from cip_bt.testing import FakeRobot

R, S, F, N = Status.RUNNING, Status.SUCCESS, Status.FAILURE, Status.INVALID
"""Running, success, failure and N for not running (INVALID)."""


def reference(width: float) -> np.ndarray:
    x = np.zeros(STATE_DIM)
    x[3] = 1.0  # unit quaternion
    x[GRIPPER_WIDTH] = width
    x[-1] = -1.0
    return x


WIDE, SMALL = reference(0.04), reference(0.025)


def branch(name: str, *statuses: Status) -> py_trees.behaviours.StatusQueue:
    """A child that returns ``statuses`` tick by tick, then the last one forever."""
    return py_trees.behaviours.StatusQueue(name, queue=list(statuses), eventually=statuses[-1])


@pytest.fixture()
def board():
    board = TaskBoard(unique_namespace("test/selector"))
    yield board
    board.close()


def selector(robot, board, *children) -> DecisionSelector:
    return DecisionSelector(
        "ds1",
        modality="gripper",
        robot=robot,
        references=[WIDE, SMALL][: len(children)],
        labels=[c.name for c in children],
        board=board,
        children=children,
    )


def statuses(root: py_trees.behaviour.Behaviour) -> list[Status]:
    return [root.status, *(child.status for child in root.children)]


def test_tick_is_overridden_on_purpose_and_said_so():
    assert DecisionSelector.tick is not py_trees.composites.Selector.tick
    doc = DecisionSelector.__doc__ or ""
    assert "overrides ``tick()``" in doc and "exactly one branch" in doc


def test_only_the_nearest_branch_is_ticked_and_the_others_stay_invalid(board):
    robot = FakeRobot(SMALL)
    wide, small = branch("s1B", R, S), branch("s2", R, R, S)
    root = selector(robot, board, wide, small)
    assert statuses(root) == [N, N, N]
    seen = []
    for _ in range(3):
        root.tick_once()
        seen.append(statuses(root))
    assert seen == [[R, N, R], [R, N, R], [S, N, S]]
    assert root.decision.chosen == "s2" and board.trace[-1].chosen == "s2"
    assert root.decision.distances["s2"] < root.decision.distances["s1B"]


def test_a_failing_branch_fails_the_decision_where_a_selector_would_try_the_next(board):
    robot = FakeRobot(WIDE)
    root = selector(robot, board, branch("s1B", R, F), branch("s2", S))
    root.tick_once()
    assert statuses(root) == [R, R, N]
    root.tick_once()
    assert statuses(root) == [F, F, N]
    plain = py_trees.composites.Selector(
        "plain", memory=True, children=[branch("s1B", R, F), branch("s2", S)]
    )
    plain.tick_once()
    plain.tick_once()
    assert statuses(plain) == [S, F, S]  # py_trees' Selector ran the other branch


def test_the_choice_is_made_once_per_run_and_a_new_run_starts_all_invalid(board):
    robot = FakeRobot(WIDE)
    wide, small = branch("s1B", R, S, R, S), branch("s2", R, S)
    root = selector(robot, board, wide, small)
    root.tick_once()
    robot.state = SMALL.copy()  # the state changes while the branch runs: no new choice
    root.tick_once()
    assert statuses(root) == [S, S, N] and root.decision.chosen == "s1B"
    root.tick_once()  # a new run measures SMALL: the other branch
    assert statuses(root) == [R, N, R] and root.decision.chosen == "s2"
    root.tick_once()
    assert statuses(root) == [S, N, S]
    assert [d.chosen for d in board.trace] == ["s1B", "s2"]


def test_a_fault_at_entry_fails_without_ticking_any_branch(board):
    robot = FakeRobot(WIDE).fail(at=0, error=OSError("sensor gone"))
    root = selector(robot, board, branch("s1B", S), branch("s2", S))
    root.tick_once()
    assert statuses(root) == [F, N, N]
    assert root.decision is None and robot.holds == [0]
    assert board.fault.call == "measure" and "sensor gone" in board.fault.reason


def test_preemption_stops_the_running_branch(board):
    robot = FakeRobot(SMALL)
    root = selector(robot, board, branch("s1B", R), branch("s2", R))
    root.tick_once()
    assert statuses(root) == [R, N, R]
    root.stop(Status.INVALID)
    assert statuses(root) == [N, N, N] and root.current_child is None


def test_preempted_the_next_run_chooses_again(board):
    robot = FakeRobot(SMALL)
    root = selector(robot, board, branch("s1B", R, S), branch("s2", R))
    root.tick_once()
    root.stop(Status.INVALID)
    assert statuses(root) == [N, N, N]
    robot.state = WIDE.copy()
    root.tick_once()
    assert statuses(root) == [R, R, N] and root.decision.chosen == "s1B"
    root.tick_once()
    assert statuses(root) == [S, S, N]
    assert [d.chosen for d in board.trace] == ["s2", "s1B"]


def test_shutdown_stops_the_chosen_branch_and_the_next_run_chooses_again(board):
    robot = FakeRobot(SMALL)
    root = selector(robot, board, branch("s1B", R, S), branch("s2", R))
    tree = py_trees.trees.BehaviourTree(root)
    tree.tick()
    assert statuses(root) == [R, N, R]
    tree.shutdown()
    assert statuses(root) == [N, N, N] and root.current_child is None
    robot.state = WIDE.copy()
    tree.tick()
    assert statuses(root) == [R, R, N] and root.decision.chosen == "s1B"


def test_after_a_fault_at_entry_the_next_run_chooses(board):
    robot = FakeRobot(WIDE).fail(at=0, error=OSError("sensor gone"))
    root = selector(robot, board, branch("s1B", R, S), branch("s2", S))
    root.tick_once()
    assert statuses(root) == [F, N, N] and root.fault is not None
    robot.clear()
    root.tick_once()
    assert statuses(root) == [R, R, N] and root.fault is None
    root.tick_once()
    assert statuses(root) == [S, S, N] and root.decision.chosen == "s1B"
