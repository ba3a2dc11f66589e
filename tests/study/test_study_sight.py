"""What tells the conditions apart, and whether a user sees it: in the simulated scenes."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.sim import make_world
from cip_bt.study.perception import Watch
from cip_bt.study.sight import Viewpoint, differing, in_sight, touched


@pytest.fixture(scope="module")
def sorting():
    with make_world("contact-sorting", seed=3) as world:
        yield world


def test_a_person_finds_what_differs_by_comparing_the_starts():
    with make_world("reorientation", seed=3) as world:
        assert differing(world, "aligned", "rotated", seed=5) == ("block",)  # turned
        assert differing(world, "aligned", "aligned", seed=5) == ()
        assert world.condition == "aligned"  # left reset to the condition asked for
    with make_world("contact-sorting", seed=3) as world:
        assert differing(world, "free", "occupied", seed=5) == ("occupant",)  # only there
        assert world.condition == "occupied"


def test_the_arm_hides_what_lies_behind_it_from_a_users_eye(sorting):
    differing(sorting, "free", "occupied", seed=5)
    occupant = sorting.scene_object().movables["occupant"]
    above = np.array([0.42, 0.20, 1.0])
    assert in_sight(sorting, above, occupant)
    hand = sorting.robot.measure()[:3]
    target = np.array([0.42, 0.20, 0.02])
    behind = target + 2.5 * (hand - target)  # the hand between the eye and the block
    assert not in_sight(sorting, behind, occupant)
    assert not touched(sorting, occupant, sorting.task().object_id)
    view = Viewpoint(azimuth=0.0, distance=1.2, height=0.8)
    assert view.eye == pytest.approx([1.65, 0.0, 0.8])


def test_a_watch_sees_the_difference_from_its_eye(sorting):
    names = differing(sorting, "free", "occupied", seed=5)
    seen = Watch(eye=np.array([0.42, 0.20, 1.0]), differing=names)
    blind = Watch(eye=None, differing=names)
    for _ in range(3):
        sorting.step()
        assert seen(sorting) is False and blind(sorting) is False
    assert seen.detector.times == {"seen": 0}
    assert blind.detector.times == {}
