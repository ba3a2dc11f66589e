"""The scenes beyond the paper: three box widths, and a part that arrives late."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.sim import make_world
from cip_bt.sim.scenes import BoxSortingThree, LatePart, object_pose


def test_three_widths_have_three_spots_on_the_storage():
    scene = BoxSortingThree()
    assert sorted(scene.widths.values()) == [0.045, 0.055, 0.065]
    xs = sorted(float(spot[0]) for spot in scene.spots.values())
    assert min(np.diff(xs)) > 0.05 + 0.02  # a box's depth apart, and more
    with make_world("box-sorting-3", condition="medium-heavy", seed=3) as world:
        task = world.task()
        assert task.size[1] == pytest.approx(0.055) and not task.arriving
        assert np.allclose(task.goal[:2], scene.spots["medium"])


def _part(world) -> np.ndarray:
    return object_pose(world.client, world.task().object_id).position


def test_on_time_the_part_waits_at_the_pick_spot():
    with make_world("late-part", condition="on-time", seed=2) as world:
        scene = world.scene_object()
        assert not world.task().arriving
        assert np.hypot(*(_part(world)[:2] - scene.pick)) < 0.003
        for _ in range(50):
            world.step()
        assert np.hypot(*(_part(world)[:2] - scene.pick)) < 0.003


def test_late_the_part_is_sent_when_the_hand_comes_down_and_arrives_travel_over_speed_later():
    with make_world("late-part", condition="late", seed=2) as world:
        scene: LatePart = world.scene_object()
        start = _part(world)
        assert world.task().arriving and start[0] == pytest.approx(scene._spot[0] + scene.travel)
        for _ in range(100):  # the robot waits at home: nothing is sent
            world.step()
        assert np.allclose(_part(world)[:2], start[:2], atol=1e-4) and world.task().arriving
        top = scene.conveyor_top + scene.size[2]
        above = np.array([*scene._spot, top + scene.trigger_height + 0.01])
        scene.advance(2.0, above)
        assert scene._sent is None  # not low enough yet
        scene.advance(2.0, above - [0.0, 0.0, 0.02])
        assert scene._sent == 2.0
        scene.advance(2.0 + 2.5, above)
        halfway = scene.travel - 2.5 * scene.speed
        assert _part(world)[0] == pytest.approx(scene._spot[0] + halfway, abs=1e-6)
        assert world.task().arriving
        scene.advance(2.0 + scene.travel / scene.speed, above)
        assert not world.task().arriving
        for _ in range(25):
            world.step()
        assert np.hypot(*(_part(world)[:2] - scene._spot)) < 0.002
        world.reset("late", 2)  # a reset sends nothing, and puts the part back upstream
        assert world.task().arriving and scene._sent is None
        assert _part(world)[0] == pytest.approx(start[0], abs=1e-6)
