"""``cip-bt evaluate``: how good the anomaly detection is, on the shipped task graphs.

Nominal and faulted executions and held-out demonstrations of other users are
recorded; the detection table, the AUC per modality, the threshold rules side by side
and the learning curves go to DIR/report.md, DIR/evaluation.json and the figures.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cip_bt.cli.common import EXIT_OK, add_backend_options, backend_of
from cip_bt.errors import CliError


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``cip-bt evaluate``: record the runs, measure the detectors, write the report."""
    from cip_bt.evaluation import EvaluationConfig, run_evaluation
    from cip_bt.progress import ProgressLines

    settings: dict = {
        "runs": args.runs,
        "nominal": args.nominal,
        "held_out": args.held_out,
        "seed": args.seed,
        "workers": args.workers,
    }
    if args.tree:
        for tree in args.tree:
            _check_tree(tree)
        settings["trees"] = tuple(args.tree)
    try:
        config = EvaluationConfig(**settings)
    except (TypeError, ValueError) as exc:
        raise CliError(str(exc)) from None
    from cip_bt.evaluation.runs import run

    backend = backend_of(args, workers=config.workers, program=run)
    out = Path(args.out)
    started = time.perf_counter()
    try:
        run_evaluation(config, out=out, progress=ProgressLines(print), backend=backend)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    print((out / "report.md").read_text(), end="")
    print(f"== {time.perf_counter() - started:.0f} s; results in {out}")
    return EXIT_OK


def _check_tree(tree: str) -> None:
    from cip_bt.data import shipped_trees

    if Path(tree).is_dir() or tree in shipped_trees():
        return
    raise CliError(
        f"--tree {tree}: no graph folder there, and no shipped task graph of that name "
        f"(shipped: {', '.join(shipped_trees())})"
    )


def add_parsers(sub) -> None:
    """Add ``evaluate`` to the subcommands."""
    evaluate = sub.add_parser(
        "evaluate",
        help="how good the anomaly detection is: faults, false alarms, delays, ROC",
        description="Records nominal and faulted executions of task graphs (every shipped "
        "graph by default) and held-out demonstrations of other users, and compares the "
        "threshold rules and a fixed-threshold baseline on them.",
    )
    add = evaluate.add_argument
    add(
        "--tree",
        action="append",
        default=None,
        metavar="DIR",
        help="a graph folder or a shipped graph's name (repeatable; default: every shipped one)",
    )
    add("--runs", type=int, default=3, help="faulted runs per fault kind and magnitude (default 3)")
    add("--nominal", type=int, default=50, help="nominal executions per graph (default 50)")
    add(
        "--held-out",
        type=int,
        default=12,
        help="held-out demonstrations per graph, one per simulated user (default 12)",
    )
    add("--seed", type=int, default=0, help="seed of placements, onsets and users (default 0)")
    add("--workers", type=int, default=None, help="worker processes (default: one per core)")
    add_backend_options(add)
    add("--out", default="out/evaluation", help="where results go (default out/evaluation)")
    evaluate.set_defaults(func=cmd_evaluate)
