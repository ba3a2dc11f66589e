"""Learn a grasp-and-lift action from two synthetic trials and monitor executions.

The story of Fig. 6e-h of the paper, on synthetic 50 Hz data: a model fitted on a
demonstration and its robot repetition (0.5 kg box) accepts a fresh execution, senses
a heavier box as a wrench anomaly, is refined with that execution, and then accepts the
heavier box while a far heavier one still fires. Every figure printed is computed.
A threshold is never below its modality's least value (``MIN_THRESHOLDS``, a chi-square
quantile); the largest training distance is printed beside it.

Run: ``PYTHONPATH=. python examples/learning_synthetic.py``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cip_bt.learning import ActionModel, Anomaly, AnomalyMonitor, synthetic
from cip_bt.state import FORCE

FZ = FORCE.start + 2


def execute(model: ActionModel, trial: np.ndarray) -> tuple[Anomaly | None, float]:
    """Monitor a trial step by step; return the anomaly and the mean update time [us]."""
    monitor = AnomalyMonitor(model)
    steps = min(len(trial), model.n_steps)
    start = time.perf_counter()
    for t in range(steps):
        if monitor.update(t, trial[t]) is not None:
            steps = t + 1
            break
    return monitor.anomaly, (time.perf_counter() - start) / steps * 1e6


def describe(label: str, anomaly: Anomaly | None, micros: float) -> None:
    if anomaly is None:
        print(f"  {label:<34} no anomaly                    ({micros:.1f} us/step)")
        return
    ratios = ", ".join(f"{name} {value:.2f}" for name, value in anomaly.ratios.items())
    print(
        f"  {label:<34} {anomaly.modality} anomaly: t_thresh={anomaly.t_thresh}, "
        f"t_anomaly={anomaly.t_anomaly}; D/eps: {ratios}"
    )


def thresholds(model: ActionModel) -> str:
    """Epsilon per modality, and the largest training distance it comes from (Eqs. 3-4)."""
    largest = np.max([model.mahalanobis_series(trial).max(axis=0) for trial in model.trials], 0)
    return ", ".join(
        f"{name} {eps:.2f} (largest D {d:.2f})"
        for (name, eps), d in zip(model.thresholds.items(), largest, strict=True)
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the demonstration")
    parser.add_argument("--heavy-kg", type=float, default=1.5, help="the heavier box")
    parser.add_argument("--extreme-kg", type=float, default=4.0, help="a far heavier box")
    args = parser.parse_args()
    seed, light = args.seed, 0.5

    demonstration, repetition = synthetic.demonstration_and_repetition(
        synthetic.grasp_and_lift, seed=seed, load_kg=light
    )
    print(f"Trials: demonstration {len(demonstration)} steps, repetition {len(repetition)} "
          f"steps (8 % slower, warped, box moved up to 2 mm), {light} kg box")
    start = time.perf_counter()
    model = ActionModel.fit([demonstration, repetition])
    fit_ms = (time.perf_counter() - start) * 1e3
    print(f"Fitted {model.n_steps} steps in {fit_ms:.0f} ms")
    print(f"  thresholds: {thresholds(model)}")

    print("Executions of the learned action:")
    nominal = synthetic.grasp_and_lift(seed=seed + 1, load_kg=light)
    describe(f"fresh execution, {light} kg", *execute(model, nominal))
    heavy = synthetic.grasp_and_lift(seed=seed + 2, load_kg=args.heavy_kg)
    describe(f"heavier box, {args.heavy_kg} kg", *execute(model, heavy))

    start = time.perf_counter()
    refined = model.refine(heavy)
    refine_ms = (time.perf_counter() - start) * 1e3
    held = slice(int(0.9 * model.n_steps), model.n_steps)
    print(f"Refined with the whole {args.heavy_kg} kg execution (auto-refine: finished with "
          f"monitoring off) in {refine_ms:.0f} ms, {len(refined.trials)} trials")
    print(f"  thresholds: {thresholds(refined)}")
    print(f"  while lifted: mean f_z {model.mean[held, FZ].mean():6.2f} N -> "
          f"{refined.mean[held, FZ].mean():6.2f} N, sigma f_z {model.std[held, FZ].mean():.2f} N"
          f" -> {refined.std[held, FZ].mean():.2f} N")

    print("Executions of the refined action:")
    again = synthetic.grasp_and_lift(seed=seed + 3, load_kg=args.heavy_kg)
    describe(f"heavier box again, {args.heavy_kg} kg", *execute(refined, again))
    describe(f"fresh execution, {light} kg", *execute(refined, nominal))
    extreme = synthetic.grasp_and_lift(seed=seed + 4, load_kg=args.extreme_kg)
    describe(f"far heavier box, {args.extreme_kg} kg", *execute(refined, extreme))


if __name__ == "__main__":
    main()
