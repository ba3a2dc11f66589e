"""Recording the 50 Hz state series of a world.

The simulation runs at 1 kHz. The robot's 50 Hz sample is the state at the end of
each tick, i.e. every 20th physics sample; the wrench in it is low-pass filtered at
1 kHz first (15 Hz cutoff), so little above the 25 Hz Nyquist frequency folds into
it. A :class:`Recorder` steps the world tick by tick and keeps those samples.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cip_bt.state import CONTROL_RATE_HZ

if TYPE_CHECKING:
    from cip_bt.sim.world import World


class Recorder:
    """Steps a world and collects the measured state after each tick.

    Args:
        world: the world to step.
        max_samples: a recording longer than this raises RuntimeError (a runaway loop).
    """

    def __init__(self, world: World, *, max_samples: int = int(CONTROL_RATE_HZ * 120)) -> None:
        self.world = world
        self.max_samples = max_samples
        self._samples: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self._samples)

    def step(self) -> np.ndarray:
        """Advance the world one tick and record and return the measured state."""
        if len(self._samples) >= self.max_samples:
            raise RuntimeError(f"recording exceeds max_samples = {self.max_samples}")
        self.world.step()
        sample = self.world.robot.measure()
        self._samples.append(sample)
        return sample

    def series(self) -> np.ndarray:
        """The recorded samples, shape (N, D) of the robot's layout (15, or 17 with a
        camera)."""
        if not self._samples:
            return np.zeros((0, self.world.robot.layout.dim))
        return np.array(self._samples)

    def clear(self) -> None:
        """Forget the recorded samples."""
        self._samples = []
