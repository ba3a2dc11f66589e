"""Teach mode: a person guides the simulated arm with the mouse in the GUI.

The arm is gravity-compensated with zero stiffness (only a little joint damping), so
it floats where it is left. Drag any link with the left mouse button (PyBullet's
mouse picking pulls it along). Keys, with the PyBullet window focused:

* ``g`` closes the gripper, or opens it if it is closed (the pedal of Sect. 5.1);
* ``q`` ends the demonstration.

The 50 Hz recording of the measured states is returned as a demonstration, in the
same form as :func:`cip_bt.sim.demonstrator.demonstrate` returns.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from cip_bt.robot import GripperCommand
from cip_bt.sim.recorder import Recorder
from cip_bt.sim.world import World

GRIPPER_KEY = ord("g")
"""Closes or opens the gripper."""
STOP_KEY = ord("q")
"""Ends the demonstration."""


def _pressed(events: dict[int, int], key: int) -> bool:
    return bool(events.get(key, 0) & pb.KEY_WAS_TRIGGERED)


def teach(world: World, *, max_duration: float = 120.0, realtime: bool = True) -> np.ndarray:
    """Record a demonstration given by a person in the GUI.

    Args:
        world: a world made with ``gui=True``.
        max_duration: the recording stops after this many seconds at the latest.
        realtime: pace the simulation to the wall clock.

    Returns:
        The measured 50 Hz state series, shape (N, 15).

    Raises:
        RuntimeError: the world has no GUI.
    """
    if not world.gui:
        raise RuntimeError("teach mode needs a world made with make_world(..., gui=True)")
    if max_duration <= 0.0:
        raise ValueError(f"max_duration must be positive, got {max_duration}")
    robot = world.robot
    recorder = Recorder(world, max_samples=max(1, round(max_duration / world.period)))
    closed = robot.gripper.command.close
    max_width = world.config.gripper.max_width
    paced = world.realtime
    world.realtime = realtime
    robot.controller.set_gravity_only(True)
    try:
        while len(recorder) < recorder.max_samples:
            events = pb.getKeyboardEvents(physicsClientId=world.client)
            if _pressed(events, STOP_KEY):
                break
            if _pressed(events, GRIPPER_KEY):
                closed = not closed
                robot.gripper.apply(GripperCommand(close=closed, width=max_width))
            recorder.step()
    finally:
        world.realtime = paced
        robot.controller.set_gravity_only(False)
        robot.hold()
        # The keys drove the gripper: the next target decides its command afresh.
        robot.gripper_rule.reset()
    return recorder.series()
