"""PyBullet simulation: the Panda under Cartesian impedance control, the paper's scenes,
and scripted kinesthetic demonstrations.

``make_world(scene, condition=..., seed=...)`` builds a :class:`World`; its ``robot``
implements :class:`cip_bt.robot.Robot`; ``world.step()`` advances one 50 Hz tick.
:func:`demonstrate` records a scripted demonstration from the robot's current state;
:func:`replay` repeats a recorded series on the robot; :func:`teach` records a
person's demonstration in the GUI; a :class:`Recorder` collects the 50 Hz series.
``python -m cip_bt.sim SCENE`` opens a scene in the GUI.
"""

from __future__ import annotations

from cip_bt.sim.config import RobotConfig, load_robot_config
from cip_bt.sim.demonstrator import demonstrate, demonstrate_with_plan, replay
from cip_bt.sim.panda import SimRobot, SimulationError
from cip_bt.sim.recorder import Recorder
from cip_bt.sim.scenes import SCENES, Scene, Task
from cip_bt.sim.teach import teach
from cip_bt.sim.world import World, make_world

__all__ = [
    "SCENES",
    "Recorder",
    "RobotConfig",
    "Scene",
    "SimRobot",
    "SimulationError",
    "Task",
    "World",
    "demonstrate",
    "demonstrate_with_plan",
    "load_robot_config",
    "make_world",
    "replay",
    "teach",
]
