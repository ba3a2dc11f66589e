"""Wall time of the whole box-sorting demo, split into where it goes.

Prints the total and its parts, measured in one run of ``run_demo``:

* simulation: ``World.step`` (physics, impedance control, sensing; demonstrations and
  repetitions included, as they step the world),
* learning: ``ActionModel.fit`` and ``ActionModel.refine`` (DTW, EM, GMR, thresholds),
* tree ticking: ``TaskTree.tick_once`` (behaviours, monitors, recompiles),
* outputs: saving the graph, pictures, plots and the summary,
* the rest: world construction and resets, the demonstrator's planning, logging.

Run: ``PYTHONPATH=. python benchmarks/demo.py``
"""

from __future__ import annotations

import functools
import tempfile
import time
from collections import defaultdict

from cip_bt.demo import box_sorting as demo
from cip_bt.learning import ActionModel
from cip_bt.sim import World
from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.task_tree import TaskTree

SPENT: dict[str, float] = defaultdict(float)
CALLS: dict[str, int] = defaultdict(int)


def timed(owner, name: str, part: str, *, static: bool = False) -> None:
    """Replace ``owner.name`` by a wrapper that adds its wall time to ``part``."""
    original = getattr(owner, name)
    function = original.__func__ if static else original

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            SPENT[part] += time.perf_counter() - start
            CALLS[part] += 1

    setattr(owner, name, classmethod(wrapper) if static else wrapper)


def main() -> None:
    timed(World, "step", "simulation")
    timed(ActionModel, "fit", "learning", static=True)
    timed(ActionModel, "refine", "learning")
    timed(TaskTree, "tick_once", "tree ticking")
    timed(demo, "write_outputs", "outputs")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        result = demo.run_demo(out=out, seed=0, echo=None)
    total = time.perf_counter() - start
    simulated = CALLS["simulation"] / CONTROL_RATE_HZ
    print(f"box-sorting demo, seed 0: {total:.1f} s wall, {simulated:.0f} s simulated "
          f"({simulated / SPENT['simulation']:.1f}x real time while stepping)")
    print(f"  all boxes sorted: {result.summary()['all_succeeded']}")
    rest = total - sum(SPENT.values())
    for part in ("simulation", "learning", "tree ticking", "outputs"):
        print(f"  {part:13s} {SPENT[part]:6.2f} s  {100 * SPENT[part] / total:5.1f} %"
              f"  ({CALLS[part]} calls)")
    print(f"  {'the rest':13s} {rest:6.2f} s  {100 * rest / total:5.1f} %")


if __name__ == "__main__":
    main()
