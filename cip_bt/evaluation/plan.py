"""Which runs an evaluation records: seeds, conditions, faults and their onsets.

Every number comes from the evaluation's seed, so the same seed plans the same runs.
A fault that begins during the run begins at a step of the path a nominal run of the
same condition took (the decision states choose the same way until the fault shows):
a push, an obstacle or a sensor drift anywhere the hand moves, a slip only where the
object is held, never in the last second of the task, so that there is time to see it.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence

import numpy as np

from cip_bt.evaluation.runs import Record, RunSpec
from cip_bt.graph import TaskGraph
from cip_bt.sim.faults import FAULT_KINDS, MAGNITUDES, OBSTACLE_LEAD, FaultSpec
from cip_bt.state import CONTROL_RATE_HZ, GRASP_STATUS, HELD_ABOVE

__all__ = ["MOVING_SPEED", "fault_specs", "held_out_specs", "nominal_specs", "onset_steps"]

MOVING_SPEED = 0.02
"""Least planned hand speed [m/s] at which a push, obstacle or drift may begin."""

_TAIL = int(CONTROL_RATE_HZ)


def _seed(*parts: object) -> int:
    """A stable seed from the parts (CRC32 of their text)."""
    return zlib.crc32("/".join(map(str, parts)).encode()) & 0x7FFFFFFF


def nominal_specs(
    tree: str, conditions: Sequence[str], *, runs: int, seed: int, purpose: str = "nominal"
) -> list[RunSpec]:
    """``runs`` nominal runs, the conditions in turn, each with a fresh placement."""
    return [
        RunSpec(
            tree=tree, condition=conditions[i % len(conditions)], seed=_seed(seed, tree, purpose, i)
        )
        for i in range(runs)
    ]


def held_out_specs(
    tree: str, paths: dict[str, tuple[str, ...]], *, users: int, seed: int
) -> list[RunSpec]:
    """One demonstration by each of ``users`` users of the study's population, the
    conditions in turn, warped onto the path a nominal run of that condition took."""
    conditions = list(paths)
    return [
        RunSpec(
            tree=tree,
            condition=conditions[u % len(conditions)],
            seed=_seed(seed, tree, "held-out", u),
            user=u,
            path=paths[conditions[u % len(conditions)]],
        )
        for u in range(users)
    ]


def onset_steps(graph: TaskGraph, record: Record, kind: str) -> list[tuple[str, int]]:
    """The (action, step) pairs of ``record``'s path where a fault ``kind`` may begin."""
    lead = round(OBSTACLE_LEAD * CONTROL_RATE_HZ)
    out = []
    for tick, (action, step) in enumerate(zip(record.actions, record.steps, strict=True)):
        if tick >= record.ticks - _TAIL:
            break
        mean = graph.actions[action].model.mean
        if kind == "slip":
            if mean[step, GRASP_STATUS] > HELD_ABOVE and step + lead < len(mean):
                out.append((action, int(step)))
            continue
        ahead = mean[min(step + lead, len(mean) - 1), :3]
        if np.linalg.norm(ahead - mean[step, :3]) >= MOVING_SPEED * OBSTACLE_LEAD:
            out.append((action, int(step)))
    return out


def fault_specs(
    tree: str,
    graph: TaskGraph,
    pilots: dict[str, Record],
    *,
    runs: int,
    seed: int,
    kinds: Sequence[str] = FAULT_KINDS,
) -> list[RunSpec]:
    """``runs`` runs of every fault kind at each of its three magnitudes, the
    conditions in turn; onsets drawn from where each kind may begin on the pilot run
    (a nominal run) of the condition. A kind that needs a modality the graph's layout
    lacks (a colour, without a camera) is not planned."""
    conditions = list(pilots)
    specs = []
    for k, kind in enumerate(kinds):
        needs = FaultSpec(kind=kind, magnitude=MAGNITUDES[kind][0], seed=0).make().needs
        if needs is not None and needs not in graph.layout.modalities:
            continue  # a fault only a sensor the graph lacks could see
        for level, magnitude in enumerate(MAGNITUDES[kind]):
            for i in range(runs):
                condition = conditions[(i + level + k) % len(conditions)]
                run_seed = _seed(seed, tree, kind, level, i)
                rng = np.random.default_rng(run_seed)
                fault = FaultSpec(kind=kind, magnitude=magnitude, seed=run_seed)
                onset = None
                if not fault.make().at_reset:
                    where = onset_steps(graph, pilots[condition], kind)
                    if not where:
                        continue
                    onset = where[int(rng.integers(len(where)))]
                specs.append(
                    RunSpec(tree=tree, condition=condition, seed=run_seed, fault=fault, onset=onset)
                )
    return specs
