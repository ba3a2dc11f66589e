"""Open a scene in the PyBullet GUI: watch it, watch a demonstration, or teach one.

Usage::

    python -m cip_bt.sim box-sorting --condition small-heavy          # look around
    python -m cip_bt.sim reorientation --condition rotated --demo     # scripted demo
    python -m cip_bt.sim contact-sorting --teach --out demo.npy       # teach by mouse

In the window: a left-button drag on a body pulls it (in teach mode, drag the arm
by any link); ctrl (alt on macOS) with a left-button drag turns the view, the wheel
zooms. ``g`` opens or closes the gripper in teach mode, ``q`` ends teach mode and
then closes the viewer.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pybullet as pb

from cip_bt.sim.demonstrator import demonstrate
from cip_bt.sim.scenes import SCENES
from cip_bt.sim.teach import STOP_KEY, teach
from cip_bt.sim.world import make_world


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m cip_bt.sim", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scene", choices=sorted(SCENES))
    parser.add_argument("--condition", default=None, help="the nominal one if omitted")
    parser.add_argument("--seed", type=int, default=0)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--demo", action="store_true", help="run the scripted demonstrator")
    mode.add_argument("--teach", action="store_true", help="teach a demonstration by mouse")
    parser.add_argument("--out", default=None, help="save the recorded series (.npy)")
    return parser


def _watch(world) -> None:
    """Hold the robot still and show the scene until ``q`` is pressed."""
    world.realtime = True
    world.robot.hold()
    while True:
        events = pb.getKeyboardEvents(physicsClientId=world.client)
        if events.get(STOP_KEY, 0) & pb.KEY_WAS_TRIGGERED:
            return
        world.step()


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        world = make_world(args.scene, condition=args.condition, seed=args.seed, gui=True)
    except (ValueError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    with world:
        series = None
        if args.demo:
            world.realtime = True
            series = demonstrate(world, seed=args.seed)
            print(f"demonstration: {len(series)} samples, success: {world.success()}")
        elif args.teach:
            series = teach(world)
            print(f"taught: {len(series)} samples, success: {world.success()}")
        if series is not None and args.out:
            np.save(args.out, series)
            print(f"saved {args.out}")
        _watch(world)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
