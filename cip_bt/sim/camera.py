"""A fixed camera in the simulation, rendered off-screen, and the feature of its frames.

**The camera model.** A :class:`SimCamera` renders with PyBullet's software renderer
(``ER_TINY_RENDERER``, no display needed) in a client of its own, the *vision client*:
at each reset it copies the visual shapes of the scene's bodies there (the fixtures and
the objects above the table; not the table, not the robot), and before each frame it
copies the objects' poses and colours. It renders :attr:`CameraSpec.rate_hz` frames per
second (10 Hz) at a low resolution (80 x 60) and holds the last frame's feature between
frames, as a camera slower than the 50 Hz ticks would. From each frame it takes the
segmentation mask of the watched object (the task's object) and computes the feature of
:mod:`cip_bt.vision`, the chromaticity of its pixels.

Why a client of its own: the Panda's meshes are most of what a render of the physics
client costs (about 38 ms for 320 x 240), while the few boxes of a scene render in
about half a millisecond at 80 x 60; the table, below everything and so never in front
of the watched object, would take three quarters of each frame's pixels and time, and
is left out (the frames show the background there). A camera at 10 Hz then costs a few
per cent of the simulation's own time (``benchmarks/vision.py`` measures it).

**What it leaves out.** The robot is not in the vision client: the arm and the hand
neither occlude the object nor appear in the frames, and cast no shadows. Nor is the
table (see above). There are no
shadows at all (the light comes from one direction, white, with an ambient part), no
lens distortion, blur, exposure or sensor noise beyond the 8-bit levels, and bodies a
fault creates during a run are not seen. The light of each run (its direction and
strength, :class:`Lighting`) is drawn from the run's seed, the scene's lighting noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from cip_bt.state import CONTROL_RATE_HZ, VISION_LAYOUT, StateLayout
from cip_bt.vision import NOT_VISIBLE, chromaticity

__all__ = ["LIGHT_STREAM", "CameraSpec", "Lighting", "SimCamera"]

_SURFACE = 1e-6
"""Bodies whose top is at most this high [m] are the table (its top is at z = 0)."""

LIGHT_STREAM = 0x11647
"""Second word of the seed sequence the light of a run is drawn from (the first is the
run's seed): the placements of the scenes stay those of the seed alone."""


@dataclass(frozen=True)
class CameraSpec:
    """A fixed camera: where it is, where it looks, its image and its frame rate.

    Attributes:
        eye: the camera's position [m].
        target: the point it looks at [m].
        up: the world direction that is up in the image.
        fov_deg: the vertical field of view [deg].
        width: the image width [pixels].
        height: the image height [pixels].
        rate_hz: frames per second; it must divide the control rate (50 Hz).
        near: the near clipping plane [m].
        far: the far clipping plane [m].
    """

    eye: tuple[float, float, float] = (1.05, 0.0, 0.75)
    target: tuple[float, float, float] = (0.48, 0.0, 0.04)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov_deg: float = 42.0
    width: int = 80
    height: int = 60
    rate_hz: float = 10.0
    near: float = 0.1
    far: float = 3.0

    def __post_init__(self) -> None:
        ticks = CONTROL_RATE_HZ / self.rate_hz
        if self.rate_hz <= 0 or abs(ticks - round(ticks)) > 1e-9:
            raise ValueError(
                f"rate_hz must divide the control rate {CONTROL_RATE_HZ:g} Hz, got {self.rate_hz}"
            )
        if self.width < 1 or self.height < 1:
            raise ValueError(f"the image must have pixels, got {self.width} x {self.height}")

    @property
    def ticks_per_frame(self) -> int:
        """Control ticks from one frame to the next (5 at 10 Hz)."""
        return round(CONTROL_RATE_HZ / self.rate_hz)


@dataclass(frozen=True)
class Lighting:
    """The light of a run: a white directional light and an ambient part.

    Attributes:
        direction: towards the light, (3,), unit.
        diffuse: the strength of the directional light.
        ambient: the strength of the ambient light.
    """

    direction: tuple[float, float, float]
    diffuse: float
    ambient: float

    MAX_TILT_DEG = 40.0
    """The light comes from at most this far from straight above."""
    DIFFUSE = (0.3, 0.6)
    """The range its strength is drawn from: a factor of two between runs."""
    AMBIENT = 0.4
    """The ambient part, the same in every run; with the brightest light a channel stays
    below its 8-bit limit for any surface, so no channel saturates."""

    @classmethod
    def draw(cls, rng: np.random.Generator) -> Lighting:
        """A run's light: a direction uniform in azimuth and in tilt up to
        :attr:`MAX_TILT_DEG`, a strength uniform in :attr:`DIFFUSE`."""
        tilt = math.radians(rng.uniform(0.0, cls.MAX_TILT_DEG))
        azimuth = rng.uniform(0.0, 2.0 * math.pi)
        direction = (
            math.sin(tilt) * math.cos(azimuth),
            math.sin(tilt) * math.sin(azimuth),
            math.cos(tilt),
        )
        diffuse = float(rng.uniform(*cls.DIFFUSE))
        return cls(direction=direction, diffuse=diffuse, ambient=cls.AMBIENT)

    @classmethod
    def of_seed(cls, seed: int) -> Lighting:
        """The light of the run with placement seed ``seed``."""
        return cls.draw(np.random.default_rng([int(seed), LIGHT_STREAM]))


class SimCamera:
    """A fixed camera watching one object of a scene (see the module documentation).

    Args:
        spec: where it is and what it renders.

    Attributes:
        spec: the camera.
        layout: the layout of a robot sample with its feature (the vision layout).
        client: the vision client's PyBullet id.
        feature: the latest frame's feature ``(cr, cg)``; read-only, replaced per frame.
        frames: frames rendered since the last reset.
    """

    layout: StateLayout = VISION_LAYOUT

    def __init__(self, spec: CameraSpec | None = None) -> None:
        self.spec = spec or CameraSpec()
        self.client = pb.connect(pb.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not start the camera's PyBullet client")
        spec = self.spec
        self._view = pb.computeViewMatrix(spec.eye, spec.target, spec.up)
        self._projection = pb.computeProjectionMatrixFOV(
            spec.fov_deg, spec.width / spec.height, spec.near, spec.far
        )
        self._source = -1
        self._bodies: dict[int, int] = {}
        self._moving: list[tuple[int, int]] = []
        self._watched: int | None = None
        self.lighting = Lighting(direction=(0.0, 0.0, 1.0), diffuse=0.5, ambient=0.4)
        self.feature = NOT_VISIBLE.copy()
        self.frames = 0
        self._ticks = 0
        self._image: tuple[np.ndarray, np.ndarray] | None = None
        self._closed = False

    def reset(self, *, source: int, watched: int, robot: int, lighting: Lighting) -> None:
        """Copy the scene of client ``source`` but its ``robot`` body, watch body
        ``watched``, take the run's light and render the first frame."""
        self._check_open()
        pb.resetSimulation(physicsClientId=self.client)
        self._source = source
        self._bodies = {}
        self._moving = []
        for index in range(pb.getNumBodies(physicsClientId=source)):
            body = pb.getBodyUniqueId(index, physicsClientId=source)
            # the table's top is the surface z = 0: what lies below it hides nothing
            if body != robot and pb.getAABB(body, physicsClientId=source)[1][2] > _SURFACE:
                self._copy(body)
        if watched not in self._bodies:
            raise ValueError(f"the watched body {watched} has no box shape to see")
        self._watched = self._bodies[watched]
        self.lighting = lighting
        self.frames = 0
        self._ticks = 0
        self._frame()

    def advance(self) -> None:
        """One control tick: a new frame when one is due, else the last one held."""
        self._ticks += 1
        if self._ticks % self.spec.ticks_per_frame == 0:
            self._frame()

    def refresh(self) -> None:
        """Render the current frame again, now: for a change made right after a reset
        (a fault of the world), as if it had been made before the first frame."""
        self._check_open()
        self._frame()
        self.frames -= 1  # the same frame, seen anew

    def image(self) -> tuple[np.ndarray, np.ndarray]:
        """The latest frame: colours (H, W, 3) uint8 and the watched object's mask."""
        if self._image is None:
            raise RuntimeError("no frame yet: reset the camera first")
        return self._image

    def render(self, *, width: int, height: int) -> np.ndarray:
        """A picture of the vision client now, (height, width, 3) uint8 (for figures)."""
        self._check_open()
        self._sync()
        rgb, _ = self._render(width, height)
        return rgb

    def close(self) -> None:
        """Disconnect the vision client."""
        if not self._closed:
            pb.disconnect(physicsClientId=self.client)
            self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the camera is closed")

    def _copy(self, body: int) -> None:
        """Copy ``body``'s box-shaped visual (the shapes scenes are made of)."""
        source = self._source
        shapes = [s for s in pb.getVisualShapeData(body, physicsClientId=source) if s[1] == -1]
        if not shapes or shapes[0][2] != pb.GEOM_BOX:
            return
        shape = shapes[0]
        visual = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=[0.5 * e for e in shape[3]], rgbaColor=shape[7],
            visualFramePosition=shape[5], visualFrameOrientation=shape[6],
            physicsClientId=self.client,
        )
        position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=source)
        copy = pb.createMultiBody(
            baseMass=0.0, baseVisualShapeIndex=visual, basePosition=position,
            baseOrientation=orientation, physicsClientId=self.client,
        )
        self._bodies[body] = copy
        if pb.getDynamicsInfo(body, -1, physicsClientId=source)[0] > 0.0:
            self._moving.append((body, copy))

    def _sync(self) -> None:
        """The objects' poses and colours, from the physics client."""
        source, client = self._source, self.client
        for body, copy in self._moving:
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=source)
            pb.resetBasePositionAndOrientation(copy, position, orientation, physicsClientId=client)
            colour = pb.getVisualShapeData(body, physicsClientId=source)[0][7]
            pb.changeVisualShape(copy, -1, rgbaColor=colour, physicsClientId=client)

    def _frame(self) -> None:
        self._sync()
        rgb, mask = self._render(self.spec.width, self.spec.height)
        self._image = (rgb, mask)
        self.feature = chromaticity(rgb, mask)
        self.feature.setflags(write=False)
        self.frames += 1

    def _render(self, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        light = self.lighting
        projection = self._projection
        if (width, height) != (self.spec.width, self.spec.height):
            spec = self.spec
            projection = pb.computeProjectionMatrixFOV(
                spec.fov_deg, width / height, spec.near, spec.far
            )
        _, _, pixels, _, segmentation = pb.getCameraImage(
            width, height, self._view, projection,
            shadow=0, lightDirection=light.direction, lightColor=(1.0, 1.0, 1.0),
            lightDiffuseCoeff=light.diffuse, lightAmbientCoeff=light.ambient,
            lightSpecularCoeff=0.0, renderer=pb.ER_TINY_RENDERER,
            physicsClientId=self.client,
        )
        rgb = np.reshape(np.asarray(pixels, dtype=np.uint8), (height, width, 4))[:, :, :3]
        mask = np.reshape(np.asarray(segmentation), (height, width)) == self._watched
        return rgb, mask
