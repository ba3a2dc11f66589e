"""The wrist force-torque sensor: filtering and removal of the hand's own weight.

PyBullet reports the reaction of the fixed joint between flange and hand in the hand's
link frame: the force with which the flange holds the hand, and the torque about the
hand link's centre of mass. Like a real sensor's internal filter, the reading is
low-pass filtered in the sensor frame at the physics rate (the readings of a tick
are collected and filtered in one product, which equals the step-by-step filter).
At each 50 Hz sample it is moved to the sensor origin, rotated into the world frame,
and the weight of the hand and fingers is removed. What remains is the external
wrench acting on the hand: a held box of mass m gives f_z = -m g, pressing down onto
a surface gives a positive f_z.
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY = np.array([0.0, 0.0, -9.81])
"""Gravitational acceleration in the world frame [m/s^2]."""


class WristSensor:
    """Filters the raw joint reaction and turns it into the external wrench.

    Args:
        hand_mass: mass of the hand and fingers [kg].
        hand_com: their centre of mass in the hand frame [m], shape (3,).
        link_com: the hand link's centre of mass in the hand frame [m], shape (3,); the
            point the raw torque is taken about.
        cutoff_frequency: first-order low-pass cutoff [Hz].
        time_step: the interval between raw readings [s].
    """

    def __init__(
        self,
        *,
        hand_mass: float,
        hand_com: np.ndarray,
        link_com: np.ndarray,
        cutoff_frequency: float,
        time_step: float,
    ) -> None:
        if hand_mass <= 0.0:
            raise ValueError(f"hand_mass must be positive, got {hand_mass}")
        self.hand_mass = float(hand_mass)
        self.hand_com = np.asarray(hand_com, dtype=np.float64)
        self.link_com = np.asarray(link_com, dtype=np.float64)
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff_frequency * time_step)
        self.filtered = np.zeros(6)
        self._decay = 1.0 - self.alpha
        self._weights = self._block_weights(1)
        self._block_decay = self._decay
        # Rows: support force, support torque (hand frame), link and hand centres of mass.
        self._local = np.zeros((4, 3))
        self._local[2] = self.link_com
        self._local[3] = self.hand_com
        self._weight_z = self.hand_mass * GRAVITY[2]

    def reset(self, *, rotation: np.ndarray) -> None:
        """Start the filter at the reading of the unloaded hand at rest in ``rotation``."""
        weight = rotation.T @ (self.hand_mass * GRAVITY)
        support = -weight
        # The joint's moment about the link's centre of mass balances the weight's.
        torque = -np.cross(self.hand_com - self.link_com, weight)
        self.filtered = np.concatenate([support, torque])

    def update(self, raws: list[tuple[float, ...]]) -> None:
        """Feed the raw readings (fx, fy, fz, tx, ty, tz), hand frame, of a block of steps.

        Equal to running the first-order filter once per reading, in one product.
        """
        n = len(raws)
        if n == 0:
            return
        if n != len(self._weights):
            self._weights = self._block_weights(n)
            self._block_decay = self._decay**n
        filtered = self._weights.dot(np.array(raws))
        filtered += self._block_decay * self.filtered
        self.filtered = filtered

    def _block_weights(self, n: int) -> np.ndarray:
        return self.alpha * (1.0 - self.alpha) ** np.arange(n - 1, -1, -1, dtype=np.float64)

    def external_wrench(self, rotation: np.ndarray) -> np.ndarray:
        """The filtered external wrench (6,) at the sensor origin, world frame.

        Args:
            rotation: the hand's orientation in the world frame, shape (3, 3).
        """
        # One product rotates the support force and torque and both centres of mass.
        local = self._local
        local[:2] = self.filtered.reshape(2, 3)
        (sx, sy, sz), (tx, ty, tz), (lx, ly, lz), (hx, hy, hz) = local.dot(rotation.T).tolist()
        wz = self._weight_z
        # Balance on the hand: support + weight + external = 0 when at rest; the weight
        # (0, 0, wz) acts at the hand's centre of mass, the support about the link's.
        return np.array([
            -sx,
            -sy,
            -sz - wz,
            -tx - (ly * sz - lz * sy) - hy * wz,
            -ty - (lz * sx - lx * sz) + hx * wz,
            -tz - (lx * sy - ly * sx),
        ])
