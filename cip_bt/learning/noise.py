"""Sensor-resolution noise floor: how learning regularises constant dimensions.

A demonstration often holds some dimensions exactly constant over an action: the grasp
status h stays -1 while nothing is held, a force or torque that never changes, a gripper
that never moves. Two trials that agree exactly in such a dimension give it zero
variance, so the learned covariance would be singular and any measured difference would
be an infinitely large Mahalanobis distance. Real sensors cannot tell apart values closer
than their resolution, so learning never believes a spread below it:

* every covariance ``Sigma_t`` of an action model gets ``diag(noise_floor**2)`` added
  after GMR, so each dimension's standard deviation is at least its floor and every
  modality block is positive definite;
* z-normalisation before DTW and before EM divides by ``max(std, noise_floor)``, so a
  dimension that only carries sensor noise is not blown up to unit variance.

The default values are one standard deviation of what the sensors of a torque-controlled
arm with a wrist force-torque sensor and a parallel gripper can reproduce from one
execution to the next:

==================  ===========  =================================================
dimension           floor        reasoning
==================  ===========  =================================================
position            1 mm         repeatability of re-placed objects and of tracking
quaternion          2e-3         per component; a rotation of about 0.23 degrees
force               1 N          a wrist sensor on a moving arm: the hand's inertia
                                 and the fingers' contact forces when they close
                                 vary by about a newton between executions
torque              0.1 Nm       the same at a lever of about 10 cm
finger distance     1 mm         gripper width reading and grasp repeatability
grasp status h      0.05         h is discrete (-1, 0, 1): a change is 20 floors
==================  ===========  =================================================
"""

from __future__ import annotations

import numpy as np

from cip_bt.state import STATE_DIM

DEFAULT_NOISE_FLOOR: np.ndarray = np.array(
    [1e-3] * 3 + [2e-3] * 4 + [1.0] * 3 + [0.1] * 3 + [1e-3, 0.05]
)
"""Per-dimension sensor-resolution standard deviation, shape (15,), in state units."""
DEFAULT_NOISE_FLOOR.setflags(write=False)


def check_noise_floor(noise_floor: np.ndarray | None, *, name: str = "noise_floor") -> np.ndarray:
    """Return a validated copy of ``noise_floor``, or of the default when it is None.

    Raises:
        ValueError: not shape (15,), or not finite and strictly positive everywhere.
    """
    if noise_floor is None:
        return DEFAULT_NOISE_FLOOR.copy()
    floor = np.array(noise_floor, dtype=np.float64, copy=True)
    if floor.shape != (STATE_DIM,):
        raise ValueError(f"{name} must have shape ({STATE_DIM},), got {floor.shape}")
    if not (np.isfinite(floor).all() and (floor > 0.0).all()):
        raise ValueError(f"{name} must be finite and > 0 in every dimension, got {floor}")
    return floor
