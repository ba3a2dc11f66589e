"""Speed and sensing of the simulation, each figure beside its target.

Speed: for each scene, a scripted demonstration (nominal condition, seed 0) runs under
the impedance controller; the time spent inside ``pybullet.stepSimulation`` is the
physics, the rest of the tick loop is control and sensing, the rest of the run the
demonstrator's own work. The same motion runs once more with the full control law
evaluated at every step (``exact_control``) for comparison. Bare stepping of the same
scene (the arm held by PyBullet's own joint motors, the objects at rest) is measured
alongside. Each figure is the best of a few interleaved repeats, so other load on the
machine affects them less; the CPU-time real-time factor is printed beside the
wall-clock one, as it changes less with other load.

Sensing (seed 0): the figures the method senses by, each beside its target and
tolerance: the load difference of a heavy and a light box, the finger distance
difference of a wide and a small box, the push-back when the held block meets an
occupied target, the tracking error on the demonstrator's paths, and bitwise
determinism of a demonstration repeated after other runs.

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

TARGET_RTF = 20.0
"""The controlled real-time factor the simulation is to reach, at 1 kHz physics."""


@dataclass
class Timing:
    """Seconds of one run and how many physics steps it took.

    Attributes:
        total: the whole run, wall clock.
        cpu: the whole run, CPU time of the process.
        physics: inside ``stepSimulation``, wall clock.
        ticks: inside ``world.step()`` (physics, control and sensing), wall clock.
        steps: physics steps.
    """

    total: float
    cpu: float
    physics: float
    ticks: float
    steps: int

    @property
    def rtf(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.steps * 1e-3 / self.total

    @property
    def cpu_rtf(self) -> float:
        """Simulated seconds per CPU second."""
        return self.steps * 1e-3 / self.cpu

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
        start, cpu = clock(), time.process_time()
        demonstrate(world, seed=0)
        total, cpu = clock() - start, time.process_time() - cpu
    finally:
        pb.stepSimulation = original
        del robot.run_tick
        robot.exact_control = False
    return Timing(total=total, cpu=cpu, physics=spent[0], ticks=in_ticks[0], steps=spent[1])


def _plain_demo(world) -> Timing:
    """Run the demonstration uninstrumented: its wall-clock and CPU time only."""
    world.reset(seed=0)
    start, cpu = time.perf_counter(), time.process_time()
    steps = len(demonstrate(world, seed=0)) * world.config.steps_per_tick
    total, cpu = time.perf_counter() - start, time.process_time() - cpu
    return Timing(total=total, cpu=cpu, physics=0.0, ticks=0.0, steps=steps)


def _bare(world, *, steps: int = 5000) -> Timing:
    """Step the scene with the arm held by PyBullet's motors, nothing else."""
    world.reset(seed=0)
    robot = world.robot
    pb.setJointMotorControlArray(
        robot.body, list(world.config.arm_joints), pb.POSITION_CONTROL,
        targetPositions=list(world.home_joints), forces=[200.0] * 7,
        physicsClientId=world.client,
    )
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        pb.stepSimulation(physicsClientId=world.client)
    total, cpu = time.perf_counter() - start, time.process_time() - cpu
    world.reset(seed=0)
    return Timing(total=total, cpu=cpu, physics=total, ticks=total, steps=steps)


def _best(timings: list[Timing]) -> Timing:
    return min(timings, key=lambda t: t.total)


def _reset_ms(world, *, count: int = 20) -> float:
    start = time.perf_counter()
    for _ in range(count):
        world.reset(seed=0)
    return (time.perf_counter() - start) / count * 1e3


def _speed(repeats: int) -> None:
    """Print the table of real-time factors and per-step costs."""
    print("real-time factor (RTF) = simulated time / wall-clock time; 1 physics step = 1 ms")
    header = (
        f"{'scene':16s} {'controlled RTF':>14s} {f'>= {TARGET_RTF:.0f}x':>6s} {'cpu RTF':>7s}"
        f" {'physics us':>10s} {'ctrl+sense us':>13s} {'caller us':>9s}"
        f" {'physics-only RTF':>16s} {'bare RTF':>8s} {'full-law RTF':>12s} {'reset ms':>8s}"
    )
    print(header)
    for scene in SCENES:
        with make_world(scene) as world:
            plain, fast, exact, bare = [], [], [], []
            for _ in range(repeats):
                plain.append(_plain_demo(world))
                fast.append(_timed_demo(world, exact=False))
                exact.append(_timed_demo(world, exact=True))
                bare.append(_bare(world))
            p, f, e, b = _best(plain), _best(fast), _best(exact), _best(bare)
            cpu = max(t.cpu_rtf for t in plain)
            reset = _reset_ms(world)
        verdict = "ok" if p.rtf >= TARGET_RTF else "BELOW"
        print(
            f"{scene:16s} {p.rtf:14.1f} {verdict:>6s}"
            f" {cpu:7.1f} {f.physics_us:10.1f} {f.control_us:13.1f} {f.caller_us:9.1f}"
            f" {1e3 / f.physics_us:16.1f} {b.rtf:8.1f} {e.rtf:12.1f} {reset:8.1f}"
        )
    print(
        "physics us / ctrl+sense us: per physics step, inside stepSimulation / the rest of "
        "world.step()\n(reading joint states and the wrist sensor, the control law, sending "
        "torques, the 50 Hz sample);\ncaller us: the demonstrator's own planning and "
        "commands; controlled RTF includes all three\n(it comes from runs without the "
        "timers that split the time, which cost about 1 us per step);\ncpu RTF: the same "
        "runs against the process's CPU time (less affected by other load);\nphysics-only "
        "RTF: the same run if control, sensing and caller were free; bare RTF: stepping\n"
        "the scene at rest with PyBullet's joint motors; full-law RTF: the full control "
        "law evaluated at\nevery step instead of its per-tick expansion."
    )


@dataclass(frozen=True)
class Figure:
    """A sensing figure beside its target.

    Attributes:
        name: what is measured.
        value: the measurement, formatted with its unit.
        target: the target and its tolerance, formatted.
        ok: whether the measurement is within the tolerance.
        detail: the measurements the figure comes from.
    """

    name: str
    value: str
    target: str
    ok: bool
    detail: str = ""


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


def _within(value: float, target: float, tolerance: float) -> bool:
    return abs(value - target) <= tolerance


def sensing_figures() -> list[Figure]:
    """Measure the sensing figures (seed 0) and compare each with its target."""
    runs = {c: _demo("box-sorting", c) for c in ("wide-light", "wide-heavy", "small-light")}
    light, heavy = _carried_fz(*runs["wide-light"]), _carried_fz(*runs["wide-heavy"])
    wide, small = _held_width(runs["wide-light"][0]), _held_width(runs["small-light"][0])
    nominal, _ = _demo("contact-sorting", "free")
    with make_world("contact-sorting", condition="occupied", seed=0) as world:
        pressed = replay(world, nominal)
    holding = nominal[:, 14] == HOLDING
    free_fz, pressed_fz = nominal[holding, 9].max(), pressed[holding, 9].max()
    errors, deterministic = _tracking_and_determinism()
    return [
        Figure(
            "load difference, light - heavy box", f"{light - heavy:.2f} N", "4.9 +- 0.3 N",
            _within(light - heavy, 4.9, 0.3),
            f"f_z holding them {light:.2f} / {heavy:.2f} N (0.5 kg x g = 4.91 N)",
        ),
        Figure(
            "width difference, wide - small box", f"{(wide - small) * 100:.2f} cm",
            "2.0 +- 0.1 cm", _within((wide - small) * 100, 2.0, 0.1),
            f"finger distance {wide * 100:.2f} / {small * 100:.2f} cm (6.5 / 4.5 cm boxes)",
        ),
        Figure(
            "push-back on the occupied target", f"{pressed_fz:.2f} N", "> 10 N",
            pressed_fz > 10.0, f"max f_z lowering the held block, free target {free_fz:.2f} N",
        ),
        Figure(
            "tracking error, max over conditions", f"{max(errors) * 1000:.1f} mm", "<= 10 mm",
            max(errors) <= 0.010,
            f"the heavy box's static sag alone is {0.75 * 9.81 / 1200 * 1000:.1f} mm",
        ),
        Figure(
            "bitwise determinism per seed", "yes" if deterministic else "NO", "yes",
            deterministic, "each scene's demonstration repeated after its other conditions",
        ),
    ]


def _tracking_and_determinism() -> tuple[list[float], bool]:
    """Tracking errors of every condition's demonstration; whether a repeat is bitwise."""
    errors = []
    deterministic = True
    for scene in SCENES:
        with make_world(scene) as world:
            first = None
            for condition in world.conditions:
                world.reset(condition, seed=0)
                measured, targets = demonstrate_with_plan(world, seed=0)
                errors.append(np.linalg.norm(measured[:, :3] - targets[:, :3], axis=1).max())
                first = measured if first is None else first
            world.reset(world.conditions[0], seed=0)
            again, _ = demonstrate_with_plan(world, seed=0)
            deterministic = deterministic and np.array_equal(again, first)
    return errors, deterministic


def _sensing() -> None:
    """Print the sensing figures beside their targets."""
    print("\nsensing (seed 0):")
    print(f"  {'figure':38s} {'measured':>10s}  {'target':14s} verdict")
    figures = sensing_figures()
    for f in figures:
        print(f"  {f.name:38s} {f.value:>10s}  {f.target:14s} {'ok' if f.ok else 'OUT'}")
        print(f"    ({f.detail})")
    aligned = _held_width(_demo("reorientation", "aligned")[0])
    rotated = _held_width(_demo("reorientation", "rotated")[0])
    print(f"  finger distance on the aligned / rotated block: {aligned * 100:.2f} / "
          f"{rotated * 100:.2f} cm (4.0 / 6.8 cm edges)")
    print(f"  all figures within tolerance: {all(f.ok for f in figures)}")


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


def main(argv: list[str] | None = None) -> None:
    """Print the speed table, the demonstration durations and the sensing figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    _speed(args.repeats)
    _durations()
    _sensing()


if __name__ == "__main__":
    main()
