"""Speed of the simulation: controlled stepping against bare PyBullet stepping.

For each scene, a scripted demonstration (nominal condition, seed 0) runs under the
impedance controller; the time spent inside ``pybullet.stepSimulation`` is the
physics, the rest of the tick loop is control and sensing. The same motion runs once
more with the full control law evaluated at every step (``exact_control``) for
comparison. Bare stepping of the same scene (the arm held by PyBullet's own joint
motors, the objects at rest) is measured alongside. Each figure is the best of a few
interleaved repeats, so other load on the machine affects them less.

Run: ``PYTHONPATH=. python benchmarks/sim.py [--repeats N]``
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from cip_bt.sim import SCENES, demonstrate, demonstrate_with_plan, make_world, replay
from cip_bt.state import CONTROL_RATE_HZ, HOLDING


@dataclass
class Timing:
    """Wall-clock seconds of one run and how many physics steps it took.

    Attributes:
        total: the whole run.
        physics: inside ``stepSimulation``.
        ticks: inside ``world.step()`` (physics, control and sensing).
        steps: physics steps.
    """

    total: float
    physics: float
    ticks: float
    steps: int

    @property
    def rtf(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.steps * 1e-3 / self.total

    @property
    def physics_us(self) -> float:
        return self.physics / self.steps * 1e6

    @property
    def control_us(self) -> float:
        """Control and sensing per physics step: the tick loop less the physics."""
        return (self.ticks - self.physics) / self.steps * 1e6

    @property
    def caller_us(self) -> float:
        """The caller's own work (here the demonstrator) per physics step."""
        return (self.total - self.ticks) / self.steps * 1e6


def _timed_demo(world, *, exact: bool) -> Timing:
    """Run the demonstration and split its time into physics and the rest."""
    original = pb.stepSimulation
    spent = [0.0, 0]
    clock = time.perf_counter

    def timed(*args, **kwargs):
        start = clock()
        original(*args, **kwargs)
        spent[0] += clock() - start
        spent[1] += 1

    world.reset(seed=0)
    robot = world.robot
    tick = robot.run_tick
    in_ticks = [0.0]

    def timed_tick():
        start = clock()
        tick()
        in_ticks[0] += clock() - start

    robot.exact_control = exact
    pb.stepSimulation = timed
    robot.run_tick = timed_tick
    try:
        start = clock()
        demonstrate(world, seed=0)
        total = clock() - start
    finally:
        pb.stepSimulation = original
        del robot.run_tick
        robot.exact_control = False
    return Timing(total=total, physics=spent[0], ticks=in_ticks[0], steps=spent[1])


def _bare(world, *, steps: int = 5000) -> Timing:
    """Step the scene with the arm held by PyBullet's motors, nothing else."""
    world.reset(seed=0)
    robot = world.robot
    pb.setJointMotorControlArray(
        robot.body, list(world.config.arm_joints), pb.POSITION_CONTROL,
        targetPositions=list(world.home_joints), forces=[200.0] * 7,
        physicsClientId=world.client,
    )
    start = time.perf_counter()
    for _ in range(steps):
        pb.stepSimulation(physicsClientId=world.client)
    total = time.perf_counter() - start
    world.reset(seed=0)
    return Timing(total=total, physics=total, ticks=total, steps=steps)


def _best(timings: list[Timing]) -> Timing:
    return min(timings, key=lambda t: t.total)


def _reset_ms(world, *, count: int = 20) -> float:
    start = time.perf_counter()
    for _ in range(count):
        world.reset(seed=0)
    return (time.perf_counter() - start) / count * 1e3


def main(argv: list[str] | None = None) -> None:
    """Print the table of real-time factors and per-step costs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    print("real-time factor (RTF) = simulated time / wall-clock time; 1 physics step = 1 ms")
    header = (
        f"{'scene':16s} {'controlled RTF':>14s} {'physics us':>10s} {'ctrl+sense us':>13s}"
        f" {'ratio':>6s} {'caller us':>9s} {'physics-only RTF':>16s} {'bare RTF':>9s}"
        f" {'full-law RTF':>12s} {'reset ms':>8s}"
    )
    print(header)
    for scene in SCENES:
        with make_world(scene) as world:
            fast, exact, bare = [], [], []
            for _ in range(args.repeats):
                fast.append(_timed_demo(world, exact=False))
                exact.append(_timed_demo(world, exact=True))
                bare.append(_bare(world))
            f, e, b = _best(fast), _best(exact), _best(bare)
            reset = _reset_ms(world)
        physics_rtf = 1e3 / f.physics_us
        print(
            f"{scene:16s} {f.rtf:14.1f} {f.physics_us:10.1f} {f.control_us:13.1f}"
            f" {f.control_us / f.physics_us:6.2f} {f.caller_us:9.1f} {physics_rtf:16.1f}"
            f" {b.rtf:9.1f}"
            f" {e.rtf:12.1f} {reset:8.1f}"
        )
    print(
        "physics us / ctrl+sense us: per physics step, inside stepSimulation / the rest of "
        "world.step()\n(reading joint states and the wrist sensor, the control law, sending "
        "torques, the 50 Hz sample);\ncaller us: the demonstrator's own planning and "
        "commands; controlled RTF includes all three.\nratio = ctrl+sense / physics;"
        " physics-only RTF = the same run if control, sensing and caller were free;\nbare RTF = "
        "stepping the scene at rest with PyBullet's joint motors; full-law RTF = the full\n"
        "control law evaluated at every step instead of its per-tick expansion."
    )
    _durations()
    _sensing()


def _carried_fz(measured: np.ndarray, targets: np.ndarray) -> float:
    """Mean f_z while the box is held high and the commanded motion stands still."""
    speed = np.r_[np.inf, np.linalg.norm(np.diff(targets[:, :3], axis=0), axis=1) * CONTROL_RATE_HZ]
    still = (measured[:, 14] == HOLDING) & (measured[:, 2] > 0.13) & (speed < 0.005)
    return float(measured[still, 9].mean())


def _held_width(measured: np.ndarray) -> float:
    return float(np.median(measured[measured[:, 14] == HOLDING, 13]))


def _demo(scene: str, condition: str) -> tuple[np.ndarray, np.ndarray]:
    with make_world(scene, condition=condition, seed=0) as world:
        return demonstrate_with_plan(world, seed=0)


def _sensing() -> None:
    """Print what the method senses: load, width, contact and tracking figures."""
    print("\nsensing (seed 0):")
    runs = {c: _demo("box-sorting", c) for c in ("wide-light", "wide-heavy", "small-light")}
    light = _carried_fz(*runs["wide-light"])
    heavy = _carried_fz(*runs["wide-heavy"])
    print(f"  f_z holding the light / heavy box: {light:.2f} / {heavy:.2f} N; difference "
          f"{light - heavy:.2f} N (0.5 kg x g = {0.5 * 9.81:.2f} N)")
    wide = _held_width(runs["wide-light"][0])
    small = _held_width(runs["small-light"][0])
    print(f"  finger distance on the wide / small box: {wide * 100:.2f} / {small * 100:.2f} cm;"
          f" difference {(wide - small) * 100:.2f} cm (widths differ by 2.00 cm)")
    aligned = _held_width(_demo("reorientation", "aligned")[0])
    rotated = _held_width(_demo("reorientation", "rotated")[0])
    print(f"  finger distance on the aligned / rotated block: {aligned * 100:.2f} / "
          f"{rotated * 100:.2f} cm (4.0 / 6.8 cm)")
    nominal, _ = _demo("contact-sorting", "free")
    with make_world("contact-sorting", condition="occupied", seed=0) as world:
        pressed = replay(world, nominal)
    holding = nominal[:, 14] == HOLDING
    print(f"  max f_z lowering the held block onto target I, free / occupied: "
          f"{nominal[holding, 9].max():.2f} / {pressed[holding, 9].max():.2f} N")
    errors = []
    for scene in SCENES:
        with make_world(scene) as world:
            for condition in world.conditions:
                world.reset(condition, seed=0)
                measured, targets = demonstrate_with_plan(world, seed=0)
                errors.append(np.linalg.norm(measured[:, :3] - targets[:, :3], axis=1).max())
    print(f"  tracking error on the demonstrator's paths, max over all conditions: "
          f"{max(errors) * 1000:.1f} mm (with the heavy box's static sag of "
          f"{0.75 * 9.81 / 1200 * 1000:.1f} mm)")


def _durations() -> None:
    """Print how long a demonstration from home takes in each condition."""
    print("\ndemonstration durations from home [s] (seeds 0, 1, 2):")
    for scene in SCENES:
        with make_world(scene) as world:
            for condition in world.conditions:
                lengths, solved = [], []
                for seed in range(3):
                    world.reset(condition, seed=seed)
                    lengths.append(len(demonstrate(world, seed=seed)) / CONTROL_RATE_HZ)
                    solved.append(world.success())
                print(f"  {scene:16s} {condition:12s} " + "  ".join(f"{d:5.2f}" for d in lengths)
                      + f"   success: {all(solved)}")


if __name__ == "__main__":
    main()
