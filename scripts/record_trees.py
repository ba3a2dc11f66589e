"""Re-record the task graphs shipped in ``trees/`` from the current code.

box-sorting, box-sorting-3, late-part and colour-sorting are the graphs their demos
teach (seed 0);
reorientation and contact-sorting are the CIP graphs the study's first simulated user
teaches (study seed 0). For every graph it prints what moved against the graph it
replaces: split steps, decision-state positions and thresholds.

    .venv/bin/python scripts/record_trees.py [--only NAME ...] [--dry-run]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from cip_bt.graph import TaskGraph

TREES = Path(__file__).resolve().parent.parent / "trees"
DEMOS = ("box-sorting", "box-sorting-3", "late-part", "colour-sorting")
STUDY = ("reorientation", "contact-sorting")


def _demo_graph(scene: str, scratch: Path) -> Path:
    from cip_bt.demo import run_demo

    out = scratch / scene
    run_demo(out=out, seed=0, echo=None, scene=scene)
    return out / "graph"


def _study_graph(task: str, scratch: Path) -> Path:
    from cip_bt.study.config import StudyConfig
    from cip_bt.study.runner import Job, run_program

    folder = scratch / task / "user00"
    job = Job(user=0, task=task, method="CIP", config=StudyConfig(), save_graph=str(folder))
    result = run_program(job)
    if result.error:
        raise RuntimeError(f"{task}: the first user's CIP program failed: {result.error}")
    return folder


def _summary(graph: TaskGraph) -> dict[str, object]:
    """What a reader compares between two recordings of one graph."""
    rows: dict[str, object] = {}
    for node in graph.nodes.values():
        if node.kind == "decision":
            rows[f"{node.id}.split_step"] = node.split_step
            rows[f"{node.id}.position"] = np.asarray(node.position, dtype=float)
    for name, action in sorted(graph.actions.items()):
        rows[f"{name}.n_steps"] = action.model.n_steps
        for modality, value in sorted(action.model.thresholds.items()):
            rows[f"{name}.eps.{modality}"] = float(value)
    return rows


def _compare(name: str, old: dict[str, object], new: dict[str, object]) -> None:
    print(f"{name}:")
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a is None or b is None:
            print(f"  {key:28s} {'-' if a is None else a!s:>12} -> {'-' if b is None else b!s}")
        elif isinstance(a, np.ndarray):
            moved = float(np.linalg.norm(np.asarray(b) - a))
            print(f"  {key:28s} moved {1000 * moved:7.2f} mm")
        elif a != b:
            change = f" ({100 * (b - a) / a:+.1f} %)" if isinstance(a, float) and a else ""
            print(f"  {key:28s} {a!s:>12} -> {b!s}{change}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=DEMOS + STUDY, help="graphs to record")
    parser.add_argument("--dry-run", action="store_true", help="compare only; keep the files")
    args = parser.parse_args(argv)
    names = args.only or list(DEMOS + STUDY)
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        for name in names:
            fresh = _demo_graph(name, scratch) if name in DEMOS else _study_graph(name, scratch)
            new = TaskGraph.load(fresh)
            target = TREES / name
            old = _summary(TaskGraph.load(target)) if (target / "graph.yaml").exists() else {}
            _compare(name, old, _summary(new))
            if not args.dry_run:
                staged = TREES / f".{name}.new"
                shutil.rmtree(staged, ignore_errors=True)
                new.save(staged)
                shutil.rmtree(target, ignore_errors=True)
                staged.rename(target)
    return 0


if __name__ == "__main__":
    sys.exit(main())
