"""The simulated camera: its frames, rate, feature, light, and the colour-sorting scene."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from cip_bt.learning.noise import VISION_NOISE_FLOOR
from cip_bt.sim import demonstrate, make_world
from cip_bt.sim.camera import CameraSpec, Lighting
from cip_bt.sim.faults import FaultSpec, shifted_colour
from cip_bt.sim.vision_spread import feature_spread
from cip_bt.state import BASE_LAYOUT, VISION, VISION_LAYOUT
from cip_bt.vision import NOT_VISIBLE

RED = (0.80 / 1.10, 0.15 / 1.10)
BLUE = (0.15 / 1.20, 0.25 / 1.20)


@pytest.fixture(scope="module")
def world():
    with make_world("colour-sorting", seed=0) as world:
        yield world


def test_a_world_with_a_camera_measures_the_vision_layout(world):
    assert world.robot.layout == VISION_LAYOUT
    world.reset("red", seed=1)
    sample = world.robot.measure()
    assert sample.shape == (17,)
    assert sample[VISION] == pytest.approx(RED, abs=3 * VISION_NOISE_FLOOR[0])
    world.reset("blue", seed=1)
    assert world.robot.measure()[VISION] == pytest.approx(BLUE, abs=3 * VISION_NOISE_FLOOR[0])


def test_frames_come_at_the_camera_rate_and_are_held_between(world):
    world.reset("red", seed=2)
    assert world.camera.frames == 1
    for _ in range(20):
        world.step()
    assert world.camera.frames == 1 + 20 // world.camera.spec.ticks_per_frame
    with pytest.raises(ValueError, match="rate_hz must divide"):
        CameraSpec(rate_hz=7.0)


def test_the_same_seed_gives_the_same_light_and_feature(world):
    world.reset("red", seed=5)
    first = world.robot.measure()[VISION].copy()
    world.reset("blue", seed=6)
    world.reset("red", seed=5)
    assert np.array_equal(world.robot.measure()[VISION], first)
    assert Lighting.of_seed(5) == Lighting.of_seed(5) != Lighting.of_seed(6)


def test_an_object_out_of_view_has_the_grey_feature_and_a_new_colour_is_seen(world):
    world.reset("red", seed=3)
    box = world.task().object_id
    pb.changeVisualShape(box, -1, rgbaColor=(0.2, 0.7, 0.25, 1.0), physicsClientId=world.client)
    for _ in range(world.camera.spec.ticks_per_frame):
        world.step()
    assert world.robot.measure()[VISION] == pytest.approx((0.2 / 1.15, 0.7 / 1.15), abs=0.01)
    pb.resetBasePositionAndOrientation(box, (3.0, 3.0, 0.03), (0, 0, 0, 1),
                                       physicsClientId=world.client)
    for _ in range(world.camera.spec.ticks_per_frame):
        world.step()
    assert np.array_equal(world.robot.measure()[VISION], NOT_VISIBLE)


def test_the_camera_follows_the_world_or_is_left_out():
    with make_world("colour-sorting", camera=False) as blind:
        assert blind.camera is None and blind.robot.layout == BASE_LAYOUT
        assert blind.robot.measure().shape == (15,)
    with make_world("box-sorting", camera=True) as seen:
        assert seen.robot.layout == VISION_LAYOUT
        cr, cg = seen.robot.measure()[VISION]
        assert (cr, cg) == pytest.approx((0.85 / 1.6, 0.55 / 1.6), abs=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("condition", ["red", "blue"])
def test_the_demonstrator_sorts_each_colour_and_the_feature_stays(world, condition):
    world.reset(condition, seed=11)
    measured = demonstrate(world, seed=11)
    assert world.success()
    assert measured.shape[1] == 17
    # as the box tilts in the fingers its faces take the light otherwise: the feature
    # moves by a few 8-bit levels, a hundredth of the way to the other colour
    moved = np.linalg.norm(measured[:, VISION] - measured[0, VISION], axis=1).max()
    other = BLUE if condition == "red" else RED
    assert moved < 0.01 < 0.5 < np.linalg.norm(measured[:, VISION] - other, axis=1).min()


@pytest.mark.slow
def test_the_vision_floor_is_the_spread_the_camera_measures():
    spread = feature_spread(runs=60, demonstrations=0, seed=3)
    largest = max(max(row["std"]) for row in spread["conditions"].values())
    assert VISION_NOISE_FLOOR[0] / 1.5 <= largest <= VISION_NOISE_FLOOR[0] * 1.5


@pytest.mark.parametrize("magnitude", [0.005, 0.02, 0.08])
def test_an_unseen_colour_moves_the_feature_by_its_magnitude(world, magnitude):
    world.reset("red", seed=4)
    before = world.robot.measure()[VISION].copy()
    fault = FaultSpec("unseen-colour", magnitude, seed=7).make()
    assert fault.at_reset and fault.shows_at_once and fault.needs == "vision"
    fault.prepare(world)
    after = world.robot.measure()[VISION]
    # the camera sees the part's new colour from the first frame, to the sensor's resolution
    assert np.linalg.norm(after - before) == pytest.approx(magnitude, abs=2 * VISION_NOISE_FLOOR[0])
    world.reset("red", seed=4)  # the reset renews the box in its own colour
    assert np.array_equal(world.robot.measure()[VISION], before)


def test_shifted_colours_keep_their_brightness_and_stay_colours():
    rng = np.random.default_rng(0)
    red = np.array([0.8, 0.15, 0.15])
    for distance in (0.005, 0.02, 0.08):
        new = shifted_colour(red, distance, rng)
        assert new.sum() == pytest.approx(red.sum()) and (0 <= new).all() and (new <= 1).all()
        assert np.linalg.norm(new[:2] / new.sum() - red[:2] / red.sum()) == pytest.approx(distance)
    with pytest.raises(ValueError, match="no colour lies"):
        shifted_colour(red, 2.0, rng)
