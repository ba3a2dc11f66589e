"""A watched world: observers after each tick and reset, and a stop that holds."""

from __future__ import annotations

import pytest

from cip_bt.web.questions import Stopped
from cip_bt.web.watched import WatchedWorld


class _Robot:
    def __init__(self) -> None:
        self.holds = 0

    def hold(self) -> None:
        self.holds += 1


class _World:
    """What a WatchedWorld needs of a world: step, reset, time, a robot."""

    def __init__(self) -> None:
        self.robot, self.time, self.realtime, self.resets = _Robot(), 0.0, True, []
        self.condition = "nominal"

    def step(self) -> None:
        self.time += 0.02

    def reset(self, condition=None, seed=None) -> None:
        self.time = 0.0
        self.resets.append((condition, seed))


def test_observers_see_every_tick_and_reset_and_attributes_pass_through():
    world = _World()
    watched = WatchedWorld(world, speed=0.0)
    ticks, resets = [], []
    watched.observe(lambda w: ticks.append(w.time))
    watched.on_reset(lambda w: resets.append(w.time))
    watched.step()
    watched.step()
    watched.reset("other", 3)
    assert ticks == pytest.approx([0.02, 0.04]) and resets == [0.0]
    assert world.resets == [("other", 3)] and watched.ticks == 2
    assert watched.condition == "nominal" and world.realtime is False  # pacing is its own
    watched.condition = "changed"
    assert world.condition == "changed"


def test_a_stopped_world_holds_the_robot_and_raises_at_the_next_step():
    world = _World()
    watched = WatchedWorld(world, speed=0.0)
    watched.stop()
    with pytest.raises(Stopped):
        watched.step()
    assert world.robot.holds == 1 and world.time == 0.0
