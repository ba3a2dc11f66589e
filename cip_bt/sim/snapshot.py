"""A snapshot of a simulated world, as plain values, and its restoring.

PyBullet's own ``saveState`` lives in memory only; a question kept to be answered later
needs the moment it was asked in a file. A snapshot holds what rebuilds it: the scene,
the condition and seed a reset places the objects with, the movable bodies' poses and
velocities (:meth:`Scene.snapshot <cip_bt.sim.scenes.Scene.snapshot>`), and the robot's
joints, gripper, gripper rule, wrist filter and sample
(:meth:`SimRobot.state <cip_bt.sim.SimRobot.state>`). :func:`restore_snapshot` resets
the world with that condition and seed, then puts bodies and robot back; the robot is
held where it was.

What it leaves out: contact forces and the solver's warm start (the first physics step
after a restore settles them), and a line's schedule (it restores into one part's
teaching scene, see :mod:`cip_bt.sim.conveyor`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cip_bt.sim.world import World

SNAPSHOT_VERSION = 1
"""The layout of the snapshots this code takes and restores."""


def take_snapshot(world: World) -> dict[str, Any]:
    """The world as it is now (see the module), as plain JSON values."""
    objects = world.scene_object().snapshot()
    return {
        "version": SNAPSHOT_VERSION,
        "scene": world.scene,
        "condition": objects.pop("condition", world.condition),
        "seed": int(objects.pop("seed", world.seed)),
        "time": float(world.time),
        "robot": world.robot.state(),
        "objects": objects,
    }


def restore_snapshot(world: World, snapshot: dict[str, Any]) -> None:
    """Reset ``world`` to the snapshot's condition and seed, then put its bodies and the
    robot back (held where it was).

    Raises:
        ValueError: a snapshot of another version or scene, or one that does not fit
            the world (the message says which); the world is then reset but not
            restored.
    """
    if snapshot.get("version") != SNAPSHOT_VERSION:
        raise ValueError(
            f"snapshot version {snapshot.get('version')!r}; this cip_bt restores "
            f"{SNAPSHOT_VERSION}"
        )
    if snapshot.get("scene") != world.scene:
        raise ValueError(f"a snapshot of scene {snapshot.get('scene')!r}, not {world.scene!r}")
    world.reset(snapshot["condition"], int(snapshot["seed"]))
    try:
        world.scene_object().restore(snapshot["objects"])
        world.robot.restore(snapshot["robot"])
    except (KeyError, TypeError, IndexError) as exc:
        raise ValueError(f"the snapshot does not fit the world: {exc!r}") from None
