"""Robot description and controller parameters, read from ``cip_bt/data/robots/panda.yaml``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cip_bt.data import ROBOTS_DIR

DEFAULT_ROBOT = ROBOTS_DIR / "panda.yaml"
"""The Panda description used unless another file is given."""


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
        urdf: path of the URDF inside ``pybullet_data``.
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


def _section(raw: dict[str, Any], key: str, path: Path) -> dict[str, Any]:
    value = raw.get(key)
    if not isinstance(value, dict):
        raise ValueError(f"{path}: field {key!r} must be a mapping")
    return value


def _positive(section: dict[str, Any], key: str, path: Path, where: str) -> float:
    if key not in section:
        raise ValueError(f"{path}: field {where}.{key} is missing")
    value = float(section[key])
    if not value > 0.0:
        raise ValueError(f"{path}: field {where}.{key} must be positive, got {value}")
    return value


def _params(cls: type, section: dict[str, Any], path: Path, where: str) -> Any:
    names = cls.__dataclass_fields__.keys()
    unknown = sorted(set(section) - set(names))
    if unknown:
        raise ValueError(f"{path}: unknown fields in {where}: {unknown}")
    values = {name: _positive(section, name, path, where) for name in names}
    return cls(**values)


def load_robot_config(path: str | Path = DEFAULT_ROBOT) -> RobotConfig:
    """Read and validate a robot description.

    Args:
        path: the YAML file; the bundled Panda by default.

    Raises:
        ValueError: a missing, unknown or out-of-range field, named with the file.
        FileNotFoundError: the file does not exist.
    """
    path = Path(path)
    with path.open(encoding="utf-8") as stream:
        raw = yaml.safe_load(stream)
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: expected a mapping at the top level")
    arm = tuple(int(j) for j in raw.get("arm_joints", ()))
    if len(arm) != 7:
        raise ValueError(f"{path}: field arm_joints must list 7 joints, got {len(arm)}")
    fingers = tuple(int(j) for j in raw.get("finger_joints", ()))
    if len(fingers) != 2:
        raise ValueError(f"{path}: field finger_joints must list 2 joints, got {len(fingers)}")
    limits = np.asarray(raw.get("torque_limits", ()), dtype=np.float64)
    if limits.shape != (7,) or not np.all(limits > 0.0):
        raise ValueError(f"{path}: field torque_limits must be 7 positive numbers")
    sensor = _section(raw, "sensor", path)
    physics = _section(raw, "physics", path)
    steps = int(physics.get("steps_per_tick", 0))
    if steps < 1:
        raise ValueError(f"{path}: field physics.steps_per_tick must be >= 1, got {steps}")
    iterations = int(physics.get("solver_iterations", 0))
    if iterations < 1:
        raise ValueError(
            f"{path}: field physics.solver_iterations must be >= 1, got {iterations}"
        )
    for key in ("urdf", "tcp_frame", "sensor_joint"):
        if key not in raw:
            raise ValueError(f"{path}: field {key!r} is missing")
    return RobotConfig(
        urdf=str(raw["urdf"]),
        arm_joints=arm,
        finger_joints=(fingers[0], fingers[1]),
        sensor_joint=int(raw["sensor_joint"]),
        tcp_frame=str(raw["tcp_frame"]),
        impedance=_params(ImpedanceParams, _section(raw, "impedance", path), path, "impedance"),
        torque_limits=limits,
        runaway_joint_speed=_positive(raw, "runaway_joint_speed", path, "robot"),
        setpoint=_params(SetpointParams, _section(raw, "setpoint", path), path, "setpoint"),
        gripper=_params(GripperParams, _section(raw, "gripper", path), path, "gripper"),
        sensor_cutoff_frequency=_positive(sensor, "cutoff_frequency", path, "sensor"),
        time_step=_positive(physics, "time_step", path, "physics"),
        steps_per_tick=steps,
        solver_iterations=iterations,
    )
