"""Observation keys of a demonstration file and how they map onto the 15-D state.

cip_bt writes five observation datasets per trial (and one derived for robomimic's
default low-dimensional configuration), and a sixth, ``object_colour`` (the camera's
feature ``cr, cg``), for trials of the vision layout; reading maps any file's
observation keys back onto :mod:`cip_bt.state`'s layout (the vision layout when the
file has ``object_colour``) and says, line by line, which key became which dimension.
Dimensions no key provides are refused, or filled with a constant only when the caller
asks for it (``fill``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from cip_bt.state import (
    BASE_LAYOUT,
    DIMENSION_NAMES,
    GRASP_STATUS,
    GRIPPER_WIDTH,
    HOLDING,
    MOVING,
    NO_OBJECT,
    ORIENTATION,
    POSITION,
    VISION,
    VISION_LAYOUT,
    WRENCH,
    StateLayout,
)

QUAT_ORDER = "xyzw"
"""The quaternion order cip_bt writes (robomimic's and robosuite's); the state is w-first."""

QUAT_ORDERS = {"xyzw": [3, 0, 1, 2], "wxyz": [0, 1, 2, 3]}
"""Per order the columns that give ``qw, qx, qy, qz``."""

POS, QUAT, WRENCH_KEY, WIDTH, GRASP = (
    "robot0_eef_pos",
    "robot0_eef_quat",
    "robot0_eef_wrench",
    "robot0_gripper_width",
    "robot0_grasp",
)
QPOS, FORCE_KEY, TORQUE_KEY = "robot0_gripper_qpos", "robot0_eef_force", "robot0_eef_torque"
COLOUR = "object_colour"
"""The camera's feature of a trial of the vision layout: (N, 2), ``cr, cg``."""

OBS_KEYS = (POS, QUAT, WRENCH_KEY, WIDTH, GRASP, QPOS)
"""The observation keys cip_bt writes, in the order it writes them (a policy's inputs)."""

WIDTHS: dict[str, int] = {
    POS: 3, QUAT: 4, WRENCH_KEY: 6, WIDTH: 1, GRASP: 1, QPOS: 2, FORCE_KEY: 3, TORQUE_KEY: 3,
    COLOUR: 2,
}
"""The columns of each observation key reading may map onto the state."""

STATE_LAYOUT: dict[str, list[str]] = {
    POS: ["x", "y", "z"],
    QUAT: ["qx", "qy", "qz", "qw"],
    WRENCH_KEY: ["fx", "fy", "fz", "tx", "ty", "tz"],
    WIDTH: ["g"],
    GRASP: ["h"],
}
"""The keys cip_bt writes and the state dimensions each holds, in column order (and
``object_colour``: ``cr, cg`` for the vision layout, :data:`COLOUR_LAYOUT`)."""

COLOUR_LAYOUT: dict[str, list[str]] = {COLOUR: ["cr", "cg"]}
"""The key a trial of the vision layout adds to :data:`STATE_LAYOUT`."""

FILLABLE: dict[str, slice] = {
    "wrench": WRENCH,
    "g": slice(GRIPPER_WIDTH, GRIPPER_WIDTH + 1),
    "h": slice(GRASP_STATUS, GRASP_STATUS + 1),
}
"""Dimensions that ``fill`` may set to a constant (pose never: it is the motion itself)."""


def state_to_obs(states: np.ndarray) -> dict[str, np.ndarray]:
    """The observation datasets of one trial (N, 15) or (N, 17), in the order they are
    written.

    ``robot0_gripper_qpos`` holds the two finger positions of a Panda hand as robosuite
    reports them, ``(+g/2, -g/2)``; their difference gives ``g`` back exactly. A trial
    of the vision layout adds ``object_colour``.
    """
    x = np.asarray(states, dtype=np.float64)
    g = x[:, GRIPPER_WIDTH : GRIPPER_WIDTH + 1]
    out = {
        POS: x[:, POSITION],
        QUAT: x[:, ORIENTATION][:, [1, 2, 3, 0]],
        WRENCH_KEY: x[:, WRENCH],
        WIDTH: g,
        GRASP: x[:, GRASP_STATUS : GRASP_STATUS + 1],
        QPOS: np.concatenate([0.5 * g, -0.5 * g], axis=1),
    }
    if x.shape[1] == VISION_LAYOUT.dim:
        out[COLOUR] = x[:, VISION]
    return out


@dataclass(frozen=True)
class _Source:
    """Where some dimensions of the state come from."""

    dims: slice
    keys: tuple[str, ...]
    line: str
    take: Callable[[Mapping[str, np.ndarray]], np.ndarray]


@dataclass(frozen=True)
class ObsMapping:
    """How a file's observation keys become the 15-D state.

    Attributes:
        sources: per block of dimensions, the keys it is read from.
        ignored: observation keys no dimension uses.
        lines: one line per source and for the ignored keys, for a person.
        layout: the state's layout: the vision layout when ``object_colour`` is read.
    """

    sources: tuple[_Source, ...]
    ignored: tuple[str, ...]
    lines: tuple[str, ...]
    layout: StateLayout = BASE_LAYOUT

    @property
    def keys(self) -> tuple[str, ...]:
        """The observation keys the state is read from."""
        return tuple(key for source in self.sources for key in source.keys)

    @staticmethod
    def width(key: str) -> int:
        """The columns observation ``key`` must have (N, width)."""
        return WIDTHS[key]

    def states(self, obs: Mapping[str, np.ndarray], n: int) -> np.ndarray:
        """The (n, D) series of its layout from the arrays of the keys this mapping reads."""
        out = np.empty((n, self.layout.dim))
        for source in self.sources:
            out[:, source.dims] = source.take(obs)
        return out


def resolve_mapping(
    shapes: Mapping[str, tuple[int, ...]],
    *,
    quat_order: str | None,
    fill: Mapping[str, float],
    where: str,
) -> ObsMapping:
    """Decide which observation key gives which dimension.

    Args:
        shapes: the observation keys of a trial and their shapes (N, k).
        quat_order: the order the file states for ``robot0_eef_quat``; None assumes
            robomimic's ``xyzw`` (and the mapping says so).
        fill: constants for dimensions no key provides (keys of :data:`FILLABLE`).
        where: the file and group, for error messages.

    Raises:
        ValueError: a needed key missing, of the wrong shape, or an unknown order; the
            message names ``where`` and the key.
    """
    keys = _Keys(shapes, where, check_fill(fill))
    for key, what in ((POS, "position"), (QUAT, "orientation")):
        if not keys.has(key):
            raise ValueError(
                f"{where}: no {key!r} (the end-effector {what}); it cannot be filled, "
                "every trial needs it"
            )
    sources = [
        keys.direct(POS, POSITION),
        _orientation(keys, quat_order),
        keys.first_of(
            "wrench",
            lambda: keys.direct(WRENCH_KEY, WRENCH) if keys.has(WRENCH_KEY) else None,
            lambda: _force_torque(keys) if keys.has(FORCE_KEY, TORQUE_KEY) else None,
            wanted=f"expected {WRENCH_KEY} (N, 6) or {FORCE_KEY} and {TORQUE_KEY} (N, 3) each",
        ),
        keys.first_of(
            "g",
            lambda: keys.direct(WIDTH, FILLABLE["g"]) if keys.has(WIDTH) else None,
            lambda: _finger_positions(keys) if keys.has(QPOS) else None,
            wanted=f"expected {WIDTH} (N, 1) or {QPOS} (N, 2)",
        ),
        keys.first_of(
            "h",
            lambda: keys.direct(GRASP, FILLABLE["h"]) if keys.has(GRASP) else None,
            wanted=f"expected {GRASP} (N, 1), the grasp status in "
            f"{{{NO_OBJECT:g}, {MOVING:g}, {HOLDING:g}}}",
        ),
    ]
    layout = BASE_LAYOUT
    if keys.has(COLOUR):
        sources.append(keys.direct(COLOUR, VISION))
        layout = VISION_LAYOUT
    used = {key for source in sources for key in source.keys}
    derived = {QPOS} if WIDTH in used else set()
    ignored = tuple(sorted(set(shapes) - used - derived))
    lines = [source.line for source in sources]
    if derived & set(shapes):
        lines.append(f"{QPOS}: not read ({WIDTH} gives g)")
    if ignored:
        lines.append("ignored: " + ", ".join(ignored))
    return ObsMapping(sources=tuple(sources), ignored=ignored, lines=tuple(lines), layout=layout)


class _Keys:
    """A trial's observation keys and shapes, checked as they are used."""

    def __init__(self, shapes: Mapping[str, tuple[int, ...]], where: str, fill: dict) -> None:
        self.shapes = shapes
        self.where = where
        self.fill = fill

    def has(self, *keys: str) -> bool:
        return all(key in self.shapes for key in keys)

    def need(self, key: str, k: int) -> None:
        shape = tuple(self.shapes[key])
        if len(shape) != 2 or shape[1] != k:
            raise ValueError(f"{self.where}/{key}: expected shape (N, {k}), got {shape}")

    def direct(self, key: str, dims: slice) -> _Source:
        """``key`` holds ``dims`` as they are."""
        names = VISION_LAYOUT.dimension_names[dims]
        self.need(key, len(names))
        line = f"{key} (N, {len(names)}) -> {', '.join(names)}"
        return _Source(dims, (key,), line, lambda o: o[key])

    def first_of(self, name: str, *options: Callable[[], _Source | None], wanted: str):
        """The first option the file has, else the fill constant, else refused."""
        for option in options:
            source = option()
            if source is not None:
                return source
        dims = _dims(FILLABLE[name])
        if name not in self.fill:
            raise ValueError(
                f"{self.where}: no key for {dims} ({wanted}); fill it with a constant only "
                f"if you mean to (fill {name}=VALUE, cip-bt dataset import --fill {name}=VALUE)"
            )
        value = self.fill[name]
        line = f"{dims}: filled with {value:g} (fill {name}={value:g})"
        return _Source(FILLABLE[name], (), line, lambda o: value)


def _orientation(keys: _Keys, quat_order: str | None) -> _Source:
    keys.need(QUAT, 4)
    order = quat_order or QUAT_ORDER
    if order not in QUAT_ORDERS:
        raise ValueError(
            f"{keys.where}/{QUAT}: quat_order {order!r} is not one of {sorted(QUAT_ORDERS)}"
        )
    columns = QUAT_ORDERS[order]
    said = "" if quat_order else ", order not stated: robomimic's assumed"
    line = f"{QUAT} (N, 4), order {order}{said} -> qw, qx, qy, qz"
    return _Source(ORIENTATION, (QUAT,), line, lambda o: o[QUAT][:, columns])


def _force_torque(keys: _Keys) -> _Source:
    keys.need(FORCE_KEY, 3)
    keys.need(TORQUE_KEY, 3)
    line = f"{FORCE_KEY} (N, 3) -> fx, fy, fz; {TORQUE_KEY} (N, 3) -> tx, ty, tz"
    return _Source(
        WRENCH,
        (FORCE_KEY, TORQUE_KEY),
        line,
        lambda o: np.concatenate([o[FORCE_KEY], o[TORQUE_KEY]], axis=1),
    )


def _finger_positions(keys: _Keys) -> _Source:
    keys.need(QPOS, 2)
    line = f"{QPOS} (N, 2), two finger positions -> g = qpos[:, 0] - qpos[:, 1]"
    return _Source(FILLABLE["g"], (QPOS,), line, lambda o: o[QPOS][:, :1] - o[QPOS][:, 1:])


def check_fill(fill: Mapping[str, float] | None) -> dict[str, float]:
    """Validate fill constants: known names, finite numbers, h one of -1, 0, 1.

    Raises:
        ValueError: an unknown name or a bad value.
    """
    out: dict[str, float] = {}
    for name, value in (fill or {}).items():
        if name not in FILLABLE:
            raise ValueError(f"fill: {name!r} cannot be filled; fillable: {', '.join(FILLABLE)}")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise ValueError(f"fill {name}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"fill {name}: expected a finite number, got {value}")
        if name == "h" and value not in (NO_OBJECT, MOVING, HOLDING):
            raise ValueError(f"fill h: the grasp status is -1, 0 or 1, got {value}")
        if name == "g" and value < 0.0:
            raise ValueError(f"fill g: a finger distance is >= 0, got {value}")
        out[name] = float(value)
    return out


def _dims(part: slice) -> str:
    names = DIMENSION_NAMES[part]
    return names[0] if len(names) == 1 else f"{names[0]}..{names[-1]}"
