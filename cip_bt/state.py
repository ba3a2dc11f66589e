"""The 15-D state sample of the paper (Sect. 4.1) and quaternion helpers.

A state sample is ``x = [p, o, f, tau, g, h]`` with

==========  ====================================  ========
index       name                                  modality
==========  ====================================  ========
0-2         position x, y, z [m]                  pose
3-6         orientation qw, qx, qy, qz            pose
7-9         force fx, fy, fz [N]                  wrench
10-12       torque tx, ty, tz [Nm]                wrench
13          gripper finger distance g [m]         gripper
14          grasp status h                        gripper
==========  ====================================  ========

Quaternions are scalar-first. ``q`` and ``-q`` are the same rotation, so every
trajectory is kept on one hemisphere and a measurement is flipped onto the hemisphere
of its reference before any comparison.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from cip_bt.validation import check_scalar

STATE_DIM = 15
"""Length of a state sample."""

CONTROL_RATE_HZ = 50.0
"""The rate of ticks, measurements and commands: a state series has one sample per tick."""

POSITION = slice(0, 3)
ORIENTATION = slice(3, 7)
FORCE = slice(7, 10)
TORQUE = slice(10, 13)
WRENCH = slice(7, 13)
GRIPPER_WIDTH = 13
GRASP_STATUS = 14

MODALITIES: dict[str, slice] = {
    "pose": slice(0, 7),
    "wrench": slice(7, 13),
    "gripper": slice(13, 15),
}
"""Sensor modalities monitored separately (Sect. 4.2), as index slices into a sample."""

DIMENSION_NAMES: tuple[str, ...] = (
    "x", "y", "z", "qw", "qx", "qy", "qz",
    "fx", "fy", "fz", "tx", "ty", "tz", "g", "h",
)
"""Short names of the 15 dimensions, in order."""

NO_OBJECT = -1.0
"""Grasp status h: the gripper holds nothing."""
MOVING = 0.0
"""Grasp status h: the gripper is closing or opening."""
HOLDING = 1.0
"""Grasp status h: the fingers stopped on an object with grasp force."""

HELD_ABOVE = 0.5
"""A learned mean h above this (halfway from MOVING to HOLDING) counts as holding."""

QUATERNION_NORM_TOLERANCE = 0.05
"""A quaternion whose norm differs from 1 by more than this is rejected, not normalised."""

GRASP_STATUS_TOLERANCE = 1e-3
"""How far a measured h may be from -1, 0 or 1 and still be that status: a robot
started at a learned mean (``model.mean[0]``) measures GMR's smoothed h, e.g.
-0.99999699 (the shipped graphs: within 3e-6), while the statuses are a whole 1 apart."""


def modality_of(index: int) -> str:
    """Return the name of the modality that dimension ``index`` belongs to."""
    check_scalar(index, "index", int, min_val=0, max_val=STATE_DIM - 1)
    for name, part in MODALITIES.items():
        if part.start <= index < part.stop:
            return name
    raise ValueError(f"index must be in [0, {STATE_DIM}), got {index}")


def check_modality(modality: str, *, name: str = "modality") -> str:
    """Return ``modality`` if it names a modality, else raise ``ValueError``."""
    if modality not in MODALITIES:
        raise ValueError(
            f"{name} must be one of {sorted(MODALITIES)}, got {modality!r}"
        )
    return modality


def held_steps(series: np.ndarray) -> np.ndarray:
    """The steps of a state series (N, 15), e.g. a model's mean, that hold an object.

    Returns their indices, ascending: where the grasp status h is above
    :data:`HELD_ABOVE`.
    """
    return np.flatnonzero(np.asarray(series)[:, GRASP_STATUS] > HELD_ABOVE)


def check_states(
    x: np.ndarray,
    *,
    name: str = "x",
    min_steps: int = 1,
) -> np.ndarray:
    """Validate a state sample (15,) or a series (N, 15) and return it as float64.

    The quaternion part of every sample is normalised; the input is never modified.

    Args:
        x: one sample or a series of samples.
        name: the argument name used in error messages.
        min_steps: the least number of samples a series must have.

    Raises:
        ValueError: wrong shape, NaN or inf values, too few samples, or a quaternion
            whose norm is further than ``QUATERNION_NORM_TOLERANCE`` from 1.
    """
    arr = np.array(x, dtype=np.float64, copy=True)
    if arr.ndim not in (1, 2) or arr.shape[-1] != STATE_DIM:
        raise ValueError(
            f"{name} must have shape ({STATE_DIM},) or (N, {STATE_DIM}), got {arr.shape}"
        )
    series = arr.reshape(-1, STATE_DIM)
    if series.shape[0] < min_steps:
        raise ValueError(
            f"{name} must have at least {min_steps} samples, got {series.shape[0]}"
        )
    finite = np.isfinite(series)
    if not finite.all():
        step, dim = np.argwhere(~finite)[0]
        raise ValueError(
            f"{name} contains NaN or inf (first at step {step}, "
            f"dimension {DIMENSION_NAMES[dim]})"
        )
    norms = np.linalg.norm(series[:, ORIENTATION], axis=1)
    bad = np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE
    if bad.any():
        step = int(np.argmax(bad))
        raise ValueError(
            f"{name} has a quaternion of norm {norms[step]:.3f} at step {step}; "
            f"expected a unit quaternion (norm within {QUATERNION_NORM_TOLERANCE} of 1)"
        )
    series[:, ORIENTATION] /= norms[:, None]
    return series.reshape(arr.shape)


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Return ``q`` (..., 4) scaled to unit norm."""
    q = np.asarray(q, dtype=np.float64)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm == 0.0):
        raise ValueError("q must not be the zero quaternion")
    return q / norm


def quat_align(q: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Flip quaternions ``q`` (..., 4) onto the hemisphere of ``reference`` (..., 4).

    ``q`` and ``-q`` are the same rotation; after alignment the dot product with the
    reference is non-negative, so Euclidean and Mahalanobis distances are meaningful.
    """
    q = np.asarray(q, dtype=np.float64)
    dot = np.sum(q * np.asarray(reference, dtype=np.float64), axis=-1, keepdims=True)
    return np.where(dot < 0.0, -q, q)


def quat_continuous(qs: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
    """Make a quaternion series (N, 4) continuous: each sample on its predecessor's side.

    Args:
        qs: the series.
        reference: if given, the first sample is first put on this hemisphere.
    """
    out = np.array(qs, dtype=np.float64, copy=True)
    if out.ndim != 2 or out.shape[1] != 4:
        raise ValueError(f"qs must have shape (N, 4), got {out.shape}")
    if len(out) == 0:
        return out
    if reference is not None:
        out[0] = quat_align(out[0], reference)
    # Sign flips are the cumulative parity of the negative neighbour products.
    dots = np.sum(out[1:] * out[:-1], axis=1)
    signs = np.cumprod(np.where(dots < 0.0, -1.0, 1.0))
    out[1:] *= signs[:, None]
    return out


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of scalar-first quaternions (..., 4)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse, for unit quaternions) of ``q`` (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle in radians between unit quaternions ``a`` and ``b`` (..., 4)."""
    dot = np.abs(np.sum(np.asarray(a) * np.asarray(b), axis=-1))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def quat_slerp(q0: np.ndarray, q1: np.ndarray, s: float | np.ndarray) -> np.ndarray:
    """Spherical linear interpolation from ``q0`` (s = 0) to ``q1`` (s = 1).

    Takes the short way: ``q1`` is first flipped onto the hemisphere of ``q0``.
    ``s`` may be an array; the result then has shape ``s.shape + (4,)``.
    """
    q0 = quat_normalize(q0)
    q1 = quat_align(quat_normalize(q1), q0)
    s = np.asarray(s, dtype=np.float64)[..., None]
    dot = float(np.clip(np.dot(q0, q1), -1.0, 1.0))
    if dot > 0.9995:
        # Nearly parallel: linear interpolation is exact to rounding and avoids 0/0.
        return quat_normalize(q0 + s * (q1 - q0))
    theta = np.arccos(dot)
    sin_theta = np.sin(theta)
    return (np.sin((1.0 - s) * theta) * q0 + np.sin(s * theta) * q1) / sin_theta


def quat_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Scalar-first ``[w, x, y, z]`` to scalar-last ``[x, y, z, w]`` (PyBullet's order)."""
    q = np.asarray(q, dtype=np.float64)
    return q[..., [1, 2, 3, 0]]


def quat_from_xyzw(q: np.ndarray) -> np.ndarray:
    """Scalar-last ``[x, y, z, w]`` (PyBullet's order) to scalar-first ``[w, x, y, z]``."""
    q = np.asarray(q, dtype=np.float64)
    return q[..., [3, 0, 1, 2]]


def quat_from_axis_angle(axis: npt.ArrayLike, angle: float) -> np.ndarray:
    """Unit quaternion of a rotation by ``angle`` radians about ``axis``."""
    axis = np.asarray(axis, dtype=np.float64)
    norm = np.linalg.norm(axis)
    if norm == 0.0:
        raise ValueError("axis must not be the zero vector")
    half = 0.5 * angle
    return np.concatenate([[np.cos(half)], np.sin(half) * axis / norm])


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion ``[w, x, y, z]``."""
    w, x, y, z = quat_normalize(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
