"""How much the camera's feature varies from one run to the next, and within a run.

The vision modality's noise floor (:data:`~cip_bt.learning.noise.VISION_NOISE_FLOOR`)
is one standard deviation of the feature from one execution to the next, as the other
sensors' floors are: :func:`feature_spread` measures it in the colour-sorting scene,
over fresh placements and lights (each run's seed draws both), for each box colour:
at rest, over many runs, and while the box is carried (the median feature of the held
steps of scripted demonstrations), as the box tilts in the fingers and the light falls
on its faces otherwise.

Run: ``python -m cip_bt.sim.vision_spread [--runs N] [--demonstrations N]``
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from cip_bt.sim.demonstrator import demonstrate
from cip_bt.sim.world import make_world
from cip_bt.state import GRASP_STATUS, HOLDING, VISION

SCENE = "colour-sorting"


def feature_spread(*, runs: int = 200, demonstrations: int = 40, seed: int = 0) -> dict[str, Any]:
    """The feature's spread per colour over ``runs`` placements and lights at rest, and
    over ``demonstrations`` scripted demonstrations while the box is carried.

    Returns:
        dict: for each condition ``mean`` and ``std`` (cr, cg) over the runs at rest, ``range``
        (the largest minus the smallest), ``carried_std`` (of the demonstrations' median
        feature while holding the box), ``within_run`` (the largest distance of a
        demonstration's feature from its own first value); and ``floor``, the largest
        standard deviation of any coordinate, colour and phase, rounded up to two
        significant digits.
    """
    out: dict[str, Any] = {"runs": runs, "demonstrations": demonstrations, "conditions": {}}
    largest = 0.0
    with make_world(SCENE, seed=seed) as world:
        camera = world.camera
        if camera is None:
            raise RuntimeError(f"the {SCENE} scene has no camera")
        for condition in world.conditions:
            features = []
            for k in range(runs):
                world.reset(condition, seed=seed * 100_000 + k)
                features.append(np.array(camera.feature))
            carried, within = [], []
            for k in range(demonstrations):
                world.reset(condition, seed=seed * 100_000 + runs + k)
                measured = demonstrate(world, seed=k)
                series = measured[:, VISION]
                carried.append(np.median(series[measured[:, GRASP_STATUS] == HOLDING], axis=0))
                within.append(float(np.linalg.norm(series - series[0], axis=1).max()))
            values = np.array(features)
            std = values.std(axis=0)
            held = np.array(carried).std(axis=0) if len(carried) > 1 else np.zeros(2)
            largest = max(largest, float(std.max()), float(held.max()))
            out["conditions"][condition] = {
                "mean": values.mean(axis=0).tolist(),
                "std": std.tolist(),
                "range": np.ptp(values, axis=0).tolist(),
                "carried_std": held.tolist(),
                "within_run": max(within) if within else 0.0,
            }
    out["floor"] = _round_up(largest)
    return out


def _round_up(value: float, digits: int = 2) -> float:
    if value <= 0.0:
        return 0.0
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(value)))
    return math.ceil(value * scale) / scale


def main(argv: list[str] | None = None) -> None:
    """Print the spread of each colour and the floor it gives."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--demonstrations", type=int, default=40)
    args = parser.parse_args(argv)
    spread = feature_spread(runs=args.runs, demonstrations=args.demonstrations)
    print(f"the camera's feature (cr, cg) in {SCENE}: {args.runs} placements and lights at "
          f"rest, {args.demonstrations} demonstrations per colour")
    for condition, row in spread["conditions"].items():
        mean, std, span, held = row["mean"], row["std"], row["range"], row["carried_std"]
        print(f"  {condition:5s} at rest: mean ({mean[0]:.4f}, {mean[1]:.4f})  std "
              f"({std[0]:.5f}, {std[1]:.5f})  range ({span[0]:.5f}, {span[1]:.5f})")
        print(f"        carried: std ({held[0]:.5f}, {held[1]:.5f}); largest move within a "
              f"demonstration {row['within_run']:.5f}")
    print(f"  noise floor (the largest std, rounded up): {spread['floor']}")


if __name__ == "__main__":
    main()
