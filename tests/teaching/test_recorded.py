"""RecordedTeacher: the first demonstration from a recording, the rest from a person."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.learning.synthetic import grasp
from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.teaching import Choice, RecordedTeacher


class _Person:
    def __init__(self):
        self.calls = []

    def demonstrate(self, world):
        self.calls.append(("demonstrate", world))
        return np.zeros((3, 15))

    def choose(self, anomaly, *, world, graph):
        self.calls.append(("choose", anomaly, world, graph))
        return Choice.EXTEND

    def restore(self, world):
        self.calls.append(("restore", world))


def test_the_recording_comes_first_then_the_person():
    recorded, person = grasp(seed=0), _Person()
    teacher = RecordedTeacher(person, recorded, source="box.h5")
    first = teacher.demonstrate("world")
    assert np.array_equal(first, recorded) and person.calls == []
    first[:] = 0.0  # the caller's copy: the recording stays as it was
    assert teacher.demonstration[0, 0] != 0.0
    assert teacher.demonstrate("world").shape == (3, 15)
    assert teacher.choose("anomaly", world="world", graph="graph") == Choice.EXTEND
    teacher.restore("world")
    assert [c[0] for c in person.calls] == ["demonstrate", "choose", "restore"]
    assert teacher.describe() == (
        f"the first demonstration is recorded from box.h5 ({len(recorded) / CONTROL_RATE_HZ:.1f} s)"
    )


@pytest.mark.parametrize("bad", [np.zeros((5, 14)), np.full((5, 15), np.nan), np.zeros(15)])
def test_a_bad_recording_is_refused(bad):
    with pytest.raises(ValueError, match="demonstration"):
        RecordedTeacher(_Person(), bad)
