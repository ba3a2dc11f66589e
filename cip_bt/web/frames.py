"""Camera frames of a simulated world, rendered off-screen in a second process.

PyBullet's software renderer holds the GIL for 40-120 ms a frame, so rendering in the
process that runs the 50 Hz control loop would make its ticks late. A
:class:`MirrorCamera` instead starts a *mirror*: a process with its own headless copy
of the world (the same scene and robot). About every :data:`FRAME_INTERVAL` the control
loop sends it the poses of every body and the positions of every joint (a fraction of a
millisecond); the mirror puts its bodies there, renders, encodes a JPEG and sends it
back. The control loop never waits for it: it only leaves the latest poses (at most one
set per :data:`SNAPSHOT_INTERVAL`) for a thread of the camera, which sends them when the
mirror is free and receives the frame, waiting on the pipe without holding the GIL.
"""

from __future__ import annotations

import io
import multiprocessing
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pybullet as pb

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    from cip_bt.sim import RobotConfig, World

FRAME_INTERVAL = 0.075
"""Wall-clock seconds between frames asked of the mirror (13 frames per second when it
keeps up; a 320 x 240 frame takes it 40-80 ms)."""

SNAPSHOT_INTERVAL = 0.015
"""Wall-clock seconds between two sets of poses taken in the control loop (0.1-0.2 ms
each): every tick at real time, fewer when the simulation runs faster."""


@dataclass(frozen=True)
class CameraView:
    """Where the camera looks from, and the picture's size.

    Attributes:
        width: pixels.
        height: pixels.
        target: the point looked at (x, y, z) [m].
        distance: from the target [m].
        yaw: [deg].
        pitch: [deg].
        fov: vertical field of view [deg].
        quality: JPEG quality (1-95).
    """

    width: int = 320
    height: int = 240
    target: tuple[float, float, float] = (0.35, 0.0, 0.2)
    distance: float = 1.5
    yaw: float = 50.0
    pitch: float = -28.0
    fov: float = 50.0
    quality: int = 80




def snapshot(world: World) -> tuple[str, list[tuple[int, Any, Any, list[float]]]]:
    """What the mirror needs to show ``world`` as it is now: its condition, and every
    body's id, base position, base orientation and joint positions."""
    client = world.client
    bodies = []
    for index in range(pb.getNumBodies(physicsClientId=client)):
        body = pb.getBodyUniqueId(index, physicsClientId=client)
        position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=client)
        joints = pb.getNumJoints(body, physicsClientId=client)
        states = pb.getJointStates(body, range(joints), physicsClientId=client) if joints else []
        bodies.append((body, position, orientation, [s[0] for s in states]))
    return world.condition, bodies


def _apply(world: World, bodies: list[tuple[int, Any, Any, list[float]]]) -> None:
    client = world.client
    ids = {pb.getBodyUniqueId(i, physicsClientId=client)
           for i in range(pb.getNumBodies(physicsClientId=client))}
    for body, position, orientation, joints in bodies:
        if body not in ids:
            continue
        pb.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
        for joint, angle in enumerate(joints):
            pb.resetJointState(body, joint, angle, physicsClientId=client)


def render_jpeg(world: World, view: CameraView) -> bytes:
    """One off-screen picture of ``world`` (PyBullet's software renderer) as a JPEG."""
    from PIL import Image

    matrix = pb.computeViewMatrixFromYawPitchRoll(
        list(view.target), view.distance, view.yaw, view.pitch, 0.0, 2
    )
    projection = pb.computeProjectionMatrixFOV(view.fov, view.width / view.height, 0.05, 5.0)
    image = pb.getCameraImage(
        view.width, view.height, matrix, projection, renderer=pb.ER_TINY_RENDERER,
        shadow=0, flags=pb.ER_NO_SEGMENTATION_MASK, physicsClientId=world.client,
    )
    rgb = np.reshape(np.asarray(image[2], dtype=np.uint8), (view.height, view.width, 4))
    out = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb[:, :, :3])).save(out, "JPEG", quality=view.quality)
    return out.getvalue()


def _mirror_main(
    connection: Connection, scene: str, condition: str, config: RobotConfig, view: CameraView
) -> None:
    """The mirror process: a headless copy of the world, rendered on request."""
    from cip_bt.sim.scenes import SCENES
    from cip_bt.sim.world import World

    world = World(SCENES[scene](), condition=condition, seed=0, gui=False, config=config)
    connection.send(render_jpeg(world, view))
    while True:
        try:
            message = connection.recv()
        except EOFError:
            break
        if message is None:
            break
        wanted, bodies = message
        if wanted != world.condition or len(bodies) != pb.getNumBodies(
            physicsClientId=world.client
        ):
            world.reset(wanted)
        _apply(world, bodies)
        connection.send(render_jpeg(world, view))
    world.close()


class MirrorCamera:
    """Frames of a world rendered by a mirror process (see the module).

    Call :meth:`after_tick` with the world after each tick, always from the same
    thread; read :meth:`latest` from anywhere. :meth:`close` ends the mirror.

    Args:
        world: the world to show (its scene, condition and robot configuration are
            copied into the mirror).
        view: the camera.
        interval: wall-clock seconds between frames asked for.
    """

    def __init__(
        self, world: World, *, view: CameraView | None = None, interval: float = FRAME_INTERVAL
    ) -> None:
        self.view = view or CameraView()
        self.interval = float(interval)
        context = multiprocessing.get_context("spawn")
        self._connection, child = context.Pipe()
        self._process = context.Process(
            target=_mirror_main,
            args=(child, world.scene, world.condition, world.config, self.view),
            name="cip-bt camera mirror",
            daemon=True,
        )
        self._process.start()
        child.close()
        self._lock = threading.Condition()
        self._frame = b""
        self._frame_id = 0
        self._poses: tuple[str, list] | None = None
        self._poses_id = 0
        self._taken = 0.0
        self._closed = False
        self._sending = threading.Lock()
        self.frames_rendered = 0
        self._thread = threading.Thread(target=self._serve, name="cip-bt camera", daemon=True)
        self._thread.start()

    def latest(self) -> tuple[bytes, int]:
        """The latest JPEG (empty before the first) and its number."""
        with self._lock:
            return self._frame, self._frame_id

    def after_tick(self, world: World) -> None:
        """Leave the world's poses for the mirror (at most every SNAPSHOT_INTERVAL)."""
        now = time.monotonic()
        if self._closed or now - self._taken < SNAPSHOT_INTERVAL:
            return
        self._taken = now
        poses = snapshot(world)
        with self._lock:
            self._poses, self._poses_id = poses, self._poses_id + 1
            self._lock.notify_all()

    def wait_first(self, timeout: float = 60.0) -> bool:
        """Wait until the mirror's first picture arrived (it builds its world first)."""
        with self._lock:
            self._lock.wait_for(lambda: self._frame_id > 0 or self._closed, timeout)
            return self._frame_id > 0

    def _serve(self) -> None:
        """The camera's thread: poses to the mirror when it is free, frames back."""
        sent, sent_at = 0, 0.0
        try:
            self._take(self._connection.recv())
            while True:
                with self._lock:
                    while not self._closed and self._poses_id == sent:
                        self._lock.wait()
                    if self._closed:
                        return
                pause = self.interval - (time.monotonic() - sent_at)
                if pause > 0.0:
                    time.sleep(pause)
                with self._lock:
                    poses, sent = self._poses, self._poses_id  # the latest, after the pause
                with self._sending:
                    if self._closed:
                        return
                    self._connection.send(poses)
                sent_at = time.monotonic()
                self._take(self._connection.recv())
        except (EOFError, OSError):
            with self._lock:
                self._closed = True  # the mirror died or was closed: no more frames
                self._lock.notify_all()

    def _take(self, frame: bytes) -> None:
        with self._lock:
            self._frame = frame
            self._frame_id += 1
            self.frames_rendered += 1
            self._lock.notify_all()

    def close(self) -> None:
        """End the camera's thread and the mirror process."""
        with self._lock:
            self._closed = True
            self._lock.notify_all()
        with self._sending:
            try:
                self._connection.send(None)
            except OSError:
                pass
        self._process.join(5.0)
        if self._process.is_alive():
            self._process.terminate()
            self._process.join(1.0)
        self._thread.join(5.0)
        self._connection.close()
