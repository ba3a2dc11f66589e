"""``cip-bt study``: the simulated user study of Sect. 6."""

from __future__ import annotations

import argparse
import time

from cip_bt.cli.common import EXIT_OK


def cmd_study(args: argparse.Namespace) -> int:
    """``cip-bt study``: run the study, write its outputs, print the success rates."""
    from cip_bt.progress import ProgressLines
    from cip_bt.study import StudyConfig, run_study

    config = StudyConfig(
        users=args.users,
        executions=args.executions,
        seed=args.seed,
        workers=args.workers,
    )
    started = time.perf_counter()
    result = run_study(config, out=args.out, progress=ProgressLines(print))
    print(result.table())
    print(f"== {time.perf_counter() - started:.0f} s; results in {args.out}")
    return EXIT_OK


def add_parsers(sub) -> None:
    """Add ``study`` to the subcommands."""
    study = sub.add_parser(
        "study", help="the simulated user study comparing CIP, SBP and UIP",
        description="Simulated users program both tasks with all three methods; each "
        "program is executed on both conditions of its task.",
    )
    study.add_argument("--users", type=int, default=21, help="simulated users (default 21)")
    study.add_argument("--executions", type=int, default=5,
                       help="executions per condition and program (default 5)")
    study.add_argument("--seed", type=int, default=0, help="seed of the study (default 0)")
    study.add_argument("--workers", type=int, default=None,
                       help="worker processes (default: one per core)")
    study.add_argument("--out", default="out/study", help="where results go (default out/study)")
    study.set_defaults(func=cmd_study)
