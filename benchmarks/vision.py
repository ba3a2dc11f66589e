"""The camera's cost: the simulation with and without it, and the vision monitor's tick.

Prints, measured side by side in one run, each figure beside its target:

* the real-time factor of the colour-sorting scene's scripted demonstration (nominal
  condition, seed 0) in a world with its camera and in the same world without one
  (``make_world(..., camera=False)``), interleaved, best of a few repeats; the target
  with the camera is 10x real time or more. CPU-time factors are printed beside the
  wall-clock ones (they change less with other load);
* what one camera frame costs (copying the objects' poses, rendering 80 x 60 pixels,
  the feature) and how many frames a second of simulation renders;
* the anomaly monitor's cost per tick (``AnomalyMonitor.update_measured``, what the
  guard calls) for a 15-D model and for a vision model (17-D) of the same synthetic
  action, median of repeats; the target is that vision adds at most half to the 15-D
  monitor's cost (one more product, over its 2 x 2 block).

Times are CPU time of this process or thread where said, else wall clock.

Run: ``PYTHONPATH=. python benchmarks/vision.py [--repeats N]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from cip_bt.learning import ActionModel, AnomalyMonitor, synthetic
from cip_bt.sim import demonstrate, make_world

SCENE = "colour-sorting"
TARGET_RTF = 10.0
"""The real-time factor the simulation with its camera is to reach."""
TARGET_MONITOR_RATIO = 1.5
"""The vision monitor's tick at most this many times the 15-D monitor's."""


def _demo_rtf(world) -> tuple[float, float, int]:
    """Wall-clock and CPU real-time factor of one scripted demonstration, and its ticks."""
    world.reset(seed=0)
    start, cpu = time.perf_counter(), time.process_time()
    ticks = len(demonstrate(world, seed=0))
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    simulated = ticks / 50.0
    return simulated / wall, simulated / cpu, ticks


def _speed(repeats: int) -> None:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"the {SCENE} scene's scripted demonstration (seed 0), best of {repeats} "
          f"(load average {load:.1f} on {os.cpu_count()} cores; the wall clock counts "
          "other processes' load, the CPU time does not):")
    with make_world(SCENE, camera=True) as seen, make_world(SCENE, camera=False) as blind:
        runs: dict[str, list[tuple[float, float, int]]] = {"camera": [], "none": []}
        for _ in range(repeats):
            runs["camera"].append(_demo_rtf(seen))
            runs["none"].append(_demo_rtf(blind))
        frame_ms = _frame_ms(seen)
        spec = seen.camera.spec
    for key, label in (("none", "without a camera"), ("camera", "with its camera")):
        wall = max(r[0] for r in runs[key])
        cpu = max(r[1] for r in runs[key])
        verdicts = ", ".join(
            f"{name} {'ok' if value >= TARGET_RTF else 'BELOW'}"
            for name, value in (("wall", wall), ("cpu", cpu))
        )
        target = f"(target >= {TARGET_RTF:.0f}x: {verdicts})"
        print(f"  {label:18s} RTF {wall:6.1f}x   cpu RTF {cpu:6.1f}x  "
              + (target if key == "camera" else "(no target)"))
    per_second = spec.rate_hz
    print(f"  one frame ({spec.width} x {spec.height}, sync + render + feature): "
          f"{frame_ms:.2f} ms; {per_second:.0f} frames per simulated second = "
          f"{frame_ms * per_second:.1f} ms of camera per simulated second (no target)")


def _frame_ms(world) -> float:
    """The camera's cost per frame, best of five blocks of 100 frames."""
    camera = world.camera
    world.reset(seed=0)
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(100):
            camera._frame()
        best = min(best, (time.perf_counter() - start) / 100)
    return best * 1e3


def _monitor_us(model: ActionModel, *, repeats: int = 9) -> float:
    """Median CPU time of one ``update_measured`` over the model's mean, in us."""
    monitor = AnomalyMonitor(model)
    samples = [np.array(row) for row in model.mean]
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        for _ in range(10):
            monitor.reset()
            for t, x in enumerate(samples):
                monitor.update_measured(t, x)
        times.append((time.thread_time() - start) / (10 * len(samples)))
    return statistics.median(times) * 1e6


def _monitor() -> None:
    demo, repetition = synthetic.demonstration_and_repetition(synthetic.grasp_and_lift)
    base = ActionModel.fit([demo, repetition])
    colour = (0.72, 0.14)
    vision = ActionModel.fit(
        [synthetic.with_colour(demo, colour, seed=0), synthetic.with_colour(repetition, colour)]
    )
    base_us, vision_us = _monitor_us(base), _monitor_us(vision)
    ratio = vision_us / base_us
    verdict = "ok" if ratio <= TARGET_MONITOR_RATIO else "ABOVE"
    print("\nthe anomaly monitor per tick (update_measured, CPU time, median of 9):")
    print(f"  15-D model (pose, wrench, gripper):       {base_us:6.2f} us  (no target)")
    print(f"  vision model (17-D, and vision):           {vision_us:6.2f} us")
    print(f"  ratio:                                     {ratio:6.2f}x  "
          f"(target <= {TARGET_MONITOR_RATIO}x: {verdict})")


def main(argv: list[str] | None = None) -> None:
    """Print the real-time factors, the frame cost and the monitor's tick."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    _speed(args.repeats)
    _monitor()


if __name__ == "__main__":
    main()
