"""The simulated users of the study: their seeds, and when a UIP user presses the button.

Users differ in their demonstrations (speed, pauses, via points: the scripted
demonstrator's seed) and, for UIP, in when they press the button. The press is drawn
relative to the first step at which the robot could sense the new condition
(``t_sense``, the t_thresh of the anomaly an unseen, monitored execution raises), from a
seeded distribution modelled on the paper's observation (Sect. 6.6.1): in task 1, 13 of
21 participants pressed before the gripper had closed, in task 2, 16 of 21 before the
robot could sense the occupied target. An early user presses :data:`EARLY_PRESS` steps
before ``t_sense``, a late one :data:`LATE_PRESS` steps after it (uniform ranges).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

EARLY_FRACTION = {"reorientation": 13 / 21, "contact-sorting": 16 / 21}
"""The share of users who press the UIP button before the robot can sense the change."""
EARLY_PRESS = (5, 75)
"""Steps before t_sense at which an early user presses (uniform, inclusive)."""
LATE_PRESS = (3, 20)
"""Steps after t_sense at which a late user presses (uniform, inclusive)."""


def task_key(task: str) -> int:
    """A stable number for a task, to derive seeds from."""
    return zlib.crc32(task.encode()) % 1000


@dataclass(frozen=True)
class SimulatedUser:
    """One simulated user of a study.

    Attributes:
        index: the user's number in the study, from 0.
        study_seed: the seed of the study.
    """

    index: int
    study_seed: int

    @property
    def seed(self) -> int:
        """The user's own seed: their demonstrations and their button press."""
        return self.study_seed * 1000 + self.index

    def session_seed(self, task: str) -> int:
        """The placements of the user's sessions on ``task``; the same for every method."""
        return self.seed * 1000 + task_key(task)

    def press_step(self, task: str, t_sense: int, n_steps: int) -> tuple[int, bool]:
        """When the user presses UIP's button on ``task``, and whether before ``t_sense``.

        The step is kept 10 steps inside the action of ``n_steps`` steps.
        """
        rng = np.random.default_rng([self.seed, task_key(task)])
        early = bool(rng.random() < EARLY_FRACTION.get(task, 0.5))
        if early:
            step = t_sense - int(rng.integers(EARLY_PRESS[0], EARLY_PRESS[1] + 1))
        else:
            step = t_sense + int(rng.integers(LATE_PRESS[0], LATE_PRESS[1] + 1))
        return int(min(max(step, 10), n_steps - 10)), early
