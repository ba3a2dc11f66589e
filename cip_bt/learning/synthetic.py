"""Seeded synthetic demonstrations with known structure, sampled at 50 Hz.

Three actions, each a list of keyframes joined by minimum-jerk segments:

* :func:`reach`: from a home pose to above an object, turning 30 degrees about z; the
  gripper stays open (h = -1) and the wrench is zero, so six dimensions are constant.
* :func:`grasp`: the reach, then the fingers close from the open width to the object's
  width; h goes -1 -> 0 (closing) -> 1 (held).
* :func:`grasp_and_lift`: the grasp, then a 15 cm lift carrying ``load_kg``: f_z is
  offset by ``-load_kg * 9.81`` N while the object hangs in the gripper.

:func:`with_colour` appends a camera's feature (the vision layout) to any of them.

Options make a demonstration and its robot repetition differ like real ones:
``time_scale`` stretches the whole action, ``warp`` bends its timing smoothly (a
monotone warp whose slope varies by up to ``warp``), ``offset`` moves the object by up
to that many metres in x and y, and ``noise`` scales the sensor noise
:data:`SENSOR_NOISE`. With the defaults (no stretch, no warp, no offset) a trial follows
the nominal timing: it is what a robot tracking a model fitted on a default-timed
demonstration measures.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cip_bt.state import (
    CONTROL_RATE_HZ,
    FORCE,
    GRASP_STATUS,
    GRIPPER_WIDTH,
    HOLDING,
    MOVING,
    NO_OBJECT,
    ORIENTATION,
    POSITION,
    STATE_DIM,
    TORQUE,
    quat_from_axis_angle,
)
from cip_bt.validation import check_scalar

GRAVITY = 9.81
"""Gravitational acceleration [m/s^2]."""

SENSOR_NOISE: np.ndarray = np.array(
    [2e-4] * 3 + [3e-4] * 4 + [0.1] * 3 + [0.01] * 3 + [2e-4, 0.0]
)
"""Standard deviation of the simulated sensor noise per dimension at ``noise=1``.

The grasp status h is discrete and carries no noise.
"""
SENSOR_NOISE.setflags(write=False)

COLOUR_NOISE = 5e-4
"""Standard deviation of the simulated chromaticity noise at ``noise=1`` (:func:`with_colour`):
below the vision noise floor, as the other dimensions' noise is below theirs."""

HOME = (0.45, 0.0, 0.40)
"""Start position of every action [m]."""
OBJECT = (0.55, 0.10, 0.12)
"""Nominal grasp position of the object [m]."""
OPEN_WIDTH = 0.08
"""Finger distance of the open gripper [m]."""
LIFT = 0.15
"""Height of the lift [m]."""

# Columns of a keyframe: time [s], x, y, z [m], yaw [rad], width [m], h, load fraction.
_TIME, _POS, _YAW, _WIDTH, _STATUS, _LOAD = 0, slice(1, 4), 4, 5, 6, 7
_TURN = np.pi / 6


def reach(*, seed: int = 0, **variation: float) -> np.ndarray:
    """A 3 s reach from :data:`HOME` to above :data:`OBJECT`, gripper open.

    Args:
        seed: seeds the noise, the warp and the object offset.
        **variation: ``time_scale``, ``warp``, ``noise``, ``offset``, ``rate_hz``; see
            the module documentation.

    Returns:
        The trial, shape (N, 15), N = round(3 * time_scale * rate_hz) + 1.
    """
    keys = [
        _key(0.0, HOME, 0.0, OPEN_WIDTH, NO_OBJECT),
        _key(2.5, OBJECT, _TURN, OPEN_WIDTH, NO_OBJECT),
        _key(3.0, OBJECT, _TURN, OPEN_WIDTH, NO_OBJECT),
    ]
    return _render(keys, seed=seed, load_kg=0.0, **variation)


def grasp(*, seed: int = 0, width: float = 0.04, **variation: float) -> np.ndarray:
    """A 2 s reach to :data:`OBJECT`, then the fingers close on an object ``width`` wide.

    h is -1 until 2 s, 0 while closing (2-2.6 s), then 1. The trial lasts 3.5 s.
    Arguments as for :func:`reach`.
    """
    keys = [*_grasp_keys(width), _key(3.5, OBJECT, _TURN, width, HOLDING)]
    return _render(keys, seed=seed, load_kg=0.0, **variation)


def grasp_and_lift(
    *, seed: int = 0, load_kg: float = 0.5, width: float = 0.04, **variation: float
) -> np.ndarray:
    """The grasp, then a lift of :data:`LIFT` carrying ``load_kg``; 6 s in all.

    The load is taken over in the first 0.3 s of the lift (3.0-3.3 s): from then on f_z
    reads ``-load_kg * GRAVITY`` more. The lift ends at 5 s; the arm holds until 6 s.
    Other arguments as for :func:`reach`.
    """
    x, y, z = OBJECT
    keys = [
        *_grasp_keys(width),
        _key(3.0, OBJECT, _TURN, width, HOLDING),
        _key(3.3, (x, y, z + 0.01), _TURN, width, HOLDING, load=1.0),
        _key(5.0, (x, y, z + LIFT), _TURN, width, HOLDING, load=1.0),
        _key(6.0, (x, y, z + LIFT), _TURN, width, HOLDING, load=1.0),
    ]
    return _render(keys, seed=seed, load_kg=load_kg, **variation)


def demonstration_and_repetition(
    action: Callable[..., np.ndarray] = grasp_and_lift,
    *,
    seed: int = 0,
    **options: float,
) -> tuple[np.ndarray, np.ndarray]:
    """A demonstration with nominal timing and a robot repetition that differs from it.

    The repetition takes 8 % longer, is warped by 0.2, places the object up to 2 mm
    elsewhere and has its own noise (seed + 1000).

    Args:
        action: :func:`reach`, :func:`grasp` or :func:`grasp_and_lift`.
        seed: the demonstration's seed.
        **options: further keyword arguments for ``action`` (e.g. ``load_kg``).
    """
    demonstration = action(seed=seed, **options)
    repetition = action(seed=seed + 1000, time_scale=1.08, warp=0.2, offset=0.002, **options)
    return demonstration, repetition


def time_warp(trial: np.ndarray, *, n_steps: int, warp: float = 0.0, seed: int = 0) -> np.ndarray:
    """Resample a trial onto ``n_steps`` samples along a smooth monotone warp.

    Positions, forces and widths are interpolated linearly, quaternions too (then
    normalised), and h takes the value of the nearest sample, so it stays discrete.
    """
    n = len(trial)
    u = _warp(np.linspace(0.0, 1.0, n_steps), warp=warp, rng=np.random.default_rng(seed))
    source = u * (n - 1)
    out = np.empty((n_steps, trial.shape[1]))
    for dim in range(trial.shape[1]):
        out[:, dim] = np.interp(source, np.arange(n), trial[:, dim])
    out[:, ORIENTATION] /= np.linalg.norm(out[:, ORIENTATION], axis=1, keepdims=True)
    out[:, GRASP_STATUS] = trial[np.rint(source).astype(int), GRASP_STATUS]
    return out


def with_colour(
    trial: np.ndarray, chromaticity: tuple[float, float], *, noise: float = 1.0, seed: int = 0
) -> np.ndarray:
    """``trial`` (N, 15) with a camera's feature appended: the watched object's
    chromaticity ``(cr, cg)`` and white noise of ``noise`` times :data:`COLOUR_NOISE`, a
    series (N, 17) of the vision layout (:data:`~cip_bt.state.VISION_LAYOUT`)."""
    rng = np.random.default_rng(seed)
    colour = np.asarray(chromaticity, dtype=np.float64) + noise * COLOUR_NOISE * (
        rng.standard_normal((len(trial), 2))
    )
    return np.concatenate([np.asarray(trial, dtype=np.float64), colour], axis=1)


def _key(
    time: float,
    position: tuple[float, float, float],
    yaw: float,
    width: float,
    status: float,
    *,
    load: float = 0.0,
) -> tuple[float, ...]:
    """A keyframe; ``status`` holds from this keyframe until the next."""
    return (time, *position, yaw, width, status, load)


def _grasp_keys(width: float) -> list[tuple[float, ...]]:
    return [
        _key(0.0, HOME, 0.0, OPEN_WIDTH, NO_OBJECT),
        _key(2.0, OBJECT, _TURN, OPEN_WIDTH, MOVING),
        _key(2.6, OBJECT, _TURN, width, HOLDING),
    ]


def _warp(u: np.ndarray, *, warp: float, rng: np.random.Generator) -> np.ndarray:
    """Monotone map of [0, 1] onto itself whose slope is 1 + a cos(.), |a| <= warp < 1."""
    check_scalar(warp, "warp", float, min_val=0, max_val=1, include_boundaries="left")
    a = rng.uniform(-warp, warp)
    phase = rng.uniform(0.0, 2.0 * np.pi)
    return u + a * (np.sin(2.0 * np.pi * u + phase) - np.sin(phase)) / (2.0 * np.pi)


def _render(
    keys: list[tuple[float, ...]],
    *,
    seed: int,
    load_kg: float,
    time_scale: float = 1.0,
    warp: float = 0.0,
    noise: float = 1.0,
    offset: float = 0.0,
    rate_hz: float = CONTROL_RATE_HZ,
) -> np.ndarray:
    for name, value in (("time_scale", time_scale), ("rate_hz", rate_hz)):
        check_scalar(value, name, float, min_val=0, include_boundaries="right")
    for name, value in (("noise", noise), ("offset", offset)):
        check_scalar(value, name, float, min_val=0)
    rng = np.random.default_rng(seed)
    table = np.array(keys, dtype=np.float64)
    table[1:, 1:3] += rng.uniform(-offset, offset, size=2)  # the object moved; home did not
    duration = table[-1, _TIME]
    n_steps = int(round(duration * time_scale * rate_hz)) + 1
    times = duration * _warp(np.linspace(0.0, 1.0, n_steps), warp=warp, rng=rng)

    segment = np.clip(np.searchsorted(table[:, _TIME], times, side="right") - 1, 0, len(table) - 2)
    start, stop = table[segment], table[segment + 1]
    s = np.clip((times - start[:, _TIME]) / (stop[:, _TIME] - start[:, _TIME]), 0.0, 1.0)
    blend = (s**3 * (10.0 - 15.0 * s + 6.0 * s**2))[:, None]  # minimum jerk
    smooth = start + blend * (stop - start)

    trial = np.zeros((n_steps, STATE_DIM))
    trial[:, POSITION] = smooth[:, _POS]
    trial[:, ORIENTATION] = [quat_from_axis_angle([0.0, 0.0, 1.0], yaw) for yaw in smooth[:, _YAW]]
    trial[:, FORCE.start + 2] = -load_kg * GRAVITY * smooth[:, _LOAD]
    trial[:, TORQUE] = 0.0
    trial[:, GRIPPER_WIDTH] = smooth[:, _WIDTH]
    trial[:, GRASP_STATUS] = np.where(s >= 1.0, stop[:, _STATUS], start[:, _STATUS])

    trial += noise * SENSOR_NOISE * rng.standard_normal((n_steps, STATE_DIM))
    trial[:, ORIENTATION] /= np.linalg.norm(trial[:, ORIENTATION], axis=1, keepdims=True)
    return trial
