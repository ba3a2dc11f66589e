"""A teacher whose first demonstration comes from a recording."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cip_bt.records import AnomalyRecord
from cip_bt.state import BASE_LAYOUT, CONTROL_RATE_HZ, STATE_DIM, check_states, layout_of_width
from cip_bt.teaching.teacher import Choice, Teacher

if TYPE_CHECKING:
    from cip_bt.graph import MergeMatch, TaskGraph
    from cip_bt.sim import World


class RecordedTeacher:
    """Gives a recorded demonstration first, then lets ``teacher`` do everything else.

    A session's initial demonstration is then the recorded one (for example the first
    demonstration of a file read by :func:`cip_bt.dataset.read_dataset`); the robot
    repeats it from its home pose as it would a live one. Later demonstrations, the
    answers at anomalies and restoring the scene are ``teacher``'s.

    Args:
        teacher: who teaches the rest.
        demonstration: the recorded series (N, 15), or (N, 17) with a camera's
            feature, sampled at the control rate.
        source: where the recording comes from, for :meth:`describe`.

    Raises:
        ValueError: ``demonstration`` is not a valid (N, 15) series.
    """

    def __init__(self, teacher: Teacher, demonstration: np.ndarray, *, source: str = "") -> None:
        series = np.array(demonstration, dtype=np.float64, copy=True)
        if series.ndim != 2:
            raise ValueError(f"demonstration must have shape (N, {STATE_DIM}), got {series.shape}")
        layout = layout_of_width(series.shape[1], default=BASE_LAYOUT)
        check_states(series, name="demonstration", min_steps=2, layout=layout)  # kept as given
        self.teacher = teacher
        self.demonstration = series
        self.source = str(source)
        self.used = False

    def describe(self) -> str:
        """One line: what the first demonstration is."""
        seconds = len(self.demonstration) / CONTROL_RATE_HZ
        origin = f" from {self.source}" if self.source else ""
        return f"the first demonstration is recorded{origin} ({seconds:.1f} s)"

    def demonstrate(self, world: World) -> np.ndarray:
        """The recording the first time, then ``teacher``'s demonstrations."""
        if not self.used:
            self.used = True
            return self.demonstration.copy()
        return self.teacher.demonstrate(world)

    def choose(self, anomaly: AnomalyRecord, *, world: World, graph: TaskGraph) -> Choice:
        """``teacher``'s answer."""
        return self.teacher.choose(anomaly, world=world, graph=graph)

    def restore(self, world: World) -> None:
        """``teacher`` restores the scene."""
        self.teacher.restore(world)

    def merge(self, match: MergeMatch, *, world: World, graph: TaskGraph) -> bool:
        """``teacher``'s answer."""
        return self.teacher.merge(match, world=world, graph=graph)
