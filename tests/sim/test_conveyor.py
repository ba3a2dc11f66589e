"""The conveyor: box sorting in teaching mode; on the line the belt's takt, the light
curtain, the feeder's overflow and the belt's end; what becomes of a part; snapshots of
the world restored into teaching mode."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from cip_bt.sim import make_world
from cip_bt.sim.conveyor import ConveyorSorting
from cip_bt.sim.scenes import object_pose
from cip_bt.sim.snapshot import restore_snapshot, take_snapshot

SCHEDULE = [("wide-light", 101), ("small-heavy", 102), ("wide-heavy", 103), ("small-light", 104)]
AWAY = np.array([0.45, 0.0, 0.30])  # the robot's hand at home: out of the curtain


def _pose(world, body) -> np.ndarray:
    pose = object_pose(world.client, body)
    return np.array([*pose.position, pose.yaw])


def test_teaching_mode_is_box_sorting_and_line_parts_sit_where_a_reset_puts_them():
    with make_world("conveyor", condition="small-heavy", seed=102) as conveyor, make_world(
        "box-sorting", condition="small-heavy", seed=102
    ) as sorting:
        np.testing.assert_allclose(_pose(conveyor, conveyor.task().object_id),
                                   _pose(sorting, sorting.task().object_id), atol=1e-12)
        taught = _pose(conveyor, conveyor.task().object_id)
        conveyor.reset("wide-light", 101)
        scene: ConveyorSorting = conveyor.scene_object()
        scene.start_line(SCHEDULE, time=conveyor.time, robot=conveyor.robot.body)
        first, second = scene.line[:2]
        assert (first.pocket, second.pocket) == (0, 1) and scene.waiting() is first
        # part 1 in the infeed pocket: a pitch upstream of where a reset puts it
        np.testing.assert_allclose(_pose(conveyor, second.body) - [scene.pitch, 0, 0, 0],
                                   taught, atol=1e-12)
        assert conveyor.task().object_id == first.body


def _line(world, *, period: float) -> ConveyorSorting:
    world.reset(*SCHEDULE[0])
    scene: ConveyorSorting = world.scene_object()
    scene.period = period
    scene.start_line(SCHEDULE, time=world.time, robot=world.robot.body)
    return scene


def _advance(scene, until: float, tcp=AWAY, *, dt: float = 0.02) -> None:
    t = 0.0
    while t < until:
        t += dt
        scene.advance(t, tcp)


def test_the_belt_indexes_at_each_takt_and_a_part_nobody_takes_falls_off():
    with make_world("conveyor") as world:
        scene = _line(world, period=3.0)
        _advance(scene, 3.0 + scene.pitch / scene.index_speed + 0.05)
        assert [(p.pocket, p.where) for p in scene.line[:3]] == [
            (-1, "belt"), (0, "belt"), (1, "belt")]
        assert scene.waiting() is scene.line[1]
        _advance(scene, 40.0)  # every part carried past the end
        assert scene.counts() == {"sorted": 0, "rejected": 0, "dropped": 0, "lost": 4,
                                  "unfinished": 0}
        assert scene.all_fed() and scene.skipped == 0


def test_a_hand_in_the_light_curtain_stops_the_belt_and_the_feeder_overflows():
    with make_world("conveyor") as world:
        scene = _line(world, period=3.0)
        in_curtain = np.array([*scene.pick, scene.conveyor_top + 0.1])
        _advance(scene, 7.0, tcp=in_curtain)  # two takts with the hand at the pick spot
        assert scene.skipped == 2 and scene.lost_at_feeder == 2
        assert [p.where for p in scene.line] == ["belt", "belt", "lost", "lost"]
        assert [p.pocket for p in scene.line[:2]] == [0, 1]  # nothing moved


def test_a_part_is_judged_by_where_it_rests_and_then_taken_away():
    with make_world("conveyor") as world:
        scene = _line(world, period=30.0)
        first, second = scene.line[:2]
        assert scene.judge(first) == "belt"  # still at the pick spot
        for part, where in ((first, scene.spots["wide"]), (second, scene.tray)):
            scene.mark_taken(part)
            height = scene.height / 2 + (scene.storage_top if part is first else
                                         scene.tray_top)
            pb.resetBasePositionAndOrientation(part.body, [*where, height], [0, 0, 0, 1],
                                               physicsClientId=world.client)
        assert scene.judge(first) == "sorted" and scene.judge(second) == "rejected"
        assert first.body == second.body == -1
        assert scene.counts()["sorted"] == scene.counts()["rejected"] == 1


@pytest.mark.slow
def test_a_snapshot_restores_the_moment_into_teaching_mode():
    with make_world("conveyor") as line, make_world("conveyor") as teaching:
        scene = _line(line, period=20.0)
        part = scene.line[0]
        scene.mark_taken(part)
        target = line.robot.measure()
        target[:3] = [*scene.pick, 0.12]
        for _ in range(40):  # the hand down over the part, the belt standing
            line.robot.command(target)
            line.step()
        line.robot.hold()  # as the guard holds it at an anomaly
        snapshot = take_snapshot(line)
        assert (snapshot["condition"], snapshot["seed"]) == SCHEDULE[0]
        restore_snapshot(teaching, snapshot)
        np.testing.assert_allclose(teaching.robot.measure(), line.robot.measure())
        np.testing.assert_allclose(_pose(teaching, teaching.task().object_id),
                                   _pose(line, part.body), atol=1e-9)
        extras = teaching.scene_object()._extras
        assert len(extras) == 1  # part 1 in the infeed pocket came back beside it
        # the same commands from here: both worlds go on alike
        target[2] = 0.2
        for _ in range(25):
            for world in (line, teaching):
                world.robot.command(target)
                world.step()
        np.testing.assert_allclose(teaching.robot.measure()[:7], line.robot.measure()[:7],
                                   atol=1e-5)
        teaching.reset()
        assert teaching.scene_object()._extras == []


def test_a_snapshot_of_another_scene_or_version_is_refused():
    with make_world("conveyor") as world:
        snapshot = take_snapshot(world)
        with pytest.raises(ValueError, match="a snapshot of scene 'conveyor', not 'box-sorting'"):
            with make_world("box-sorting") as other:
                restore_snapshot(other, snapshot)
        with pytest.raises(ValueError, match="snapshot version 2"):
            restore_snapshot(world, {**snapshot, "version": 2})
