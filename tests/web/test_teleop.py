"""Teleoperation: commands are checked whole, velocities lapse, targets stay inside the
workspace, and a recording holds the robot at its end."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.state import GRASP_STATUS, HOLDING, NO_OBJECT, ORIENTATION, POSITION, STATE_DIM
from cip_bt.web import teleop
from cip_bt.web.teleop import (
    PoseIntegrator,
    TeleopChannel,
    TeleopError,
    TeleopLimits,
    parse_command,
)

LIMITS = TeleopLimits()


def _sample(position=(0.45, 0.0, 0.3), h=NO_OBJECT) -> np.ndarray:
    sample = np.zeros(STATE_DIM)
    sample[POSITION] = position
    sample[ORIENTATION] = [0.0, 1.0, 0.0, 0.0]
    sample[GRASP_STATUS] = h
    return sample


@pytest.mark.parametrize(
    ("body", "status"),
    [
        ([1, 2], 400),
        ({"linear": [0, 0]}, 400),
        ({"linear": [0, 0, "up"]}, 400),
        ({"linear": [0, 0, float("nan")]}, 400),
        ({"gripper": "squeeze"}, 400),
        ({"speed": 1}, 400),
        ({"linear": [0.2, 0.2, 0.0]}, 422),
        ({"angular": [0, 0, 1.5]}, 422),
        ({"duration": 5.0}, 422),
        ({"duration": True}, 400),
    ],
)
def test_a_command_outside_the_limits_or_malformed_is_refused(body, status):
    with pytest.raises(TeleopError) as refused:
        parse_command(body, LIMITS)
    assert refused.value.status == status


def test_a_command_within_the_limits_is_taken_as_given():
    command = parse_command({"linear": [0.1, 0, 0], "angular": [0, 0, 0.5], "duration": 0.5,
                             "gripper": "toggle"}, LIMITS)
    assert command.linear == (0.1, 0.0, 0.0) and command.angular == (0.0, 0.0, 0.5)
    assert command.duration == 0.5 and command.gripper == "toggle"


def test_a_velocity_lapses_after_its_duration(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(teleop.time, "monotonic", lambda: now[0])
    channel = TeleopChannel()
    with pytest.raises(TeleopError):
        channel.submit(parse_command({"linear": [0, 0, 0.1]}, LIMITS))
    channel.begin()
    channel.submit(parse_command({"linear": [0, 0, 0.1], "duration": 0.3,
                                  "gripper": "toggle"}, LIMITS))
    linear, _, gripper, finish = channel.poll()
    assert list(linear) == [0, 0, 0.1] and gripper == ["toggle"] and not finish
    now[0] += 0.31
    linear, angular, gripper, _ = channel.poll()
    assert not linear.any() and not angular.any() and gripper == []
    channel.finish()
    assert channel.poll()[3] is True
    channel.end()
    assert not channel.recording


def test_the_target_stays_inside_the_workspace_and_turns_about_the_world_axes():
    integrator = PoseIntegrator(_sample(), limits=LIMITS, max_width=0.08)
    for _ in range(100):
        target = integrator.advance(np.array([0.0, 0.0, 0.2]), np.zeros(3), 0.02)
    assert target[2] == pytest.approx(LIMITS.high[2]) and integrator.at_limit
    target = integrator.advance(np.zeros(3), np.array([0.0, 0.0, 0.5]), 0.02)
    assert not integrator.at_limit
    assert np.linalg.norm(target[ORIENTATION]) == pytest.approx(1.0)
    assert not np.allclose(target[ORIENTATION], [0.0, 1.0, 0.0, 0.0])


def test_the_pedal_toggles_the_gripper_from_the_state_it_starts_in():
    closed = PoseIntegrator(_sample(h=HOLDING), limits=LIMITS, max_width=0.08)
    assert closed.target()[GRASP_STATUS] == HOLDING
    closed.gripper("toggle")
    assert closed.target()[GRASP_STATUS] == NO_OBJECT
    closed.gripper("close")
    assert closed.closed


class _Script(TeleopChannel):
    """A channel that plays velocities for a number of ticks, then finishes."""

    def __init__(self, ticks: int, linear) -> None:
        super().__init__()
        self.left, self.linear = ticks, np.array(linear)

    def poll(self):
        self.left -= 1
        return self.linear, np.zeros(3), [], self.left < 0


@pytest.mark.slow
def test_a_recording_moves_the_hand_as_commanded_and_holds_it_at_the_end():
    from cip_bt.sim import make_world
    from cip_bt.web.teleop import record_teleoperation

    with make_world("box-sorting", seed=0) as world:
        start = world.robot.measure()[POSITION].copy()
        series = record_teleoperation(world, _Script(50, [0.0, 0.0, 0.1]))
        assert series.shape == (50, STATE_DIM)
        assert series[-1, 2] - start[2] > 0.05  # 10 cm/s for 1 s, behind by the lag
        held = world.robot.setpoint[0].copy()
        for _ in range(25):
            world.step()
        assert np.allclose(world.robot.setpoint[0], held)
