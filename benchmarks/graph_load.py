"""Time to load each shipped task graph (``TaskGraph.load``), and to save it again.

Loading checks everything it reads: the limits of ``cip_bt.graph.limits`` before
anything is inflated, every field of graph.yaml, both checksums, every array, the
thresholds derived again from each action's trials (``cip_bt.learning.derived``) and
the graph's invariants. Prints the median of several loads per graph (CPU time of this
thread, ``time.thread_time``, so that other processes on a shared machine do not
count) beside the target: a load well under a second, as a command starts.

Run: ``python benchmarks/graph_load.py``
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from cip_bt.data import shipped_trees
from cip_bt.graph import TaskGraph

REPEATS = 7
TARGET_MS = 250.0


def median_ms(call) -> float:
    times = []
    for _ in range(REPEATS):
        start = time.thread_time()
        call()
        times.append((time.thread_time() - start) * 1000.0)
    return statistics.median(times)


def main() -> None:
    print(f"{'graph':18s} {'load ms':>8s} {'save ms':>8s}   target: load < {TARGET_MS:.0f} ms")
    with tempfile.TemporaryDirectory() as scratch:
        for name, folder in shipped_trees().items():
            graph = TaskGraph.load(folder)
            load = median_ms(lambda folder=folder: TaskGraph.load(folder))
            target = Path(scratch) / name
            save = median_ms(lambda graph=graph, target=target: graph.save(target))
            verdict = "ok" if load < TARGET_MS else "OVER"
            print(f"{name:18s} {load:8.1f} {save:8.1f}   {verdict}")


if __name__ == "__main__":
    main()
