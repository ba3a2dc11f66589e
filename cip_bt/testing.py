"""Helpers for tick-driven tests of task trees, for cip_bt's tests and users' own.

* :class:`FakeRobot` follows every command exactly, one control period late, and lets
  a test script deviations, absolute values and faults per step and per dimension.
* :func:`tick_until_done` ticks a tree until it finishes and reports the final status
  and the nodes visited in every tick.
* :func:`grasp_task` teaches a synthetic two-branch task the way CIP does, for examples
  and tests without a simulation; :func:`grasp_robot` scripts its two conditions.
* :func:`check_robot` checks that a robot of your own speaks the
  :class:`~cip_bt.robot.Robot` protocol the way the behaviours need, like Gymnasium's
  ``check_env``.

Example::

    robot = FakeRobot(initial=model.mean[0])
    robot.deviate("fz", offset=-5.0, start=40, stop=80)
    result = tick_until_done(TaskTree(graph, robot), step=robot.step)
    assert result.status == Status.FAILURE
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours.line import call_deadline
from cip_bt.errors import RobotCheckError
from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.learning.synthetic import demonstration_and_repetition, grasp_and_lift, time_warp
from cip_bt.records import AnomalyRecord
from cip_bt.robot import robot_layout
from cip_bt.state import (
    BASE_LAYOUT,
    GRASP_STATUS,
    GRASP_STATUS_TOLERANCE,
    HOLDING,
    LAYOUTS,
    MOVING,
    NO_OBJECT,
    ORIENTATION,
    QUATERNION_NORM_TOLERANCE,
    STATE_DIM,
    StateLayout,
    check_states,
    layout_of_width,
)
from cip_bt.task_tree import TaskTree
from cip_bt.validation import check_scalar
from cip_bt.vision import check_feature

WIDE_OBJECT = 0.04
"""Width of the object of the first demonstration of :func:`grasp_task` [m]."""
SMALL_OBJECT = 0.025
"""Width of the object of condition "small" of :func:`grasp_task` [m]."""
SMALL_FROM = 122
"""Step at which the fingers, closing on the small object, pass the wide width."""


@dataclass
class _Script:
    index: int
    value: float
    start: int
    stop: int | None
    absolute: bool

    def active(self, step: int) -> bool:
        return step >= self.start and (self.stop is None or step < self.stop)


class FakeRobot:
    """A robot that follows commands exactly, with scripted deviations and faults.

    ``measure()`` returns the last commanded target (the initial state before any
    command), changed by the scripts active at the current step. ``step()`` advances
    the step counter; a host loop calls it between ticks, as it would ``world.step()``.

    A robot of the vision layout (an ``initial`` state of 17) measures the 15 commanded
    dimensions and keeps its camera's feature as ``initial`` gave it, unless a script
    changes it (``override("cr", ...)``, as another colour would).

    Args:
        initial: the state before the first command, shape (15,) or (17,).

    Attributes:
        layout: the layout of its samples, that of ``initial``'s width.
    """

    def __init__(self, initial: np.ndarray) -> None:
        width = np.shape(initial)[-1] if np.ndim(initial) else 0
        self.layout: StateLayout = layout_of_width(width, default=BASE_LAYOUT)
        self.state = check_states(initial, name="initial", layout=self.layout)
        # what a command leaves as it is: the dimensions after the 15 commanded ones
        self._feature = None if self.layout.dim == STATE_DIM else slice(STATE_DIM, None)
        self.t = 0
        self.commands: list[np.ndarray] = []
        self.holds: list[int] = []
        self._scripts: list[_Script] = []
        self._faults: dict[int, Exception | None] = {}

    # -- scripting ------------------------------------------------------------------

    def deviate(
        self, dimension: int | str, offset: float, *, start: int = 0, stop: int | None = None
    ) -> FakeRobot:
        """Add ``offset`` to a dimension for steps ``start <= t < stop``."""
        self._scripts.append(_Script(self._index(dimension), float(offset), start, stop, False))
        return self

    def override(
        self, dimension: int | str, value: float, *, start: int = 0, stop: int | None = None
    ) -> FakeRobot:
        """Measure ``value`` in a dimension for ``start <= t < stop``, whatever was
        commanded (a finger stopped by an object, a force from contact)."""
        self._scripts.append(_Script(self._index(dimension), float(value), start, stop, True))
        return self

    def fail(self, *, at: int, error: Exception | None = None) -> FakeRobot:
        """At step ``at``, make ``measure()`` raise ``error`` (or return NaN if None)."""
        self._faults[int(at)] = error
        return self

    def clear(self) -> None:
        """Remove every script and fault; keep the state."""
        self._scripts.clear()
        self._faults.clear()

    # -- the Robot protocol -----------------------------------------------------------

    def measure(self) -> np.ndarray:
        """The current state with the active scripts applied."""
        if self.t in self._faults:
            error = self._faults[self.t]
            if error is not None:
                raise error
            return np.full(self.layout.dim, np.nan)
        x = self.state.copy()
        for script in self._scripts:
            if script.active(self.t):
                if script.absolute:
                    x[script.index] = script.value
                else:
                    x[script.index] += script.value
        return x

    def command(self, target: np.ndarray) -> None:
        """Follow ``target`` exactly from the next measurement on."""
        target = np.asarray(target, dtype=np.float64)
        if target.shape != (STATE_DIM,):
            raise ValueError(f"target must have shape (15,), got {target.shape}")
        # Kept as given, not copied: measure() copies, and behaviours command rows of
        # a model's mean, which nothing writes to.
        self.commands.append(target)
        if self._feature is None:
            self.state = target
        else:
            self.state = np.concatenate([target, self.state[self._feature]])

    def _index(self, dimension: int | str) -> int:
        names = self.layout.dimension_names
        if isinstance(dimension, str):
            if dimension not in names:
                raise ValueError(f"dimension must be one of {names}, got {dimension!r}")
            return names.index(dimension)
        check_scalar(dimension, "dimension", int, min_val=0, max_val=len(names) - 1)
        return int(dimension)

    def hold(self) -> None:
        """Record the hold; the state stays where it is."""
        self.holds.append(self.t)

    def step(self) -> None:
        """Advance one control period."""
        self.t += 1


@dataclass
class TickResult:
    """What :func:`tick_until_done` saw.

    Attributes:
        status: the root's final status (RUNNING if ``max_ticks`` ran out).
        ticks: the number of ticks.
        visited: per tick, the names of the nodes ticked, in tick order.
    """

    status: Status
    ticks: int
    visited: list[list[str]] = field(default_factory=list)

    def ticks_of(self, name: str) -> list[int]:
        """The indices of the ticks in which a node called ``name`` was ticked."""
        return [i for i, names in enumerate(self.visited) if name in names]


def tick_until_done(
    tree: py_trees.behaviour.Behaviour | py_trees.trees.BehaviourTree,
    *,
    step: Callable[[], None] | None = None,
    max_ticks: int = 100_000,
) -> TickResult:
    """Tick ``tree`` until its root is SUCCESS or FAILURE.

    If ``step`` (or a tick) raises, the root is stopped (INVALID, holding the robot)
    before the exception propagates; if ``max_ticks`` runs out it is left RUNNING.

    Args:
        tree: a root behaviour or a BehaviourTree.
        step: called after every tick, to advance the robot or simulation.
        max_ticks: give up after this many ticks (the result is then RUNNING).
    """
    root = tree.root if isinstance(tree, py_trees.trees.BehaviourTree) else tree
    visited: list[list[str]] = []
    try:
        for _ in range(max_ticks):
            names: list[str] = []
            for node in root.tick():
                if not names or names[-1] != node.name:
                    names.append(node.name)
            visited.append(list(dict.fromkeys(names)))
            if step is not None:
                step()
            if root.status in (Status.SUCCESS, Status.FAILURE):
                break
    except BaseException:
        if root.status == Status.RUNNING:
            root.stop(Status.INVALID)  # as a host loop must: the robot is held
        raise
    return TickResult(status=root.status, ticks=len(visited), visited=visited)


def check_robot(robot: object) -> None:
    """Check a robot of your own before cip_bt drives it, like Gymnasium's ``check_env``.

    Checks that it has ``measure()``, ``command(target)`` and ``hold()``; that
    ``measure()`` returns 15 finite numbers with a unit orientation quaternion and a
    grasp status h of -1, 0 or 1 (within :data:`~cip_bt.state.GRASP_STATUS_TOLERANCE`,
    so a robot started at a learned mean passes; see :mod:`cip_bt.state`); that
    ``command(measure())`` is accepted; that ``hold()`` can be called twice in a row,
    as behaviours do at every stop; and that ``call_deadline_s``, if the robot declares
    one, is a positive number of seconds. A robot with a camera (a ``layout``
    attribute, such as :func:`cip_bt.vision.with_camera` makes) measures that layout:
    its 15 dimensions, then a feature that must be a chromaticity
    (:func:`cip_bt.vision.check_feature`); it is commanded the first 15. It commands
    only the state the robot is in, but run it on a real robot only where holding still
    is safe.

    Raises:
        RobotCheckError: the first problem found, naming the call and what to fix.
    """
    for name in ("measure", "command", "hold"):
        if not callable(getattr(robot, name, None)):
            raise RobotCheckError(
                f"the robot has no method {name}(); cip_bt drives a robot through "
                "measure(), command(target) and hold() (see cip_bt.robot.Robot)"
            )
    try:
        call_deadline(robot)
    except ValueError as exc:
        raise RobotCheckError(f"{exc} (see cip_bt.robot: a deadline per call)") from None
    layout = _layout_of(robot)
    x = _checked_sample(robot, "robot.measure()", layout)
    part = "" if layout == BASE_LAYOUT else "[:15]"
    try:
        robot.command(x[:STATE_DIM])  # type: ignore[attr-defined]
    except Exception as exc:
        raise RobotCheckError(
            f"robot.command(robot.measure(){part}) raised {type(exc).__name__}: {exc}; "
            "command() must accept a float64 array of shape (15,) as measure() returns "
            "it (its first 15 values, for a robot with a camera)"
        ) from exc
    _checked_sample(robot, "robot.measure() after command()", layout)
    for call in ("first", "second"):
        try:
            robot.hold()  # type: ignore[attr-defined]
        except Exception as exc:
            raise RobotCheckError(
                f"robot.hold() raised {type(exc).__name__}: {exc} on the {call} call in a "
                "row; hold() must stop where the robot is and be safe to repeat"
            ) from exc
    _checked_sample(robot, "robot.measure() after hold()", layout)


def _layout_of(robot: object) -> StateLayout:
    try:
        layout = robot_layout(robot)
    except Exception as exc:
        raise RobotCheckError(
            f"robot.layout: {type(exc).__name__}: {exc}; a robot without a camera has no "
            "layout attribute, one with a camera cip_bt.state.VISION_LAYOUT"
        ) from exc
    if layout not in LAYOUTS.values():
        raise RobotCheckError(
            f"robot.layout is {layout.describe()}, not a layout cip_bt knows "
            f"({', '.join(LAYOUTS)})"
        )
    return layout


def _checked_sample(robot: object, call: str, layout: StateLayout) -> np.ndarray:
    try:
        raw = robot.measure()  # type: ignore[attr-defined]
    except Exception as exc:
        raise RobotCheckError(
            f"{call} raised {type(exc).__name__}: {exc}; measure() must return the "
            "current state sample"
        ) from exc
    try:
        x = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise RobotCheckError(
            f"{call} returned {type(raw).__name__}, not numbers; return a numpy array of "
            f"{layout.dim} floats"
        ) from exc
    if x.shape != (layout.dim,):
        extra = "" if layout == BASE_LAYOUT else f", then {', '.join(layout.dimension_names[15:])}"
        raise RobotCheckError(
            f"{call} returned shape {x.shape}, expected ({layout.dim},): position x, y, z; "
            "orientation qw, qx, qy, qz; force; torque; gripper width g; grasp status h"
            f"{extra}"
        )
    names = layout.dimension_names
    bad = [names[i] for i in np.flatnonzero(~np.isfinite(x))]
    if bad:
        raise RobotCheckError(
            f"{call} returned NaN or inf in {', '.join(bad)}; every value must be finite"
        )
    _check_base(x, call)
    if "vision" in layout.modalities:
        try:
            check_feature(x[layout.modalities["vision"]], where=f"{call}'s camera feature")
        except ValueError as exc:
            raise RobotCheckError(str(exc)) from None
    return x


def _check_base(x: np.ndarray, call: str) -> None:
    norm = float(np.linalg.norm(x[ORIENTATION]))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise RobotCheckError(
            f"{call} returned an orientation quaternion (qw, qx, qy, qz) of norm {norm!r}; "
            f"it must be a unit quaternion, scalar first (norm within "
            f"{QUATERNION_NORM_TOLERANCE} of 1)"
        )
    h = float(x[GRASP_STATUS])
    nearest = min((NO_OBJECT, MOVING, HOLDING), key=lambda status: abs(h - status))
    if abs(h - nearest) > GRASP_STATUS_TOLERANCE:
        raise RobotCheckError(
            f"{call} returned grasp status h = {h!r}, {abs(h - nearest):.6g} from "
            f"{nearest:g}; h must be -1 (no object), 0 (closing or opening) or 1 (holding), "
            f"within {GRASP_STATUS_TOLERANCE:g}"
        )


def grasp_robot(model: ActionModel, condition: str) -> FakeRobot:
    """A fake robot at ``model``'s start for a condition of :func:`grasp_task`.

    "wide" follows the commands; "small" stops the fingers on a small object from step
    :data:`SMALL_FROM` on, which the gripper modality senses.
    """
    if condition not in ("wide", "small"):
        raise ValueError(f"condition must be 'wide' or 'small', got {condition!r}")
    robot = FakeRobot(initial=model.mean[0])
    if condition == "small":
        robot.override("g", SMALL_OBJECT, start=SMALL_FROM)
    return robot


@dataclass
class GraspTask:
    """What :func:`grasp_task` taught.

    Attributes:
        graph: start -> s1A -> ds1 -> {s1B, s2} -> end.
        first: the first action s1 before the extension.
        anomaly: the anomaly s1 raised under condition "small".
        new: the new action s2 for the small object.
    """

    graph: TaskGraph
    first: ActionModel
    anomaly: AnomalyRecord
    new: ActionModel


def grasp_task(*, seed: int = 0) -> GraspTask:
    """Teach a synthetic grasp-and-lift task with one decision state, as CIP would.

    s1 is encoded from a demonstration and a repetition with a wide object; executed on
    a small object it raises a gripper anomaly; the new action s2 is the samples
    measured from t_alpha to the anomaly followed by a demonstration with the small
    object, and its repetition; the graph is extended there (Eq. 5).
    """
    first = ActionModel.fit(
        list(demonstration_and_repetition(grasp_and_lift, seed=seed, width=WIDE_OBJECT))
    )
    robot = grasp_robot(first, "small")
    with TaskTree(TaskGraph.from_action(first, task_name="grasp"), robot) as task:
        result = tick_until_done(task, step=robot.step)
    anomaly = task.anomaly
    if result.status != Status.FAILURE or anomaly is None:
        raise RuntimeError("the small object did not raise an anomaly")
    demo = grasp_and_lift(width=SMALL_OBJECT, seed=seed + 7)
    user = np.concatenate([anomaly.measurements[anomaly.t_alpha :], demo[anomaly.t_anomaly + 1 :]])
    # The robot repeats the extended demonstration from t_alpha, a little slower.
    repetition = time_warp(user, n_steps=round(1.05 * len(user)), warp=0.1, seed=seed + 8)
    new = ActionModel.fit([user, repetition])
    graph = task.graph
    graph.extend("s1", anomaly, new)
    return GraspTask(graph=graph, first=first, anomaly=anomaly, new=new)
