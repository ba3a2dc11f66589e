"""An evaluation of the anomaly detection: record the runs, measure every detector.

:func:`run_evaluation` records, per tree, nominal executions with fresh placements,
faulted executions (every kind at three magnitudes), held-out demonstrations of other
users and nominal calibration executions (the refinements of the learning curve), on
worker processes. Then every detector (:class:`~cip_bt.evaluation.variants.Detector`)
is measured on the same recorded runs: the detection table of the default detector
(the graph's own models, the default rule, e = 30), the threshold rules side by side
with the baseline, and the learning curves over trials and e.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cip_bt.evaluation.config import DEFAULT_VARIANT, EvaluationConfig
from cip_bt.evaluation.detect import raw_deviation, scores
from cip_bt.evaluation.metrics import auc_table, outcome, summarise
from cip_bt.evaluation.plan import fault_specs, held_out_specs, nominal_specs
from cip_bt.evaluation.runs import Record, RunSpec, load_tree, run_many
from cip_bt.evaluation.variants import BASELINE, Detector, refined_variants, thresholds_of
from cip_bt.learning.thresholds import DEFAULT_CONSECUTIVE, DEFAULT_THRESHOLD_RULE
from cip_bt.sim.scenes import SCENES

if TYPE_CHECKING:
    from cip_bt.study.backends import Backend

__all__ = ["DEFAULT_DETECTOR", "detectors", "record_runs", "run_evaluation"]

DEFAULT_DETECTOR = Detector(DEFAULT_VARIANT, DEFAULT_THRESHOLD_RULE, DEFAULT_CONSECUTIVE)
"""The detector of the detection table: what a shipped graph does today."""

TWO_TRIALS = "trials-2"
"""The variant of the paper's two trials (a demonstration and its repetition)."""


def detectors(config: EvaluationConfig) -> list[Detector]:
    """Every rule on every variant at the default e, and every e for every rule on the
    shipped models and at two trials."""
    variants = [DEFAULT_VARIANT, *(f"trials-{2 + k}" for k in range(config.refinements + 1))]
    out = [Detector(v, r, DEFAULT_CONSECUTIVE) for v in variants for r in config.rules]
    out += [
        Detector(v, r, e)
        for v in (DEFAULT_VARIANT, TWO_TRIALS)
        for r in config.rules
        for e in config.consecutive
        if e != DEFAULT_CONSECUTIVE
    ]
    return out


def record_runs(
    config: EvaluationConfig,
    *,
    progress: Callable[[str], None],
    backend: Backend | None = None,
) -> dict[str, dict[str, list[Record]]]:
    """Per tree the recorded runs by purpose: nominal, faulted, held_out, calibration."""
    plans: dict[str, dict[str, list[RunSpec]]] = {}
    for tree in config.trees:
        graph = load_tree(tree)
        if graph.name not in SCENES:
            raise ValueError(f"tree {tree}: its graph {graph.name!r} names no scene")
        conditions = SCENES[graph.name].conditions
        plans[tree] = {
            "nominal": nominal_specs(tree, conditions, runs=config.nominal, seed=config.seed),
            "calibration": nominal_specs(
                tree,
                conditions,
                runs=config.refinements * len(conditions),
                seed=config.seed,
                purpose="calibration",
            ),
        }
    first = [spec for plan in plans.values() for spec in plan["nominal"] + plan["calibration"]]
    progress(f"recording {len(first)} nominal executions")
    done = iter(run_many(first, workers=config.workers, backend=backend, progress=progress))
    recorded = {
        tree: {purpose: [next(done) for _ in specs] for purpose, specs in plan.items()}
        for tree, plan in plans.items()
    }
    second: list[RunSpec] = []
    for tree, plan in plans.items():
        pilots = _pilots(recorded[tree]["nominal"])
        paths = {condition: tuple(record.path) for condition, record in pilots.items()}
        graph = load_tree(tree)
        plan["faulted"] = fault_specs(
            tree, graph, pilots, runs=config.runs, seed=config.seed, kinds=config.kinds
        )
        plan["held_out"] = held_out_specs(tree, paths, users=config.held_out, seed=config.seed)
        second += plan["faulted"] + plan["held_out"]
    progress(f"recording {len(second)} faulted executions and held-out demonstrations")
    done = iter(run_many(second, workers=config.workers, backend=backend, progress=progress))
    for tree, plan in plans.items():
        for purpose in ("faulted", "held_out"):
            recorded[tree][purpose] = [next(done) for _ in plan[purpose]]
    return recorded


def _pilots(nominal: Sequence[Record]) -> dict[str, Record]:
    """The first finished nominal run of each condition."""
    pilots: dict[str, Record] = {}
    for record in nominal:
        if not record.error and record.spec.condition not in pilots:
            pilots[record.spec.condition] = record
    return pilots


def measure(
    config: EvaluationConfig, recorded: dict[str, dict[str, list[Record]]]
) -> dict[str, dict[str, dict[str, list[dict[str, Any]]]]]:
    """Per detector key, per purpose, the outcomes of every run (of every tree);
    faulted outcomes are grouped by kind."""
    chosen = detectors(config)
    out: dict[str, dict[str, Any]] = {
        d.key: {"nominal": [], "held_out": [], "faulted": {}} for d in chosen
    }
    for tree, runs in recorded.items():
        graph = load_tree(tree)
        variants = {DEFAULT_VARIANT: {n: a.model for n, a in graph.actions.items()}}
        variants.update(
            refined_variants(graph, runs["calibration"], refinements=config.refinements)
        )
        for variant, models in variants.items():
            wanted = [d for d in chosen if d.variant == variant]
            eps = {rule: thresholds_of(models, rule) for rule in {d.rule for d in wanted}}
            for purpose in ("nominal", "held_out", "faulted"):
                for record in runs[purpose]:
                    _measure_run(record, models, eps, wanted, out, purpose)
    return out


def _measure_run(
    record: Record,
    models: dict[str, Any],
    eps: dict[str, dict[str, np.ndarray]],
    wanted: Sequence[Detector],
    out: dict[str, dict[str, Any]],
    purpose: str,
) -> None:
    if record.ticks == 0:
        return
    args = (record.actions, record.steps, record.states, models)
    mahalanobis = scores(*args)
    raw = raw_deviation(*args) if any(d.rule == BASELINE for d in wanted) else None
    for detector in wanted:
        score = mahalanobis
        if detector.rule == BASELINE:
            assert raw is not None  # computed above whenever the baseline is wanted
            score = raw
        row = outcome(record, score, eps[detector.rule], detector.consecutive)
        row.update(tree=record.spec.tree, condition=record.spec.condition, seed=record.spec.seed)
        if record.error:
            row["error"] = record.error
        if purpose == "faulted":
            fault = record.spec.fault
            assert fault is not None  # a faulted run has its fault
            row["kind"], row["magnitude"] = fault.kind, fault.magnitude
            out[detector.key]["faulted"].setdefault(fault.kind, []).append(row)
        else:
            out[detector.key][purpose].append(row)


def tables(
    config: EvaluationConfig, outcomes: dict[str, dict[str, Any]]
) -> dict[str, dict[str, Any]]:
    """Per detector: nominal and held-out false alarms, and per fault kind the summary
    over all its runs, per magnitude, and above the smallest magnitude."""
    out: dict[str, dict[str, Any]] = {}
    for key, rows in outcomes.items():
        faults = {}
        for kind, runs in rows["faulted"].items():
            magnitudes = sorted({r["magnitude"] for r in runs})
            faults[kind] = {
                "all": summarise(runs),
                "levels": {
                    str(m): summarise(r for r in runs if r["magnitude"] == m) for m in magnitudes
                },
                "above_smallest": summarise(r for r in runs if r["magnitude"] != magnitudes[0]),
            }
        above = [r for kind in rows["faulted"].values() for r in kind]
        smallest = {k: min(r["magnitude"] for r in v) for k, v in rows["faulted"].items()}
        out[key] = {
            "nominal": summarise(rows["nominal"]),
            "held_out": summarise(rows["held_out"]),
            "faults": faults,
            "faults_above_smallest": summarise(
                r for r in above if r["magnitude"] != smallest[r["kind"]]
            ),
            "auc": auc_table(rows["nominal"], rows["faulted"]),
        }
    return out


def run_evaluation(
    config: EvaluationConfig,
    *,
    out: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
    backend: Backend | None = None,
) -> dict[str, Any]:
    """Record the runs, measure every detector; with ``out``, write evaluation.json,
    report.md and the figures. Returns what evaluation.json holds.

    The runs are recorded on ``backend`` (one of :mod:`cip_bt.study.backends`, whose
    program must be :func:`~cip_bt.evaluation.runs.run`); processes of this machine by
    default. The backend changes no figure.
    """
    say = progress or (lambda text: None)
    started = time.perf_counter()
    recorded = record_runs(config, progress=say, backend=backend)
    recorded_s = time.perf_counter() - started
    say("measuring the detectors on the recorded runs")
    outcomes = measure(config, recorded)
    result = {
        "config": config.to_dict(),
        "default_detector": DEFAULT_DETECTOR.key,
        "two_trials": TWO_TRIALS,
        "runs": _counts(recorded),
        "detectors": tables(config, outcomes),
        "runs_of_default": _default_rows(outcomes),
        "seconds": {"recording": recorded_s, "total": time.perf_counter() - started},
    }
    if out is not None:
        from cip_bt.evaluation.report import write_outputs

        write_outputs(result, outcomes, Path(out))
    return result


def _counts(recorded: dict[str, dict[str, list[Record]]]) -> dict[str, Any]:
    counts: dict[str, Any] = {}
    for tree, runs in recorded.items():
        counts[tree] = {purpose: len(records) for purpose, records in runs.items()}
        counts[tree]["simulation_errors"] = sum(
            bool(r.error) for records in runs.values() for r in records
        )
        counts[tree]["paths"] = {c: r.path for c, r in _pilots(runs["nominal"]).items()}
    return counts


def _default_rows(outcomes: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Every run's outcome under the default detector (without the peaks' detail)."""
    rows = outcomes[DEFAULT_DETECTOR.key]
    return {
        "nominal": rows["nominal"],
        "held_out": rows["held_out"],
        "faulted": [r for kind in rows["faulted"].values() for r in kind],
    }
