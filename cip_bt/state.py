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

A :class:`StateLayout` names the dimensions of a sample and their modalities. The
constants above are the :data:`BASE_LAYOUT`; a robot with a camera measures the
:data:`VISION_LAYOUT`, the base dimensions followed by the chromaticity ``cr, cg`` of the
object its camera watches (modality ``vision``; :mod:`cip_bt.vision`). Every layout
begins with the base dimensions, so the indices above hold in all of them, and a model,
a graph or a robot carries its own layout.

Quaternions are scalar-first. ``q`` and ``-q`` are the same rotation, so every
trajectory is kept on one hemisphere and a measurement is flipped onto the hemisphere
of its reference before any comparison.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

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


@dataclass(frozen=True)
class StateLayout:
    """The dimensions of a state sample and the modalities they form.

    A layout is a value: two layouts are equal when their name, dimensions and
    modalities are. Every layout begins with the base layout's 15 dimensions and
    modalities (the constants of this module), so what holds of indices there holds
    in every layout; :data:`LAYOUTS` holds them by name.

    Attributes:
        name: what saved files call it ("base", "vision").
        dimension_names: the short name of each dimension, in order.
        modalities: each modality's index slice, in order; together they cover every
            dimension once.
    """

    name: str
    dimension_names: tuple[str, ...]
    modalities: Mapping[str, slice]

    def __post_init__(self) -> None:
        parts = dict(self.modalities)
        covered = [i for part in parts.values() for i in range(part.start, part.stop)]
        if covered != list(range(len(self.dimension_names))):
            raise ValueError(f"layout {self.name!r}: modalities must cover each dimension once")
        object.__setattr__(self, "modalities", MappingProxyType(parts))

    def __hash__(self) -> int:
        return hash((self.name, self.dimension_names, tuple(self.modalities)))

    def __reduce__(self) -> tuple[type[StateLayout], tuple[str, tuple[str, ...], dict]]:
        # A read-only mapping does not pickle; its dict does.
        return (StateLayout, (self.name, self.dimension_names, dict(self.modalities)))

    @property
    def dim(self) -> int:
        """The length of a sample."""
        return len(self.dimension_names)

    @property
    def modality_names(self) -> tuple[str, ...]:
        """The modalities, in order."""
        return tuple(self.modalities)

    @property
    def sizes(self) -> tuple[int, ...]:
        """How many dimensions each modality has, in order."""
        return tuple(part.stop - part.start for part in self.modalities.values())

    def describe(self) -> str:
        """``name (D-D: modality, ...)``, for messages."""
        return f"{self.name} ({self.dim}-D: {', '.join(self.modalities)})"

    def check_modality(self, modality: str, *, name: str = "modality") -> str:
        """Return ``modality`` if it is one of this layout's, else raise ``ValueError``."""
        if modality not in self.modalities:
            raise ValueError(
                f"{name} must be one of {sorted(self.modalities)} (the {self.name} layout), "
                f"got {modality!r}"
            )
        return modality

    def to_dict(self) -> dict[str, object]:
        """Plain values: ``layout`` (the name), ``dimensions`` (their names, in order) and
        ``modalities`` (each one's first and last-plus-one index), as saved graphs keep
        it."""
        return {
            "layout": self.name,
            "dimensions": list(self.dimension_names),
            "modalities": {k: [part.start, part.stop] for k, part in self.modalities.items()},
        }

    def extends(self, other: StateLayout) -> bool:
        """Whether this layout begins with ``other``'s dimensions and modalities."""
        mine = list(self.modalities.items())[: len(other.modalities)]
        return (
            self.dimension_names[: other.dim] == other.dimension_names
            and mine == list(other.modalities.items())
        )



BASE_LAYOUT = StateLayout("base", DIMENSION_NAMES, MODALITIES)
"""The 15-D sample of the paper: pose, wrench, gripper."""

VISION = slice(STATE_DIM, STATE_DIM + 2)
"""The chromaticity ``cr = r / (r + g + b)``, ``cg = g / (r + g + b)`` of the watched
object in a :data:`VISION_LAYOUT` sample (see :mod:`cip_bt.vision`)."""

VISION_LAYOUT = StateLayout(
    "vision", (*DIMENSION_NAMES, "cr", "cg"), {**MODALITIES, "vision": VISION}
)
"""The base sample and a camera's feature: 17-D, modalities pose, wrench, gripper, vision."""

LAYOUTS: dict[str, StateLayout] = {layout.name: layout for layout in (BASE_LAYOUT, VISION_LAYOUT)}
"""Every layout by name; the order is each one's code in saved arrays (new ones go last)."""


def layout_named(name: str, *, where: str = "layout") -> StateLayout:
    """The layout called ``name``; ValueError naming ``where`` and the known layouts."""
    if name not in LAYOUTS:
        raise ValueError(f"{where}: unknown state layout {name!r} (known: {', '.join(LAYOUTS)})")
    return LAYOUTS[name]


def layout_of_width(
    width: int, *, where: str = "x", default: StateLayout | None = None
) -> StateLayout:
    """The layout whose samples have ``width`` dimensions (layouts differ in width);
    ``default`` for a width no layout has, when given (a check then says what is wrong).

    Raises:
        ValueError: no layout has that width and there is no default; the message names
            ``where`` and the widths.
    """
    for layout in LAYOUTS.values():
        if layout.dim == width:
            return layout
    if default is not None:
        return default
    known = ", ".join(f"{layout.dim} ({layout.name})" for layout in LAYOUTS.values())
    raise ValueError(f"{where} has {width} dimensions; a state sample has {known}")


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
    layout: StateLayout = BASE_LAYOUT,
) -> np.ndarray:
    """Validate a state sample (D,) or a series (N, D) of ``layout`` and return it as
    float64 (D = 15 for the base layout).

    The quaternion part of every sample is normalised; the input is never modified.

    Args:
        x: one sample or a series of samples.
        name: the argument name used in error messages.
        min_steps: the least number of samples a series must have.
        layout: the samples' layout.

    Raises:
        ValueError: wrong shape, NaN or inf values, too few samples, or a quaternion
            whose norm is further than ``QUATERNION_NORM_TOLERANCE`` from 1.
    """
    arr = np.array(x, dtype=np.float64, copy=True)
    dim = layout.dim
    if arr.ndim not in (1, 2) or arr.shape[-1] != dim:
        which = "" if layout == BASE_LAYOUT else f" (the {layout.describe()} layout)"
        raise ValueError(f"{name} must have shape ({dim},) or (N, {dim}){which}, got {arr.shape}")
    series = arr.reshape(-1, dim)
    if series.shape[0] < min_steps:
        raise ValueError(
            f"{name} must have at least {min_steps} samples, got {series.shape[0]}"
        )
    finite = np.isfinite(series)
    if not finite.all():
        step, dim = np.argwhere(~finite)[0]
        raise ValueError(
            f"{name} contains NaN or inf (first at step {step}, "
            f"dimension {layout.dimension_names[dim]})"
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
