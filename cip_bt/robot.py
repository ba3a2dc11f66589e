"""The ``Robot`` protocol: all that behaviours know of a robot.

Behaviours talk to a robot only through three calls:

* ``measure()`` returns the current state sample (see :mod:`cip_bt.state`): 15-D, or
  of the robot's ``layout`` when it has one (:func:`robot_layout`): a robot with a
  camera measures the :data:`~cip_bt.state.VISION_LAYOUT`, the 15 dimensions followed by
  its camera's feature. :func:`cip_bt.vision.with_camera` makes such a robot of a
  15-D one and a :class:`FeatureSource`.
* ``command(target)`` sets a new 15-D target (whatever the layout: a camera's
  feature is sensed, never commanded). The pose part is the impedance
  controller's setpoint; the gripper part ``(g, h)`` becomes a parallel-gripper command
  by the rule of :class:`GripperRule`; the wrench part is what the model expects and
  is used for monitoring only, never as a force command.
* ``hold()`` stops where the robot is: on an anomaly, a fault or an interruption the
  setpoint becomes the measured pose and the gripper keeps its current command. It is
  called once per stop, but must be safe to call again while already holding.

Behaviours make these calls only through :class:`cip_bt.behaviours.RobotIO`: a call
that raises, a sample that is not 15 finite numbers, or a mean to track that is not
(N, 15) finite numbers (a corrupted model, refused before anything is commanded) becomes a
:class:`~cip_bt.records.FaultRecord` naming the node, step and call; the robot is held
and the branch fails; nothing raises into the host tree. A ``hold()`` that raises is a
fault too. A call that raises ``KeyboardInterrupt`` or ``SystemExit`` is answered with a
hold, and then propagates. :func:`cip_bt.testing.check_robot` checks a robot of your own
against all of this before it runs a task.

**A deadline per call** (optional). A robot may declare ``call_deadline_s``, an
attribute in seconds (a positive number; absent or None: no deadline), read when a task
is compiled. Each call is then made on a worker thread of the task
(:mod:`cip_bt.behaviours.line`) and waited for at most that long; past it the branch
fails with a fault ("robot.command() did not return within 0.1 s"), the robot is held
(the hold under the same deadline) and the tick returns. Python cannot abort the late
call: it finishes on its own thread, and may still reach the robot after the hold, so
the driver must bound its own calls as well. A tick a call blocks for 3 s then takes
the deadline, not 3 s. Without a deadline, calls run on the ticking thread.

**Stopping from another thread or a signal handler.** ``TaskTree.close()``,
``shutdown()`` and ``interrupt()`` may be called from anywhere: no robot call of the
stopped run follows, but a call already under way when a signal handler stops the task
completes, and is followed by a hold (see :class:`~cip_bt.task_tree.TaskTree`).

Time is driven by the host: one behaviour-tree tick per 50 Hz control period. Within a
tick a behaviour measures and commands; between ticks the robot (or a simulation, via
``world.step()``) advances one period under the last command. A host loop reads::

    try:
        while tree.root.status not in (SUCCESS, FAILURE):
            tree.tick()
            world.step()    # or: wait for the next 20 ms period on a real robot
    finally:
        tree.shutdown()     # whatever ended the loop, a running task holds the robot
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from cip_bt.state import BASE_LAYOUT, GRASP_STATUS, GRIPPER_WIDTH, StateLayout
from cip_bt.validation import check_scalar


@runtime_checkable
class Robot(Protocol):
    """What behaviours need of a robot; see the module documentation for the timing and
    the optional ``call_deadline_s``."""

    def measure(self) -> np.ndarray:
        """Return the current state sample, shape (15,) (or (D,) of the robot's layout)."""
        ...

    def command(self, target: np.ndarray) -> None:
        """Set the target state, shape (15,), for the next control period."""
        ...

    def hold(self) -> None:
        """Stop at the current pose and keep the gripper as it is."""
        ...


@runtime_checkable
class FeatureSource(Protocol):
    """A camera's feature for a robot (see :func:`cip_bt.vision.with_camera`).

    ``feature()`` is read once per control tick, right after the robot's own sample: it
    returns the feature of the latest frame (a camera slower than the ticks holds its
    last value), as finite numbers, one per dimension its layout adds to the base.
    """

    layout: StateLayout
    """The layout of the robot's samples with the feature: the base layout extended."""

    def feature(self) -> np.ndarray:
        """The latest frame's feature, shape (layout.dim - 15,), finite."""
        ...


def robot_layout(robot: object) -> StateLayout:
    """The layout of the samples ``robot.measure()`` returns: the robot's ``layout``
    attribute, the base layout for a robot without one.

    Raises:
        TypeError: a ``layout`` that is not a :class:`~cip_bt.state.StateLayout`.
    """
    layout = getattr(robot, "layout", BASE_LAYOUT)
    if not isinstance(layout, StateLayout):
        raise TypeError(f"robot.layout must be a StateLayout, got {type(layout).__name__}")
    return layout


def check_robot_layout(robot: object, layout: StateLayout, *, what: str = "the task") -> None:
    """Raise ValueError unless ``robot`` measures ``layout``, or a layout that extends it
    (a robot with a camera runs a task taught without one; its feature is not used).

    Raises:
        ValueError: the robot measures fewer or other dimensions than ``layout``; the
            message names both layouts.
        TypeError: as :func:`robot_layout`.
    """
    measured = robot_layout(robot)
    if measured == layout or measured.extends(layout):
        return
    raise ValueError(
        f"the robot measures the {measured.describe()} state, but {what} needs the "
        f"{layout.describe()} state: give it what it lacks (a camera: "
        "cip_bt.vision.with_camera)"
    )


@dataclass(frozen=True)
class GripperCommand:
    """A parallel-gripper command.

    Attributes:
        close: True to close with the force limit until the fingers stop on an object,
            False to open to ``width``.
        width: the opening width in metres when ``close`` is False.
    """

    close: bool
    width: float


class GripperRule:
    """Turns the target's ``(g, h)`` into open or close commands, with hysteresis.

    The learned mean of the grasp status h moves smoothly between -1 (no object),
    0 (closing or opening) and 1 (holding). Thresholds on h alone would start the
    opening of a release late or the closing of a grasp late, so the rule reacts to
    the direction in which h leaves its resting values:

    * h rising above ``-threshold`` (leaving "no object") closes the gripper, unless
      the target width grows by more than :attr:`OPENING_STEP` from the last target:
      h also leaves "no object" while fingers that closed on nothing open again;
    * h falling below ``+threshold`` (leaving "holding") opens it to the target g;
    * h falling below ``-threshold`` (back to "no object": fingers that closed on
      nothing) opens it to the target g as well, which follows the fingers open;
    * otherwise the last command stays; while open, the opening width follows g.

    The last two rules only differ from "the last command stays" for an action that
    closes on nothing and opens again (a back-off after a missed grasp); in a grasp and
    release, h falls below ``-threshold`` only after it opened the gripper.

    The first target fixes the initial command: closed if h > -threshold, else open.
    Call :meth:`reset` when a new action starts from an unknown gripper state.
    """

    OPENING_STEP = 0.0005
    """The growth of the target width from one target to the next [m] (2.5 cm/s at
    50 Hz) above which a rise of h out of "no object" is an opening, not a grasp."""

    def __init__(self, *, threshold: float = 0.5) -> None:
        check_scalar(
            threshold, "threshold", float, min_val=0, max_val=1, include_boundaries="neither"
        )
        self.threshold = float(threshold)
        self._closed: bool | None = None
        self._last_h: float | None = None
        self._last_g = 0.0

    def reset(self) -> None:
        """Forget the history; the next target decides the command afresh."""
        self._closed = None
        self._last_h = None

    def update(self, target: np.ndarray) -> GripperCommand:
        """Return the gripper command for the 15-D ``target``."""
        g = float(target[GRIPPER_WIDTH])
        h = float(target[GRASP_STATUS])
        last, low, high = self._last_h, -self.threshold, self.threshold
        if self._closed is None or last is None:
            self._closed = h > low
        elif last <= low < h:
            self._closed = g <= self._last_g + self.OPENING_STEP
        elif last >= high > h or last >= low > h:
            self._closed = False
        self._last_h = h
        self._last_g = g
        return GripperCommand(close=self._closed, width=max(g, 0.0))
