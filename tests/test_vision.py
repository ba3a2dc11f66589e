"""The camera's feature, a robot with a camera, and check_robot on one."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.errors import RobotCheckError
from cip_bt.robot import FeatureSource, check_robot_layout, robot_layout
from cip_bt.state import BASE_LAYOUT, VISION_LAYOUT
from cip_bt.testing import FakeRobot, check_robot
from cip_bt.vision import NOT_VISIBLE, check_feature, chromaticity, with_camera

HOME = np.r_[[0.45, 0.0, 0.3], [0.0, 1.0, 0.0, 0.0], np.zeros(6), [0.08, -1.0]]


def frame(colour, *, scale=1.0, size=(6, 8)):
    rgb = np.zeros((*size, 4), dtype=np.uint8)
    mask = np.zeros(size, dtype=bool)
    mask[2:4, 3:6] = True
    rgb[mask, :3] = np.floor(np.asarray(colour) * 255 * scale)
    rgb[..., 3] = 255
    return rgb, mask


def test_the_feature_is_the_chromaticity_of_the_summed_pixels():
    rgb, mask = frame((0.8, 0.15, 0.15))
    rgb[~mask, :3] = (10, 200, 30)  # the rest of the frame does not count
    cr, cg = chromaticity(rgb, mask)
    r, g, b = (np.floor(np.array([0.8, 0.15, 0.15]) * 255) + 0.5).tolist()
    assert (cr, cg) == pytest.approx((r / (r + g + b), g / (r + g + b)))


def test_the_feature_does_not_change_with_the_light_on_the_object():
    bright = chromaticity(*frame((0.8, 0.15, 0.15), scale=0.9))
    dim = chromaticity(*frame((0.8, 0.15, 0.15), scale=0.45))
    # one level of a dark channel is all that differs: the sensor's resolution
    assert dim == pytest.approx(bright, abs=1.0 / (0.15 * 255 * 0.45))
    assert dim == pytest.approx((0.8 / 1.1, 0.15 / 1.1), abs=0.02)


def test_an_object_no_pixel_of_which_is_seen_has_the_grey_feature():
    rgb, mask = frame((0.8, 0.15, 0.15))
    feature = chromaticity(rgb, np.zeros_like(mask))
    assert np.array_equal(feature, NOT_VISIBLE) and np.isfinite(feature).all()
    black = chromaticity(np.zeros_like(rgb), mask)  # seen, but black: still finite
    assert black == pytest.approx(NOT_VISIBLE)
    with pytest.raises(ValueError, match="same size"):
        chromaticity(rgb, mask[:, :-1])


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ((0.5, np.nan), "two finite numbers"),
        ((0.5,), "two finite numbers"),
        ((0.7, 0.4), "not a chromaticity"),
        ((-0.1, 0.4), "not a chromaticity"),
    ],
)
def test_check_feature_refuses_what_is_no_chromaticity(value, message):
    with pytest.raises(ValueError, match=message):
        check_feature(value)


class Camera:
    layout = VISION_LAYOUT

    def __init__(self, feature):
        self.value = np.asarray(feature, dtype=np.float64)

    def feature(self):
        return self.value


def test_with_camera_makes_a_robot_of_the_vision_layout():
    robot = with_camera(FakeRobot(initial=HOME), Camera((0.7, 0.14)))
    assert isinstance(Camera((0.3, 0.3)), FeatureSource)
    assert robot_layout(robot) == VISION_LAYOUT and robot_layout(robot.robot) == BASE_LAYOUT
    x = robot.measure()
    assert x.shape == (17,) and x[15:] == pytest.approx((0.7, 0.14))
    robot.command(x)  # the feature is not commanded: the robot gets its 15 dimensions
    assert robot.robot.commands[-1].shape == (15,)
    check_robot(robot)
    check_robot_layout(robot, BASE_LAYOUT)  # it runs tasks taught without a camera too
    with pytest.raises(ValueError, match="needs the vision"):
        check_robot_layout(robot.robot, VISION_LAYOUT)
    with pytest.raises(ValueError, match="base layout"):
        with_camera(robot, Camera((0.3, 0.3)))


def test_check_robot_checks_the_camera_feature():
    with pytest.raises(RobotCheckError, match="camera feature .* not a chromaticity"):
        check_robot(with_camera(FakeRobot(initial=HOME), Camera((0.9, 0.4))))
    with pytest.raises(RobotCheckError, match=r"NaN or inf in cg"):
        check_robot(with_camera(FakeRobot(initial=HOME), Camera((0.3, np.inf))))
    short = with_camera(FakeRobot(initial=HOME), Camera((0.3,)))
    with pytest.raises(RobotCheckError, match=r"shape \(16,\), expected \(17,\).* then cr, cg"):
        check_robot(short)

    odd = with_camera(FakeRobot(initial=HOME), Camera((0.3, 0.3)))
    odd.layout = "vision"
    with pytest.raises(RobotCheckError, match="robot.layout: TypeError"):
        check_robot(odd)


def test_the_real_robot_camera_snippet():
    # docs/real-robot.md, "A camera": the same class, over a camera that yields frames
    from cip_bt.state import VISION_LAYOUT

    class PartCamera:
        layout = VISION_LAYOUT

        def __init__(self, frames, segment):
            self.frames = frames
            self.segment = segment
            self._stamp, self._feature = None, None

        def feature(self) -> np.ndarray:
            stamp, rgb = self.frames.newest()
            if stamp != self._stamp:
                self._stamp, self._feature = stamp, chromaticity(rgb, self.segment(rgb))
            return self._feature

    class Frames:
        def __init__(self):
            self.stamp, self.colour = 0, (0.8, 0.15, 0.15)

        def newest(self):
            return self.stamp, frame(self.colour)[0]

    frames = Frames()
    robot = with_camera(FakeRobot(initial=HOME), PartCamera(frames, lambda rgb: rgb[..., 0] > 0))
    check_robot(robot)
    red = robot.measure()[15:]
    frames.colour = (0.15, 0.25, 0.8)
    assert np.array_equal(robot.measure()[15:], red)  # held until a new frame comes
    frames.stamp = 1
    assert robot.measure()[15:] == pytest.approx((0.15 / 1.2, 0.25 / 1.2), abs=0.01)
