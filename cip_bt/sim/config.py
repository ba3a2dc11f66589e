"""Robot description and controller parameters, read from a robot YAML file.

The bundled Panda is ``robots/panda.yaml``. Every field is checked before
anything is simulated: its type (a boolean is not a number), that it is finite and in a
plausible range, that the physics step divides the 50 Hz control period, and that every
joint index names a joint of the right kind in the URDF itself (PyBullet numbers joints
in the URDF's order). Unknown fields are refused. Each problem raises
:class:`RobotConfigError` naming the file and the field.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import pybullet_data
import yaml

from cip_bt.data import ROBOTS_DIR
from cip_bt.errors import RobotConfigError
from cip_bt.state import CONTROL_RATE_HZ

DEFAULT_ROBOT = ROBOTS_DIR / "panda.yaml"
"""The Panda description used unless another file is given."""

TIME_STEP_RANGE = (1e-4, 1e-2)
"""The physics time steps [s] accepted: 0.1 ms to 10 ms."""

ARM_JOINT_KINDS = ("revolute", "continuous")
FINGER_JOINT_KINDS = ("prismatic",)
SENSOR_JOINT_KINDS = ("fixed",)


@dataclass(frozen=True)
class ImpedanceParams:
    """Cartesian impedance parameters.

    Attributes:
        translational_stiffness: k_trans [N/m].
        rotational_stiffness: k_rot [Nm/rad].
        damping_ratio: zeta of the damping law built from the Cartesian mass matrix.
        nullspace_stiffness: joint posture spring [Nm/rad].
        nullspace_damping: joint posture damper [Nms/rad].
        joint_damping: damping of every arm joint, not projected [Nms/rad].
        max_position_error: the spring's position error is capped at this [m].
        max_rotation_error: the spring's rotation error is capped at this [rad].
    """

    translational_stiffness: float
    rotational_stiffness: float
    damping_ratio: float
    nullspace_stiffness: float
    nullspace_damping: float
    joint_damping: float
    max_position_error: float
    max_rotation_error: float


@dataclass(frozen=True)
class SetpointParams:
    """Limits of the setpoint interpolator.

    Attributes:
        max_linear_speed: [m/s].
        max_angular_speed: [rad/s].
        max_linear_acceleration: [m/s^2], limits how fast the speed rises and falls.
        max_angular_acceleration: [rad/s^2].
    """

    max_linear_speed: float
    max_angular_speed: float
    max_linear_acceleration: float
    max_angular_acceleration: float


@dataclass(frozen=True)
class GripperParams:
    """Parallel-gripper parameters.

    Attributes:
        max_width: widest opening [m].
        finger_speed: speed of each finger [m/s].
        grasp_force: force limit of each finger when closing [N].
        empty_width: closed narrower than this [m], the gripper holds nothing.
        moving_speed: width rate [m/s] above which the gripper counts as moving.
        width_deadband: smaller changes of the open width [m] are not commanded.
        slip_width: once holding, the status stays HOLDING until the width leaves the
            grasp width by more than this [m] (the object slipped) or the gripper opens.
    """

    max_width: float
    finger_speed: float
    grasp_force: float
    empty_width: float
    moving_speed: float
    width_deadband: float
    slip_width: float


@dataclass(frozen=True)
class RobotConfig:
    """Everything the simulation needs to know about the robot.

    Attributes:
        urdf: path of the URDF inside ``pybullet_data`` (or an absolute path).
        arm_joints: PyBullet indices of the seven arm joints.
        finger_joints: PyBullet indices of the two finger joints.
        sensor_joint: PyBullet index of the fixed joint carrying the wrist F/T sensor.
        tcp_frame: URDF link name of the tool centre point.
        impedance: controller gains.
        torque_limits: joint torque limits [Nm], shape (7,).
        runaway_joint_speed: joint speed [rad/s] taken as a blow-up.
        setpoint: interpolation limits.
        gripper: gripper parameters.
        sensor_cutoff_frequency: wrench low-pass cutoff [Hz].
        time_step: physics step [s].
        steps_per_tick: physics steps per 50 Hz tick.
        solver_iterations: constraint solver iterations per physics step.
    """

    urdf: str
    arm_joints: tuple[int, ...]
    finger_joints: tuple[int, int]
    sensor_joint: int
    tcp_frame: str
    impedance: ImpedanceParams
    torque_limits: np.ndarray
    runaway_joint_speed: float
    setpoint: SetpointParams
    gripper: GripperParams
    sensor_cutoff_frequency: float
    time_step: float
    steps_per_tick: int
    solver_iterations: int


def urdf_file(urdf: str) -> Path:
    """The URDF file a description's ``urdf`` field names (inside ``pybullet_data``)."""
    return Path(pybullet_data.getDataPath()) / urdf


@dataclass(frozen=True)
class _Urdf:
    """What the description is checked against: the URDF's joints in order, its links."""

    path: Path
    joints: tuple[tuple[str, str], ...]
    links: frozenset[str]


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        return f"{value!r} (text)"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    if value is None:
        return "nothing"
    return repr(value)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


class _Fields:
    """Typed field access; every error names the file and the field."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, where: str, message: str) -> RobotConfigError:
        return RobotConfigError(f"{self.path}: {where}: {message}")

    def only(self, mapping: dict[str, Any], names: Any, where: str = "") -> None:
        unknown = sorted(str(k) for k in set(mapping) - set(names))
        if unknown:
            label = f"{where}.{unknown[0]}" if where else unknown[0]
            raise self.error(label, f"unknown field (known: {', '.join(names)})")

    def take(self, mapping: dict[str, Any], key: str, where: str = "") -> tuple[Any, str]:
        label = f"{where}.{key}" if where else key
        if key not in mapping:
            raise self.error(label, "missing")
        return mapping[key], label

    def section(self, raw: dict[str, Any], key: str, names: Any) -> dict[str, Any]:
        value, label = self.take(raw, key)
        if not isinstance(value, dict):
            raise self.error(label, f"expected a mapping, got {_describe(value)}")
        self.only(value, names, key)
        return value

    def number(
        self, value: Any, where: str, *, low: float = 0.0, high: float | None = None
    ) -> float:
        """A finite number > low (or in [low, high] when high is given)."""
        wanted = f"> {low:g}" if high is None else f"in [{low:g}, {high:g}]"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint = ""
            if isinstance(value, str) and _is_float(value):
                hint = f"; YAML reads {value} as text, write it with a point (e.g. 1.0e-3)"
            raise self.error(
                where, f"expected a finite number {wanted}, got {_describe(value)}{hint}"
            )
        number = float(value)
        inside = number > low if high is None else low <= number <= high
        if not (math.isfinite(number) and inside):
            raise self.error(where, f"expected a finite number {wanted}, got {_describe(value)}")
        return number

    def integer(self, value: Any, where: str, *, low: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise self.error(where, f"expected an integer >= {low}, got {_describe(value)}")
        return int(value)

    def text(self, value: Any, where: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.error(where, f"expected a name, got {_describe(value)}")
        return value

    def items(self, value: Any, where: str, count: int) -> list[Any]:
        if not isinstance(value, list) or len(value) != count:
            got = f"{len(value)} items" if isinstance(value, list) else _describe(value)
            raise self.error(where, f"expected a list of {count}, got {got}")
        return value

    def params(self, cls: type, raw: dict[str, Any], key: str) -> Any:
        """A section whose fields are all finite positive numbers, as ``cls``."""
        names = [item.name for item in fields(cls)]
        section = self.section(raw, key, names)
        values = {}
        for name in names:
            value, label = self.take(section, name, key)
            values[name] = self.number(value, label)
        return cls(**values)

    def joint(self, value: Any, where: str, urdf: _Urdf, kinds: tuple[str, ...]) -> int:
        """A PyBullet joint index that exists in the URDF and is of one of ``kinds``."""
        index = self.integer(value, where, low=0)
        count = len(urdf.joints)
        if index >= count:
            raise self.error(
                where,
                f"joint {index} does not exist: {urdf.path} has {count} joints (0-{count - 1})",
            )
        name, kind = urdf.joints[index]
        if kind not in kinds:
            raise self.error(
                where, f"joint {index} ({name}) is {kind}, expected {' or '.join(kinds)}"
            )
        return index

    def joints(
        self, raw: dict[str, Any], key: str, count: int, urdf: _Urdf, kinds: tuple[str, ...]
    ) -> tuple[int, ...]:
        value, label = self.take(raw, key)
        items = self.items(value, label, count)
        indices = tuple(self.joint(v, f"{label}[{i}]", urdf, kinds) for i, v in enumerate(items))
        if len(set(indices)) != len(indices):
            raise self.error(label, f"lists a joint twice: {list(indices)}")
        return indices

    def urdf(self, raw: dict[str, Any]) -> _Urdf:
        value, label = self.take(raw, "urdf")
        path = urdf_file(self.text(value, label))
        if not path.is_file():
            raise self.error(label, f"no URDF file at {path}")
        try:
            root = ElementTree.parse(path).getroot()
        except ElementTree.ParseError as exc:
            raise self.error(label, f"{path} is not valid XML ({exc})") from None
        if root.tag != "robot":
            raise self.error(label, f"{path} is not a URDF (no <robot> element)")
        joints = tuple((str(j.get("name")), str(j.get("type"))) for j in root.findall("joint"))
        links = frozenset(str(link.get("name")) for link in root.findall("link"))
        return _Urdf(path=path, joints=joints, links=links)


_TOP_LEVEL = (
    "urdf",
    "arm_joints",
    "finger_joints",
    "sensor_joint",
    "tcp_frame",
    "impedance",
    "torque_limits",
    "runaway_joint_speed",
    "setpoint",
    "gripper",
    "sensor",
    "physics",
)


def _read(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RobotConfigError(f"{path}: no such robot description") from None
    except UnicodeDecodeError as exc:
        raise RobotConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise RobotConfigError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise RobotConfigError(f"{path}: not valid YAML ({problem}{where})") from None
    if not isinstance(raw, dict):
        raise RobotConfigError(f"{path}: expected a mapping at the top level")
    return raw


def _physics(fields: _Fields, raw: dict[str, Any]) -> tuple[float, int, int]:
    physics = fields.section(raw, "physics", ("time_step", "steps_per_tick", "solver_iterations"))
    low, high = TIME_STEP_RANGE
    dt = fields.number(*fields.take(physics, "time_step", "physics"), low=low, high=high)
    steps = fields.integer(*fields.take(physics, "steps_per_tick", "physics"), low=1)
    iterations = fields.integer(*fields.take(physics, "solver_iterations", "physics"), low=1)
    period = 1.0 / CONTROL_RATE_HZ
    if not math.isclose(steps * dt, period, rel_tol=1e-9):
        raise fields.error(
            "physics.steps_per_tick",
            f"{steps} steps of {dt:g} s make {steps * dt * 1e3:g} ms, not the control "
            f"period of {period * 1e3:g} ms ({CONTROL_RATE_HZ:g} Hz)",
        )
    return dt, steps, iterations


def load_robot_config(path: str | Path = DEFAULT_ROBOT) -> RobotConfig:
    """Read and validate a robot description.

    Args:
        path: the YAML file; the bundled Panda by default.

    Raises:
        RobotConfigError: a file that is missing or not YAML, a missing, unknown,
            mistyped or out-of-range field, or a joint the URDF does not have; the
            message names the file and the field.
    """
    path = Path(path)
    raw = _read(path)
    fields = _Fields(path)
    fields.only(raw, _TOP_LEVEL)
    urdf = fields.urdf(raw)
    arm = fields.joints(raw, "arm_joints", 7, urdf, ARM_JOINT_KINDS)
    fingers = fields.joints(raw, "finger_joints", 2, urdf, FINGER_JOINT_KINDS)
    sensor_joint = fields.joint(*fields.take(raw, "sensor_joint"), urdf, SENSOR_JOINT_KINDS)
    tcp_frame = fields.text(*fields.take(raw, "tcp_frame"))
    if tcp_frame not in urdf.links:
        raise fields.error("tcp_frame", f"{urdf.path} has no link {tcp_frame!r}")
    value, label = fields.take(raw, "torque_limits")
    limits = [
        fields.number(v, f"{label}[{i}]") for i, v in enumerate(fields.items(value, label, 7))
    ]
    sensor = fields.section(raw, "sensor", ("cutoff_frequency",))
    time_step, steps, iterations = _physics(fields, raw)
    return RobotConfig(
        urdf=str(raw["urdf"]),
        arm_joints=arm,
        finger_joints=(fingers[0], fingers[1]),
        sensor_joint=sensor_joint,
        tcp_frame=tcp_frame,
        impedance=fields.params(ImpedanceParams, raw, "impedance"),
        torque_limits=np.asarray(limits, dtype=np.float64),
        runaway_joint_speed=fields.number(*fields.take(raw, "runaway_joint_speed")),
        setpoint=fields.params(SetpointParams, raw, "setpoint"),
        gripper=fields.params(GripperParams, raw, "gripper"),
        sensor_cutoff_frequency=fields.number(*fields.take(sensor, "cutoff_frequency", "sensor")),
        time_step=time_step,
        steps_per_tick=steps,
        solver_iterations=iterations,
    )
