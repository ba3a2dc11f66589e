"""Trials recorded at another rate, resampled to cip_bt's 50 Hz control rate.

cip_bt tracks one sample per 50 Hz tick, so a trial recorded at another rate (robomimic's
robosuite datasets are recorded at 20 Hz) is resampled on the same time span: sample
``k`` of the result is at ``k / 50`` s, up to the last recorded sample's time. Between
two recorded samples the orientation follows the quaternion slerp (the shorter arc),
position, wrench and finger distance ``g`` are interpolated linearly, and the grasp
status ``h`` is held: a discrete status is never averaged, each resampled step takes
the status of the last recorded sample at or before it.
"""

from __future__ import annotations

import numpy as np

from cip_bt.state import GRASP_STATUS, ORIENTATION, quat_align

METHOD = (
    "orientation by quaternion slerp; position, wrench and g linearly; "
    "h held from the last recorded sample"
)
"""How :func:`resample` fills the new steps, as the import reports it."""

_TOLERANCE = 1e-9


def resampled_length(n: int, rate_hz: float, target_hz: float) -> int:
    """Samples of a trial of ``n`` samples at ``rate_hz`` resampled to ``target_hz``."""
    if n <= 1:
        return n
    return int(np.floor((n - 1) * target_hz / rate_hz + _TOLERANCE)) + 1


def resample(states: np.ndarray, rate_hz: float, target_hz: float) -> np.ndarray:
    """``states`` (N, 15) at ``rate_hz``, resampled to ``target_hz`` on the same span.

    Returns:
        (M, 15) with M = :func:`resampled_length`; the first sample is the first
        recorded one, and so is the last when the span is a whole number of steps.
    """
    x = np.asarray(states, dtype=np.float64)
    m = resampled_length(len(x), rate_hz, target_hz)
    if len(x) <= 1 or rate_hz == target_hz:
        return x.copy()
    position = np.arange(m) * (rate_hz / target_hz)
    lower = np.minimum(np.floor(position + _TOLERANCE).astype(np.int64), len(x) - 2)
    fraction = np.clip(position - lower, 0.0, 1.0)[:, None]
    a, b = x[lower], x[lower + 1]
    out = a + fraction * (b - a)
    out[:, ORIENTATION] = _slerp(a[:, ORIENTATION], b[:, ORIENTATION], fraction)
    held = np.where(fraction[:, 0] >= 1.0 - _TOLERANCE, lower + 1, lower)
    out[:, GRASP_STATUS] = x[held, GRASP_STATUS]
    return out


def _slerp(q0: np.ndarray, q1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Row-wise slerp of unit quaternions (M, 4) by fractions ``s`` (M, 1)."""
    q0 = q0 / np.linalg.norm(q0, axis=1, keepdims=True)
    q1 = quat_align(q1 / np.linalg.norm(q1, axis=1, keepdims=True), q0)
    dot = np.clip(np.sum(q0 * q1, axis=1, keepdims=True), -1.0, 1.0)
    theta = np.arccos(dot)
    sin_theta = np.sin(theta)
    near = sin_theta < 1e-6  # (nearly) the same rotation: the linear blend is exact
    safe = np.where(near, 1.0, sin_theta)
    w0 = np.where(near, 1.0 - s, np.sin((1.0 - s) * theta) / safe)
    w1 = np.where(near, s, np.sin(s * theta) / safe)
    q = w0 * q0 + w1 * q1
    return q / np.linalg.norm(q, axis=1, keepdims=True)
