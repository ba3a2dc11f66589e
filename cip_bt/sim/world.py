"""A PyBullet world: the table, a scene's objects and the Panda under impedance control.

``make_world(scene)`` builds it; ``world.step()`` advances one 50 Hz tick (20 physics
steps at 1 kHz); ``world.reset(condition, seed)`` restores the scene, its objects and
the robot's home configuration. A world with a camera (:mod:`cip_bt.sim.camera`; the
scene's own, or ``make_world(..., camera=True)``) renders it off-screen and its robot
measures the vision layout; the light of a run comes from its seed. Every reset, the
first one included, creates the movable objects afresh (no contact history survives),
places them from the seed and puts the robot at rest at home, so a seed gives bitwise
the same run whatever ran before. Changing the condition rebuilds the world.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data

from cip_bt.sim.camera import CameraSpec, Lighting, SimCamera
from cip_bt.sim.config import DEFAULT_ROBOT, RobotConfig, load_robot_config
from cip_bt.sim.controller import solve_ik
from cip_bt.sim.panda import SimRobot
from cip_bt.sim.scenes import SCENES, Scene, Task
from cip_bt.state import CONTROL_RATE_HZ

HOME_ROTATION = np.diag([1.0, -1.0, -1.0])
"""The hand pointing down, fingers closing along the world y axis."""

HOME_SEED = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, np.pi / 4, 0.04, 0.04])
"""Where the search for the home configuration starts: elbow up, wrist turned."""

CONE_FRICTION = False
"""Friction model of the contacts: PyBullet's implicit friction cone, or the pyramid of
two friction directions clamped each on its own. The pyramid costs 13 % less physics
time at 10 solver iterations, and the fingers then hold a box at the same width
whatever the seed (2.00 +- 0.01 cm apart for the wide and small box over seeds 0-4,
against 2.00-2.09 cm with the cone). With the pyramid, Bullet's multibody solver sets
up the rows of spinning friction (the Panda's fingers have 0.1 in the URDF) but never
solves them, so they act only with the cone; see ``_drop_unsolved_friction``."""


class World:
    """A scene in PyBullet with the simulated Panda; use :func:`make_world` to build one.

    Attributes:
        robot: the simulated robot (implements :class:`cip_bt.robot.Robot`).
        camera: the world's camera, or None; the robot's samples then end with its
            feature.
        client: the PyBullet client id.
        gui: whether the world is shown in a window.
        realtime: if True, :meth:`step` waits so that simulated time keeps pace with
            the wall clock (for watching in the GUI); False runs as fast as it can.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        condition: str,
        seed: int,
        gui: bool,
        config: RobotConfig,
        camera: CameraSpec | None = None,
    ) -> None:
        self._scene = scene
        self.config = config
        if gui:
            _check_display()
        self.gui = gui
        self.realtime = False
        self._pace_origin: tuple[float, float] | None = None
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not connect to PyBullet (is a display available?)")
        self._closed = False
        self._condition = condition
        self._seed = int(seed)
        self._built = False
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        self._configure()
        self.robot = SimRobot(client=self.client, config=config)
        self.camera = None if camera is None else SimCamera(camera)
        self.robot.camera = self.camera
        self._build()
        self.home_joints = solve_ik(
            self.robot.controller, position=scene.home_position, rotation=HOME_ROTATION,
            seed=HOME_SEED,
        )
        self._start()

    # ---------------------------------------------------------------- public
    @property
    def scene(self) -> str:
        """The scene's name."""
        return self._scene.name

    @property
    def conditions(self) -> tuple[str, ...]:
        """The scene's condition names; the first is the nominal one."""
        return self._scene.conditions

    @property
    def condition(self) -> str:
        """The current condition."""
        return self._condition

    @property
    def seed(self) -> int:
        """The seed of the current run."""
        return self._seed

    @property
    def time(self) -> float:
        """Simulated time since the last reset [s]."""
        return self.robot.time

    @property
    def period(self) -> float:
        """The tick period [s]."""
        return 1.0 / CONTROL_RATE_HZ

    def step(self) -> None:
        """Advance one 50 Hz tick under the last command.

        Raises:
            SimulationError: the simulation blew up.
        """
        self._check_open()
        self.robot.run_tick()
        if self._scene.moves:
            self._scene.advance(self.time, self.robot.measure()[:3])
        if self.camera is not None:
            self.camera.advance()
        if self.realtime:
            self._pace()
        else:
            self._pace_origin = None

    def _pace(self) -> None:
        """Sleep until the wall clock catches up with the simulated time."""
        now = time.perf_counter()
        if self._pace_origin is None:
            self._pace_origin = (now, self.time)
        wall, sim = self._pace_origin
        lag = wall + (self.time - sim) - now
        if lag > 0.0:
            time.sleep(lag)

    def reset(self, condition: str | None = None, seed: int | None = None) -> None:
        """Restore the scene, its objects and the robot's home configuration.

        Args:
            condition: the condition to set up; None keeps the current one.
            seed: the seed of the objects' placement; None keeps the current one.

        Raises:
            ValueError: an unknown condition (the message lists the valid ones).
        """
        self._check_open()
        self._pace_origin = None
        new = self._scene.check_condition(condition or self._condition)
        if seed is not None:
            self._seed = int(seed)
        if new != self._condition:
            self._condition = new
            self._build()
        self._start()

    def success(self) -> bool:
        """Do the objects' final poses fulfil the task of the current condition?"""
        self._check_open()
        return self._scene.success(self._condition)

    def task(self) -> Task:
        """The ground truth of the current condition (what the user knows)."""
        return self._scene.task(self._condition)

    def scene_object(self) -> Scene:
        """The scene instance (fixtures, object ids, geometry)."""
        return self._scene

    def close(self) -> None:
        """Disconnect from PyBullet; further calls raise RuntimeError."""
        if not self._closed:
            pb.disconnect(physicsClientId=self.client)
            if self.camera is not None:
                self.camera.close()
            self._closed = True

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    # --------------------------------------------------------------- private
    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the world is closed")

    def _configure(self) -> None:
        c = self.client
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        pb.setTimeStep(self.config.time_step, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            deterministicOverlappingPairs=1,
            numSolverIterations=self.config.solver_iterations,
            enableConeFriction=int(CONE_FRICTION),
            physicsClientId=c,
        )

    def _build(self) -> None:
        """Rebuild everything for the current condition."""
        c = self.client
        if self._built:
            pb.resetSimulation(physicsClientId=c)
            self._configure()
            self.robot.load()
        _drop_unsolved_friction(self.robot)
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 0, physicsClientId=c)
        self._scene.build(c, self._condition)
        if self.gui:
            pb.resetDebugVisualizerCamera(
                cameraDistance=1.1, cameraYaw=60.0, cameraPitch=-35.0,
                cameraTargetPosition=[0.4, 0.0, 0.1], physicsClientId=c,
            )
            pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 1, physicsClientId=c)
        self._built = True

    def _start(self) -> None:
        """Renew and place the objects from the seed, put the robot at rest at home."""
        self._scene.renew_objects()
        self._scene.place(self._condition, np.random.default_rng(self._seed))
        self.robot.reset(joints=self.home_joints, width=self.config.gripper.max_width)
        if self.camera is not None:
            self.camera.reset(
                source=self.client, watched=self.task().object_id, robot=self.robot.body,
                lighting=Lighting.of_seed(self._seed),
            )


def _drop_unsolved_friction(robot: SimRobot) -> None:
    """Zero the robot's spinning friction where the solver would not use it anyway.

    Without the friction cone Bullet's multibody solver builds a constraint row per
    contact point for spinning friction (a Jacobian and the arm's response to it, 6 %
    of the physics time while the fingers hold a block) and then skips it in every
    iteration. Without those rows the simulation is bitwise the same, only faster.
    """
    if CONE_FRICTION:
        return
    for link in range(pb.getNumJoints(robot.body, physicsClientId=robot.client)):
        pb.changeDynamics(robot.body, link, spinningFriction=0.0, physicsClientId=robot.client)


def _check_display() -> None:
    """Raise RuntimeError if a GUI cannot open: PyBullet would end the process instead."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise RuntimeError(
            "gui=True needs a display, but neither DISPLAY nor WAYLAND_DISPLAY is set"
        )


def make_world(
    scene: str,
    *,
    condition: str | None = None,
    seed: int = 0,
    gui: bool = False,
    robot: str | Path | None = None,
    camera: bool | None = None,
) -> World:
    """Build a world for one of the :data:`~cip_bt.sim.scenes.SCENES`.

    Args:
        scene: the scene name.
        condition: one of the scene's conditions; None for the nominal (first) one.
        seed: the seed of the objects' placement.
        gui: show the world in a PyBullet window.
        robot: path of a robot description; the bundled Panda (:data:`DEFAULT_ROBOT`)
            if None.
        camera: True for a camera (the scene's, else the default
            :class:`~cip_bt.sim.camera.CameraSpec`), False for none; None (the default)
            as the scene has it.

    Raises:
        ValueError: an unknown scene or condition (the message lists the valid ones).
        RobotConfigError: a robot description that cannot be used (a ValueError; the
            message names the file and the field).
        RuntimeError: ``gui=True`` without a display.
    """
    if scene not in SCENES:
        raise ValueError(f"unknown scene {scene!r}; valid scenes: {', '.join(SCENES)}")
    if gui:
        _check_display()
    instance = SCENES[scene]()
    chosen = instance.check_condition(condition)
    config = load_robot_config(robot if robot is not None else DEFAULT_ROBOT)
    spec = instance.camera
    if camera is not None:
        spec = (spec or CameraSpec()) if camera else None
    return World(instance, condition=chosen, seed=seed, gui=gui, config=config, camera=spec)
