"""Every robot fault in a solution pool is contained: the ``SolutionPool`` row of the fault
matrix (tests/fault_matrix.py), and the board a pool publishes on by itself."""

from __future__ import annotations

import py_trees
import pytest
from fault_matrix import AT, Misbehaving, assert_contained, cells, corrupted
from py_trees.common import Status

from cip_bt.behaviours import TaskBoard, unique_namespace
from cip_bt.teaching.sbp import SolutionPool


def build(behaviour: str, robot: Misbehaving, s1, s2, board: TaskBoard, corrupt: str):
    """The pool of ``s1`` alone, with ``s1`` corrupted if ``corrupt`` says so."""
    assert behaviour == "SolutionPool"
    root = SolutionPool("pool", solutions=[s1], robot=robot, board=board)
    if corrupt:
        root.solutions[0] = corrupted(s1, corrupt)
    return root


@pytest.fixture()
def board():
    board = TaskBoard(unique_namespace("matrix"))
    yield board
    board.close()


def test_the_row_has_7_real_cells():
    assert len(cells(["SolutionPool"])) == 7


@pytest.mark.parametrize("cell", cells(["SolutionPool"]), ids="-".join)
def test_fault_is_contained(cell, s1_model, s2_model, board):
    assert_contained(cell, build, s1_model, s2_model, board)


def test_a_pool_publishes_on_a_board_of_its_own_and_releases_it(s1_model):
    robot = Misbehaving(s1_model.mean[0], call="command", kind="raises")
    pool = SolutionPool("pool", solutions=[s1_model], robot=robot)
    key = pool.board.key("fault")
    tree = py_trees.trees.BehaviourTree(pool)
    for _ in range(AT + 1):
        tree.tick()
        robot.step()
    assert pool.status == Status.FAILURE and robot.hold_attempts == [AT]
    assert py_trees.blackboard.Blackboard.storage[key] is pool.fault
    assert pool.fault.call == "command" and "driver rejected the target" in pool.reason
    tree.shutdown()
    assert key not in py_trees.blackboard.Blackboard.storage
    assert pool.board.fault is pool.fault
