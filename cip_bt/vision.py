"""Vision as a modality: the feature a camera gives, and a robot with a camera.

**The feature** (:func:`chromaticity`) is the colour of the watched object, as the
chromaticity of its pixels summed: with R, G, B the sums over the object's pixels (its
segmentation mask) of the 8-bit channel values,

    cr = R / (R + G + B),    cg = G / (R + G + B).

Why this and not the mean colour itself: a matte surface lit by white light reflects,
per channel, its albedo times one factor that holds the light's intensity, its
direction against the face's normal, ambient light and shadow. The factor is common to
the three channels, so it cancels in the ratios: the chromaticity is the albedo's,
whatever the light's strength or direction and however the object is turned or placed,
and so are the summed pixels of every face. What remains is the sensor's resolution:
an 8-bit reading is truncated to whole levels (1/2 level is added back to each reading,
its expected loss), and a dark channel of few levels moves the ratios by a level's
share. Summing before dividing keeps the darkest pixels from counting more than their
light. Not invariant: light that is not white, a saturated channel (the ratios then
shrink towards grey), and specular highlights on glossy surfaces.

**Not visible.** An object of which no pixel is seen (occluded, out of view) has the
feature :data:`NOT_VISIBLE`, ``(1/3, 1/3)``, the chromaticity of any grey: the feature
is always finite, and a camera that loses the object reads as a change of colour to
none, which the monitor sees as it would any other.

**A robot with a camera** measures the :data:`~cip_bt.state.VISION_LAYOUT`: its 15-D
sample followed by the feature. :func:`with_camera` joins a 15-D robot and a
:class:`~cip_bt.robot.FeatureSource` (a camera and the code that finds the object in
its frames) into such a robot; docs/real-robot.md shows one.
"""

from __future__ import annotations

import numpy as np

from cip_bt.robot import FeatureSource, Robot, robot_layout
from cip_bt.state import BASE_LAYOUT, STATE_DIM, VISION_LAYOUT, StateLayout

__all__ = ["NOT_VISIBLE", "CameraRobot", "check_feature", "chromaticity", "with_camera"]

NOT_VISIBLE = np.array([1.0 / 3.0, 1.0 / 3.0])
"""The feature of an object of which no pixel is seen: the achromatic point."""
NOT_VISIBLE.setflags(write=False)

_HALF_LEVEL = 0.5


def chromaticity(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The feature of one frame: ``(cr, cg)`` of the pixels ``mask`` selects.

    Args:
        rgb: the frame's colours, (H, W, 3) or (H, W, 4) (alpha ignored), 8-bit levels.
        mask: which pixels are the object's, (H, W) booleans.

    Returns:
        ``(cr, cg)``, a new array; :data:`NOT_VISIBLE` (a copy) when ``mask`` selects
        no pixel.

    Raises:
        ValueError: ``rgb`` and ``mask`` of different sizes, or not an image.
    """
    rgb = np.asarray(rgb)
    mask = np.asarray(mask, dtype=bool)
    if rgb.ndim != 3 or rgb.shape[2] not in (3, 4) or rgb.shape[:2] != mask.shape:
        raise ValueError(
            f"rgb must be (H, W, 3 or 4) and mask (H, W) of the same size, got "
            f"{rgb.shape} and {mask.shape}"
        )
    count = int(mask.sum())
    if count == 0:
        return NOT_VISIBLE.copy()
    sums = rgb[mask][:, :3].sum(axis=0, dtype=np.float64) + _HALF_LEVEL * count
    return sums[:2] / sums.sum()


def check_feature(feature: np.ndarray, *, where: str = "feature") -> np.ndarray:
    """``feature`` as float64 if it is a chromaticity ``(cr, cg)``, else ValueError.

    A chromaticity has two finite coordinates, each in [0, 1], summing to at most 1
    (the third, ``1 - cr - cg``, is blue's share).
    """
    values = np.asarray(feature, dtype=np.float64)
    if values.shape != (2,) or not np.isfinite(values).all():
        raise ValueError(f"{where} must be two finite numbers (cr, cg), got {feature!r}")
    if (values < 0.0).any() or values.sum() > 1.0 + 1e-9:
        raise ValueError(
            f"{where} (cr, cg) = ({values[0]:.4g}, {values[1]:.4g}) is not a chromaticity: "
            "each must be >= 0 and their sum at most 1"
        )
    return values


class CameraRobot:
    """A 15-D robot and a camera's feature, as one robot of the camera's layout.

    ``measure()`` is the robot's sample followed by the camera's latest feature;
    ``command`` and ``hold`` go to the robot (the feature is sensed, never commanded).

    Args:
        robot: a robot of the base layout.
        camera: the feature source; its ``layout`` extends the base layout.

    Attributes:
        layout: the camera's layout (what :func:`~cip_bt.robot.robot_layout` reads).

    Raises:
        ValueError: a robot that is not of the base layout, or a camera whose layout
            does not extend it.
    """

    def __init__(self, robot: Robot, camera: FeatureSource) -> None:
        layout = getattr(camera, "layout", None)
        if not isinstance(layout, StateLayout) or not layout.extends(BASE_LAYOUT):
            raise ValueError(
                f"camera.layout must be a StateLayout extending the base layout, got {layout!r}"
            )
        if layout == BASE_LAYOUT:
            raise ValueError("camera.layout adds nothing to the base layout")
        if robot_layout(robot) != BASE_LAYOUT:
            raise ValueError(
                f"robot measures the {robot_layout(robot).describe()} state; with_camera "
                "needs a robot of the base layout"
            )
        self.robot = robot
        self.camera = camera
        self.layout = layout

    def measure(self) -> np.ndarray:
        """The robot's sample, then the camera's feature: shape (layout.dim,)."""
        sample = np.asarray(self.robot.measure(), dtype=np.float64)
        feature = np.asarray(self.camera.feature(), dtype=np.float64)
        return np.concatenate([sample.reshape(-1), feature.reshape(-1)])

    def command(self, target: np.ndarray) -> None:
        """The robot's command (15-D)."""
        self.robot.command(np.asarray(target)[:STATE_DIM])

    def hold(self) -> None:
        """The robot's hold."""
        self.robot.hold()


def with_camera(robot: Robot, camera: FeatureSource) -> CameraRobot:
    """``robot`` with ``camera``'s feature after its sample: a robot of the vision
    layout (see :class:`CameraRobot`)."""
    return CameraRobot(robot, camera)


VISION_DIMENSIONS = VISION_LAYOUT.dim - STATE_DIM
"""How many numbers a camera's feature adds: the chromaticity's two."""
