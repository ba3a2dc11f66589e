"""A decision state deciding on several modalities, and on more than two branches: the
root of the summed squared per-modality distances, each in units of the resolution; one
modality is Eq. 6 with each dimension divided by the resolution."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from cip_bt.behaviours import DecisionSelector, TaskBoard, unique_namespace
from cip_bt.learning import DEFAULT_NOISE_FLOOR
from cip_bt.state import FORCE, GRIPPER_WIDTH, MODALITIES, STATE_DIM
from cip_bt.testing import FakeRobot, tick_until_done


def state(width: float, fz: float = 0.0) -> np.ndarray:
    x = np.zeros(STATE_DIM)
    x[3] = 1.0
    x[GRIPPER_WIDTH] = width
    x[FORCE.start + 2] = fz
    x[-1] = -1.0
    return x


@pytest.fixture()
def board():
    board = TaskBoard(unique_namespace("test/modalities"))
    yield board
    board.close()


def selector(robot, board, modality, references) -> DecisionSelector:
    children = [py_trees.behaviours.Success(f"s{k}") for k in range(1, len(references) + 1)]
    return DecisionSelector(
        "ds1",
        modality=modality,
        robot=robot,
        references=references,
        labels=[c.name for c in children],
        scale=DEFAULT_NOISE_FLOOR,
        board=board,
        children=children,
    )


def test_one_modality_is_eq_6_with_each_dimension_divided_by_the_resolution(board):
    references = [state(0.065), state(0.055), state(0.045)]
    x = state(0.052)
    chooser = selector(FakeRobot(x), board, "gripper", references)
    part = MODALITIES["gripper"]
    expected = [np.linalg.norm((x[part] - r[part]) / DEFAULT_NOISE_FLOOR[part]) for r in references]
    assert chooser.distances(x) == pytest.approx(expected, rel=1e-12)
    assert chooser.modalities == ("gripper",)


def test_the_argmin_runs_over_all_branches(board):
    references = [state(0.065), state(0.055), state(0.045)]
    for width, chosen in ((0.064, "s1"), (0.056, "s2"), (0.046, "s3")):
        chooser = selector(FakeRobot(state(width)), board, "gripper", references)
        result = tick_until_done(chooser)
        assert result.status == Status.SUCCESS and chooser.decision.chosen == chosen
        others = [c.status for c in chooser.children if c.name != chosen]
        assert others == [Status.INVALID, Status.INVALID]


def test_several_modalities_sum_their_squared_distances(board):
    references = [state(0.065, 0.0), state(0.045, 0.0), state(0.055, -5.0)]
    x = state(0.055, -4.0)
    both = selector(FakeRobot(x), board, "gripper+wrench", references)
    gripper = selector(FakeRobot(x), board, "gripper", references)
    wrench = selector(FakeRobot(x), board, "wrench", references)
    combined = np.sqrt(gripper.distances(x) ** 2 + wrench.distances(x) ** 2)
    assert both.distances(x) == pytest.approx(combined, rel=1e-12)
    assert both.modalities == ("gripper", "wrench") and both.modality == "gripper+wrench"
    tick_until_done(both)
    assert both.decision.chosen == "s3" and both.decision.modality == "gripper+wrench"
    assert len(both.decision.measured) == 2 + 6  # the gripper's dimensions, the wrench's


@pytest.mark.parametrize("modality", ["taste", "pose+pose", "gripper+", ""])
def test_unknown_or_repeated_modalities_are_refused(board, modality):
    with pytest.raises(ValueError, match="distinct modalities"):
        selector(FakeRobot(state(0.05)), board, modality, [state(0.05)])
