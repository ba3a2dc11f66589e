"""Every robot fault in the behaviours of compiled trees is contained: the rows
``TrackAction``, ``AnomalyGuard`` and ``DecisionSelector`` of the fault matrix
(tests/fault_matrix.py: the columns, the cells that do not apply, what every cell must
end with). The ``SolutionPool`` row is in tests/teaching/sbp/test_pool_faults.py.
"""

from __future__ import annotations

import pytest
from fault_matrix import CALLS, KINDS, ROWS, Misbehaving, assert_contained, cells, corrupted

from cip_bt.behaviours import DecisionSelector, TaskBoard, TrackAction, unique_namespace
from cip_bt.compiler import compile_action
from cip_bt.graph import TaskGraph

BEHAVIOURS = ("TrackAction", "AnomalyGuard", "DecisionSelector")


def build(behaviour: str, robot: Misbehaving, s1, s2, board: TaskBoard, corrupt: str):
    """The behaviour as it is used, with ``s1`` corrupted if ``corrupt`` says so."""
    if behaviour == "TrackAction":
        root = TrackAction("track s1", action="s1", model=s1, robot=robot, board=board)
        if corrupt:
            root.model = corrupted(s1, corrupt)
        return root
    if behaviour == "AnomalyGuard":
        graph = TaskGraph.from_action(s1)
        root = compile_action(
            graph.action("s1"), robot, board=board, alpha=graph.alpha, consecutive=30
        )
        if corrupt:
            root.tracker.model = corrupted(s1, corrupt)
        return root
    branches = [
        TrackAction(f"track {n}", action=n, model=m, robot=robot, board=board)
        for n, m in (("s1", s1), ("s2", s2))
    ]
    return DecisionSelector(
        "ds1",
        modality="gripper",
        robot=robot,
        references=[s1.mean[0], s2.mean[0]],
        labels=["s1", "s2"],
        board=board,
        children=branches,
    )


@pytest.fixture()
def board():
    board = TaskBoard(unique_namespace("matrix"))
    yield board
    board.close()


def test_the_matrix_has_25_real_cells():
    assert len(cells(ROWS)) == 25
    assert len(ROWS) * len(CALLS) * len(KINDS) == 36
    assert (*BEHAVIOURS, "SolutionPool") == ROWS  # the pool's row runs beside the pool
    assert len(cells(BEHAVIOURS)) == 18


@pytest.mark.parametrize("cell", cells(BEHAVIOURS), ids="-".join)
def test_fault_is_contained(cell, s1_model, s2_model, board):
    assert_contained(cell, build, s1_model, s2_model, board)
