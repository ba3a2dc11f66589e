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
chromaticity cr,cg  1.5e-3       the vision layout's camera feature: its measured
                                 spread between runs (:data:`VISION_NOISE_FLOOR`)
==================  ===========  =================================================
"""

from __future__ import annotations

import numpy as np

from cip_bt.state import BASE_LAYOUT, VISION_LAYOUT, StateLayout

DEFAULT_NOISE_FLOOR: np.ndarray = np.array(
    [1e-3] * 3 + [2e-3] * 4 + [1.0] * 3 + [0.1] * 3 + [1e-3, 0.05]
)
"""Per-dimension sensor-resolution standard deviation, shape (15,), in state units."""
DEFAULT_NOISE_FLOOR.setflags(write=False)

VISION_NOISE_FLOOR: np.ndarray = np.array([0.0015, 0.0015])
"""The floor of the chromaticity ``cr, cg`` of a camera's feature (:mod:`cip_bt.vision`),
shape (2,): one standard deviation of the feature from one execution to the next, as
for the other sensors. It is what the simulated camera measures in the colour-sorting
scene over 200 placements and lights of each box at rest and 40 demonstrations of each
while the box is carried (``python -m cip_bt.sim.vision_spread``: standard deviations of
cr and cg 0.00148 and 0.00074 for the red box at rest, 0.00126 and 0.00063 carried;
0.00079 and 0.00078, 0.00065 and 0.00058 for the blue one), the largest rounded up to
two digits, for both coordinates. The feature's
ratios cancel the light; what remains is the 8-bit quantisation of the darker channels
(a red face at a third of full brightness reads about 26 levels of green, one level
being 4 % of it)."""
VISION_NOISE_FLOOR.setflags(write=False)


def default_noise_floor(layout: StateLayout = BASE_LAYOUT) -> np.ndarray:
    """The default floor of a layout's dimensions, a new array: :data:`DEFAULT_NOISE_FLOOR`,
    followed by :data:`VISION_NOISE_FLOOR` in the vision layout.

    Raises:
        ValueError: a layout this module knows no floor of.
    """
    if layout == BASE_LAYOUT:
        return DEFAULT_NOISE_FLOOR.copy()
    if layout == VISION_LAYOUT:
        return np.concatenate([DEFAULT_NOISE_FLOOR, VISION_NOISE_FLOOR])
    raise ValueError(f"no default noise floor for the {layout.describe()} layout; pass one")


def check_noise_floor(
    noise_floor: np.ndarray | None,
    *,
    name: str = "noise_floor",
    layout: StateLayout = BASE_LAYOUT,
) -> np.ndarray:
    """Return a validated copy of ``noise_floor``, or of the layout's default when it is
    None.

    Raises:
        ValueError: not one value per dimension of ``layout``, or not finite and strictly
            positive everywhere.
    """
    if noise_floor is None:
        return default_noise_floor(layout)
    floor = np.array(noise_floor, dtype=np.float64, copy=True)
    if floor.shape != (layout.dim,):
        raise ValueError(f"{name} must have shape ({layout.dim},), got {floor.shape}")
    if not (np.isfinite(floor).all() and (floor > 0.0).all()):
        raise ValueError(f"{name} must be finite and > 0 in every dimension, got {floor}")
    return floor
