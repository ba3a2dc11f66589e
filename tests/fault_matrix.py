"""The fault matrix: every robot fault in every behaviour is contained, behaviour x call x
kind of fault.

Rows: the four behaviours that touch the robot, each as it is used: a bare
``TrackAction``; an ``AnomalyGuard`` over its tracker (as compiled; the tracker makes
the measure and command calls, the guard holds at an anomaly); a ``DecisionSelector``
(it measures on entry); SBP's ``SolutionPool``. The first three rows are run by
tests/behaviours/test_fault_matrix.py, the pool's by
tests/teaching/sbp/test_pool_faults.py, beside the pool; both through
:func:`assert_contained`.

Columns: the calls ``measure``, ``command``, ``hold`` x the kinds of fault ``raises``,
``nan``, ``shape``. For ``command``, "nan" and "shape" are a corrupted model: a mean
with NaN in it, or of 14 columns; it must be refused before it reaches the robot.

Cells that do not apply, and are not counted:

* ``hold`` x ``nan`` and ``hold`` x ``shape`` (3 x 4 = 8 cells): ``hold()`` returns
  nothing, so there is no value to be NaN or of the wrong shape.
* ``DecisionSelector`` x ``command`` (3 cells): the selector never commands; its
  branches are trackers, which the ``TrackAction`` row covers.

That leaves 36 - 8 - 3 = 25 real cells. A ``hold`` cell makes ``hold()`` raise where
the behaviour holds: after a measure fault (tracker, selector: the record says both)
or at an anomaly (guard; pool with no solution to switch to: the record is the hold's).

Every cell must end with: the branch FAILURE, one hold attempted, a
:class:`~cip_bt.records.FaultRecord` on the board naming node, call and step, and no
exception out of ``BehaviourTree.tick()``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours import TaskBoard
from cip_bt.learning import ActionModel
from cip_bt.testing import FakeRobot

AT = 5
"""The step at which a fault is injected (the selector measures at step 0 only)."""

ROWS = ("TrackAction", "AnomalyGuard", "DecisionSelector", "SolutionPool")
CALLS = ("measure", "command", "hold")
KINDS = ("raises", "nan", "shape")


def applies(behaviour: str, call: str, kind: str) -> bool:
    """Whether a cell is real (see the module documentation)."""
    if call == "hold" and kind != "raises":
        return False
    return not (behaviour == "DecisionSelector" and call == "command")


def cells(behaviours: Sequence[str]) -> list[tuple[str, str, str]]:
    """The real cells of the rows ``behaviours``, as (behaviour, call, kind)."""
    return [(b, c, k) for b in behaviours for c in CALLS for k in KINDS if applies(b, c, k)]


class Misbehaving(FakeRobot):
    """A fake robot whose ``measure`` or ``command`` misbehaves at one step, or whose
    ``hold`` always raises; every hold attempt is counted."""

    def __init__(
        self, initial: np.ndarray, *, call: str = "", kind: str = "", at: int = AT
    ) -> None:
        super().__init__(initial)
        self.call, self.kind, self.at = call, kind, at
        self.hold_attempts: list[int] = []

    def measure(self) -> np.ndarray:
        x = super().measure()
        if self.call == "measure" and self.t == self.at:
            if self.kind == "raises":
                raise RuntimeError("sensor bus down")
            if self.kind == "nan":
                x[9] = np.nan
            if self.kind == "shape":
                x = x[:14]
        return x

    def command(self, target: np.ndarray) -> None:
        if self.call == "command" and self.kind == "raises" and self.t == self.at:
            raise RuntimeError("driver rejected the target")
        super().command(target)

    def hold(self) -> None:
        self.hold_attempts.append(self.t)
        if self.call == "hold":
            raise RuntimeError("brake not engaged")
        super().hold()


def corrupted(model, kind: str):
    """A copy of ``model`` whose mean is corrupted: NaN at step 50, or 14 columns."""
    mean = model.mean.copy()
    if kind == "nan":
        mean[50, 2] = np.nan
    else:
        mean = mean[:, :14]
    return ActionModel(
        mean=mean,
        cov=model.cov,
        thresholds=model.thresholds,
        trials=model.trials,
        rate_hz=model.rate_hz,
        components_per_second=model.components_per_second,
        seed=model.seed,
        noise_floor=model.noise_floor,
        whitening=model.whitening,
    )


def expected(behaviour: str, call: str, kind: str) -> tuple[str, str]:
    """The node and call the record must name."""
    node = {"TrackAction": "track s1", "AnomalyGuard": "track s1"}.get(behaviour)
    node = node or {"DecisionSelector": "ds1", "SolutionPool": "pool"}[behaviour]
    if call == "hold" and behaviour in ("TrackAction", "DecisionSelector"):
        return node, "measure"  # the hold follows a measure fault; the record says both
    return node, call


Build = Callable[
    [str, Misbehaving, ActionModel, ActionModel, TaskBoard, str], py_trees.behaviour.Behaviour
]
"""``build(behaviour, robot, s1, s2, board, corrupt)``: the behaviour as it is used, with
``s1`` corrupted if ``corrupt`` says so."""


def assert_contained(
    cell: tuple[str, str, str], build: Build, s1_model, s2_model, board: TaskBoard
) -> None:
    """Run one cell of the matrix and check what every cell must end with."""
    behaviour, call, kind = cell
    at = 0 if behaviour == "DecisionSelector" else AT
    corrupt = kind if call == "command" and kind != "raises" else ""
    robot = Misbehaving(s1_model.mean[0], call=call, kind=kind, at=at)
    if call == "hold":
        if behaviour in ("AnomalyGuard", "SolutionPool"):
            robot.deviate("fz", -30.0, start=50)  # an anomaly, where they hold
        else:
            robot.fail(at=at, error=RuntimeError("sensor bus down"))
    root = build(behaviour, robot, s1_model, s2_model, board, corrupt)
    tree = py_trees.trees.BehaviourTree(root)
    for _ in range(s1_model.n_steps):
        tree.tick()  # must not raise
        if root.status != Status.RUNNING:
            break
        robot.step()

    assert root.status == Status.FAILURE
    assert len(robot.hold_attempts) == 1, robot.hold_attempts
    fault = board.fault
    node, record_call = expected(behaviour, call, kind)
    assert (fault.node, fault.call) == (node, record_call), fault
    if behaviour == "DecisionSelector":
        step = -1
    elif corrupt:
        step = 0  # refused at the start, before anything is commanded
        assert robot.commands == []
    elif call == "hold":
        step = robot.hold_attempts[0] if behaviour != "TrackAction" else at
    else:
        step = at
    assert fault.step == step
    if call == "hold":
        assert "robot.hold() raised RuntimeError: brake not engaged" in fault.reason
    if call == "hold" and record_call == "measure":
        assert "sensor bus down" in fault.reason  # both faults in one record
    assert fault.to_dict() == {
        "node": node,
        "step": step,
        "call": record_call,
        "reason": fault.reason,
    }
