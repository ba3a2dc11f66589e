"""Synthetic task graphs beyond the paper's: a loop back with a retry limit, a shared rest.

Both grow from the synthetic grasp task of :func:`cip_bt.testing.grasp_task` (start ->
s1 -> end; the small object closes the fingers further from step 122 on):

* :func:`loop_graph`: the small object's new action is a back-off, the fingers closed
  on it for 30 steps, then open and back up to s1's step 100 (where the hand has not
  yet come down), and the graph merges it there: start -> s1AA -> m1 -> s1AB -> ds1 ->
  {s1B -> end, s3 -> back to m1 (3 retries)};
* :func:`merge_graph`: the small object's new action carries it for 30 steps, then
  rejoins the nominal lift at s1B's step 40: start -> s1A -> ds1 -> {s1BA -> m1, s4
  -> m1}, m1 -> s1BB -> end, s1BB shared.

:class:`SmallObjectRobot` is a robot on which the object is small until a tick, then as
wide as in the first demonstration (the part has turned up by the next try).
"""

from __future__ import annotations

import numpy as np

from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.state import GRIPPER_WIDTH, ORIENTATION, POSITION
from cip_bt.testing import SMALL_OBJECT, WIDE_OBJECT, FakeRobot

HOVER = 100
"""The step of s1 the back-off returns to."""
REJOIN = 40
"""The step of s1B the rejoining action ends at (halfway up the lift)."""
HELD = 30
"""Steps the new actions keep the small object's first samples."""


def path(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """``n`` states from just after ``a`` to ``b``, straight, with unit quaternions."""
    s = np.linspace(0.0, 1.0, n + 1)[1:, None]
    out = a + s * (b - a)
    out[:, ORIENTATION] /= np.linalg.norm(out[:, ORIENTATION], axis=1, keepdims=True)
    return out


def two_trials(series: np.ndarray, *, seed: int) -> list[np.ndarray]:
    """A demonstration and a repetition of ``series``: 0.2 mm of noise on the position."""
    rng = np.random.default_rng(seed)
    trials = []
    for _ in range(2):
        trial = np.array(series, dtype=np.float64)
        trial[:, POSITION] += rng.normal(0.0, 2e-4, size=(len(trial), 3))
        trials.append(trial)
    return trials


def rejoining(start: np.ndarray, goal: np.ndarray, *, seed: int) -> ActionModel:
    """The first :data:`HELD` samples of ``start``, then a move to ``goal``, held 10 steps."""
    series = np.concatenate(
        [start[:HELD], path(start[HELD - 1], goal, 40), np.repeat(goal[None], 10, axis=0)]
    )
    return ActionModel.fit(two_trials(series, seed=seed))


def extended_with(graph: TaskGraph, anomaly, model: ActionModel, name: str) -> TaskGraph:
    """``graph`` (start -> s1 -> end) extended for the small object's ``anomaly``."""
    graph.extend("s1", anomaly, model, name=name)
    return graph


def loop_graph(s1_model: ActionModel, anomaly, s2_model: ActionModel) -> TaskGraph:
    """start -> s1AA -> m1 -> s1AB -> ds1 -> {s1B, s3 -> back to m1}, 3 retries."""
    graph = TaskGraph.from_action(s1_model, task_name="loop")
    back = rejoining(s2_model.mean, s1_model.mean[HOVER], seed=3)
    extended_with(graph, anomaly, back, "s3")
    match = graph.merge_match("s3")
    assert match is not None and match.loop and match.into == "s1A", match
    graph.merge("s3", match.into, match.step)
    return graph


def merge_graph(s1_model: ActionModel, anomaly, s2_model: ActionModel) -> TaskGraph:
    """start -> s1A -> ds1 -> {s1BA, s4} -> m1 -> s1BB -> end."""
    graph = TaskGraph.from_action(s1_model, task_name="merge")
    _, tail = s1_model.split(anomaly.t_alpha)
    rejoin = rejoining(s2_model.mean, tail.mean[REJOIN], seed=4)
    extended_with(graph, anomaly, rejoin, "s4")
    match = graph.merge_match("s4")
    assert match is not None and not match.loop and match.into == "s1B", match
    graph.merge("s4", match.into, match.step)
    return graph


class SmallObjectRobot(FakeRobot):
    """A :class:`~cip_bt.testing.FakeRobot` whose fingers, each time they are commanded
    to close on the wide object, close to the small one's width instead, until tick
    ``until`` (for ever if None): an object that is not what the robot learned, pass
    after pass, until it is.

    Args:
        initial: the state before the first command.
        until: the first tick at which the object is as wide as learned.
    """

    def __init__(self, initial: np.ndarray, *, until: int | None = None) -> None:
        super().__init__(initial)
        self.until = until

    def measure(self) -> np.ndarray:
        """The commanded state; the fingers at the small width where they close on it."""
        x = super().measure()
        small = self.until is None or self.t < self.until
        if small and abs(self.state[GRIPPER_WIDTH] - WIDE_OBJECT) < 0.002:
            x[GRIPPER_WIDTH] = SMALL_OBJECT
        return x
