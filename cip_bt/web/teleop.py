"""Teleoperating the end effector from the browser, recorded at 50 Hz.

The browser sends velocity commands (:class:`TeleopCommand`: linear [m/s] and angular
[rad/s] velocity in the world frame, each valid for a short ``duration``, and a gripper
toggle, the paper's pedal). Every 50 Hz tick of a recording the simulation integrates
the current velocity into a pose target (:class:`PoseIntegrator`), kept inside the
workspace, and commands it; the arm's impedance controller follows it. The measured
states form the demonstration, as in the GUI teach mode (:func:`cip_bt.sim.teach`).

Safety: a command outside the limits is refused whole (:class:`TeleopError`); a velocity
lapses after its duration (at most :attr:`TeleopLimits.max_duration`), so a browser
that closes, hangs or loses focus leaves the target standing still, and the robot with
it; the end of a recording holds the robot.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cip_bt.state import (
    GRASP_STATUS,
    GRIPPER_WIDTH,
    HOLDING,
    NO_OBJECT,
    ORIENTATION,
    POSITION,
    STATE_DIM,
    quat_align,
    quat_from_axis_angle,
    quat_multiply,
    quat_normalize,
)
from cip_bt.web.errors import RequestError

if TYPE_CHECKING:
    from cip_bt.sim import World

GRIPPER_ACTIONS = ("toggle", "open", "close")
"""What a command may do to the gripper."""


class TeleopError(RequestError):
    """A teleoperation command that cannot be taken (400 malformed, 409 no recording,
    422 outside the limits); nothing was changed."""


@dataclass(frozen=True)
class TeleopLimits:
    """The bounds of teleoperation.

    Attributes:
        max_linear: the largest linear speed a command may ask [m/s].
        max_angular: the largest angular speed a command may ask [rad/s].
        max_duration: the longest a command's velocity lasts [s].
        low: the workspace's lower corner (x, y, z) [m]; targets stay inside it.
        high: the workspace's upper corner (x, y, z) [m].
        max_seconds: the longest a recording runs [s].
    """

    max_linear: float = 0.2
    max_angular: float = 1.0
    max_duration: float = 1.0
    low: tuple[float, float, float] = (0.2, -0.5, 0.0)
    high: tuple[float, float, float] = (0.8, 0.5, 0.6)
    max_seconds: float = 120.0

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {
            "max_linear": self.max_linear,
            "max_angular": self.max_angular,
            "max_duration": self.max_duration,
            "low": list(self.low),
            "high": list(self.high),
            "max_seconds": self.max_seconds,
        }


@dataclass(frozen=True)
class TeleopCommand:
    """One teleoperation command.

    Attributes:
        linear: linear velocity (3,) in the world frame [m/s].
        angular: angular velocity (3,) in the world frame [rad/s].
        duration: how long the velocity lasts [s], unless a newer command replaces it.
        gripper: ``"toggle"``, ``"open"``, ``"close"`` or None (leave it).
    """

    linear: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    duration: float = 0.3
    gripper: str | None = None


def _vector(body: Mapping[str, Any], key: str) -> tuple[float, float, float]:
    value = body.get(key, [0.0, 0.0, 0.0])
    if (
        not isinstance(value, list)
        or len(value) != 3
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        or not all(math.isfinite(v) for v in value)
    ):
        raise TeleopError(f"{key} must be a list of 3 finite numbers, got {value!r}", status=400)
    return (float(value[0]), float(value[1]), float(value[2]))


def parse_command(body: Any, limits: TeleopLimits) -> TeleopCommand:
    """The command a JSON body asks for, checked against ``limits``.

    Keys: ``linear`` and ``angular`` (3 numbers each, default zeros), ``duration``
    (seconds, default 0.3), ``gripper`` (one of :data:`GRIPPER_ACTIONS`, or absent).

    Raises:
        TeleopError: a body that is not such an object (400), or speeds or a duration
            beyond the limits (422).
    """
    if not isinstance(body, dict):
        raise TeleopError("a teleoperation command must be a JSON object", status=400)
    unknown = sorted(set(body) - {"linear", "angular", "duration", "gripper"})
    if unknown:
        raise TeleopError(f"unknown keys {unknown}; keys: linear, angular, duration, "
                          "gripper", status=400)
    linear, angular = _vector(body, "linear"), _vector(body, "angular")
    duration = body.get("duration", 0.3)
    if not isinstance(duration, (int, float)) or isinstance(duration, bool):
        raise TeleopError(f"duration must be a number, got {duration!r}", status=400)
    gripper = body.get("gripper")
    if gripper is not None and gripper not in GRIPPER_ACTIONS:
        raise TeleopError(f"gripper must be one of {GRIPPER_ACTIONS}, got {gripper!r}",
                          status=400)
    speed, turn = math.hypot(*linear), math.hypot(*angular)
    if speed > limits.max_linear:
        raise TeleopError(f"linear speed {speed:.3f} m/s is over the limit "
                          f"{limits.max_linear} m/s", status=422)
    if turn > limits.max_angular:
        raise TeleopError(f"angular speed {turn:.3f} rad/s is over the limit "
                          f"{limits.max_angular} rad/s", status=422)
    if not 0.0 <= duration <= limits.max_duration:
        raise TeleopError(f"duration {duration} s must be in [0, {limits.max_duration}] s",
                          status=422)
    return TeleopCommand(linear=linear, angular=angular, duration=float(duration),
                         gripper=gripper)


@dataclass
class _Latest:
    linear: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular: np.ndarray = field(default_factory=lambda: np.zeros(3))
    until: float = 0.0


class TeleopChannel:
    """Commands from the server's thread to the recording in the session's thread.

    Args:
        limits: the bounds commands are checked against.
    """

    def __init__(self, *, limits: TeleopLimits | None = None) -> None:
        self.limits = limits or TeleopLimits()
        self._lock = threading.Lock()
        self._latest = _Latest()
        self._gripper: list[str] = []
        self._recording = False
        self._finish = False
        self.commands = 0

    @property
    def recording(self) -> bool:
        """Whether a demonstration is being recorded."""
        return self._recording

    def submit(self, command: TeleopCommand) -> None:
        """Take a checked command; the velocity lasts ``command.duration`` from now.

        Raises:
            TeleopError: no demonstration is being recorded (409).
        """
        with self._lock:
            if not self._recording:
                raise TeleopError("no demonstration is being recorded: teleoperation "
                                  "moves the robot only while recording", status=409)
            latest = self._latest
            latest.linear = np.array(command.linear)
            latest.angular = np.array(command.angular)
            latest.until = time.monotonic() + command.duration
            if command.gripper is not None:
                self._gripper.append(command.gripper)
            self.commands += 1

    def begin(self) -> None:
        """Start taking commands (a recording starts): no velocity yet."""
        with self._lock:
            self._latest = _Latest()
            self._gripper = []
            self._finish = False
            self._recording = True

    def finish(self) -> None:
        """Ask the recording to end after its current tick.

        Raises:
            TeleopError: no demonstration is being recorded (409).
        """
        with self._lock:
            if not self._recording:
                raise TeleopError("no demonstration is being recorded", status=409)
            self._finish = True

    def end(self) -> None:
        """Stop taking commands (the recording ended)."""
        with self._lock:
            self._recording = False
            self._latest = _Latest()

    def poll(self) -> tuple[np.ndarray, np.ndarray, list[str], bool]:
        """The velocity now (zero once lapsed), the gripper actions since the last poll,
        and whether the recording should end."""
        with self._lock:
            latest = self._latest
            live = time.monotonic() < latest.until
            gripper, self._gripper = self._gripper, []
            zero = np.zeros(3)
            return (
                latest.linear if live else zero,
                latest.angular if live else zero,
                gripper,
                self._finish,
            )


class PoseIntegrator:
    """A pose target moved by velocities, kept inside the workspace.

    Args:
        sample: the state (15,) to start from: its pose, and its gripper as open or
            closed (h above 0 is closed).
        limits: the workspace.
        max_width: the gripper's opening width [m].
    """

    def __init__(self, sample: np.ndarray, *, limits: TeleopLimits, max_width: float) -> None:
        self.limits = limits
        self.low, self.high = np.array(limits.low), np.array(limits.high)
        self.position = np.clip(np.array(sample[POSITION], dtype=float), self.low, self.high)
        self.quaternion = quat_normalize(np.array(sample[ORIENTATION], dtype=float))
        self.closed = bool(sample[GRASP_STATUS] > 0.0)
        self.max_width = float(max_width)
        self.at_limit = False

    def gripper(self, action: str) -> None:
        """Apply one of :data:`GRIPPER_ACTIONS`."""
        self.closed = (not self.closed) if action == "toggle" else action == "close"

    def advance(self, linear: np.ndarray, angular: np.ndarray, dt: float) -> np.ndarray:
        """Move the target by the velocities for ``dt`` seconds; return it as a state."""
        wanted = self.position + np.asarray(linear) * dt
        self.position = np.clip(wanted, self.low, self.high)
        self.at_limit = bool(np.any(self.position != wanted))
        turn = float(np.linalg.norm(angular)) * dt
        if turn > 0.0:
            step = quat_from_axis_angle(np.asarray(angular), turn)
            turned = quat_normalize(quat_multiply(step, self.quaternion))
            self.quaternion = quat_align(turned, self.quaternion)
        return self.target()

    def target(self) -> np.ndarray:
        """The current target as a 15-D state (the wrench is not commanded)."""
        target = np.zeros(STATE_DIM)
        target[POSITION] = self.position
        target[ORIENTATION] = self.quaternion
        target[GRIPPER_WIDTH] = self.max_width
        target[GRASP_STATUS] = HOLDING if self.closed else NO_OBJECT
        return target


def record_teleoperation(world: World, channel: TeleopChannel) -> np.ndarray:
    """Record a demonstration teleoperated through ``channel``, one sample per tick.

    Runs until the channel is finished or :attr:`TeleopLimits.max_seconds` pass; the
    robot is held at the end, whatever ends it (an exception propagates).

    Returns:
        The measured 50 Hz state series, shape (N, 15).
    """
    from cip_bt.sim import Recorder

    robot = world.robot
    limits = channel.limits
    recorder = Recorder(world, max_samples=max(1, round(limits.max_seconds / world.period)))
    integrator = PoseIntegrator(robot.measure(), limits=limits,
                                max_width=world.config.gripper.max_width)
    robot.gripper_rule.reset()
    channel.begin()
    try:
        while len(recorder) < recorder.max_samples:
            linear, angular, gripper, finish = channel.poll()
            if finish:
                break
            for action in gripper:
                integrator.gripper(action)
            robot.command(integrator.advance(linear, angular, world.period))
            recorder.step()
    finally:
        channel.end()
        robot.hold()
        robot.gripper_rule.reset()
    return recorder.series()
