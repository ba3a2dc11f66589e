"""``cip-bt study``: the simulated user study of Sect. 6, its variants and its sweeps.

``cip-bt study`` runs the study (its settings: users, executions, seed, workers, the
protocol, the threshold floor, SBP's exclusion of visited solutions, the methods and
tasks) and writes its outputs; ``--sweep NAME`` runs one of the sweeps instead;
``--report DIR`` writes DIR/report.md again from the results, variants, sweeps and check
there (and each variant's report and each sweep's table and figure);
``--check DIR`` reruns a seeded sample of DIR's programs and says, program by program,
whether they agree with results.json (exit code 1 if any does not).
``--backend ray [--address ADDR]`` runs the jobs on a Ray cluster instead of local worker
processes; the results are the same.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from cip_bt.cli.common import EXIT_OK, add_backend_options, backend_of
from cip_bt.errors import CliError

EXIT_DIFFERS = 1
"""``cip-bt study --check``: a rerun program did not agree with the shipped results."""
SWEEP_NAMES = (
    "uip-press",
    "uip-belief",
    "sbp-timeout",
    "sbp-floor",
    "sbp-spacing",
    "turn",
    "cip-e",
    "cip-alpha",
)
"""The sweeps ``cip-bt study --sweep`` runs (cip_bt.study.sweeps.SWEEPS; named here so that
the parser does not load the simulation)."""


def cmd_study(args: argparse.Namespace) -> int:
    """``cip-bt study``: run the study or a sweep, or write a report again."""
    from cip_bt.progress import ProgressLines
    from cip_bt.study import run_study, run_sweep
    from cip_bt.study.outputs import rewrite_all
    from cip_bt.study.runner import campaign_summary

    if args.report is not None:
        if not (Path(args.report) / "results.json").exists():
            raise CliError(f"{args.report}: no results.json to write a report from")
        written = rewrite_all(Path(args.report))
        print(f"== wrote {written[-1]} and {len(written) - 1} more")
        return EXIT_OK
    if args.check is not None:
        return _check(args)
    config = _config(args)
    if args.cip_inbox:
        return _cip_inbox(args, config, ProgressLines(print))
    backend = backend_of(args, workers=config.workers)
    started = time.perf_counter()
    progress = ProgressLines(print)
    if args.sweep is not None:
        out = Path(args.out or f"out/sweeps/{args.sweep}")
        try:
            run_sweep(args.sweep, base=config, out=out, progress=progress, backend=backend)
        except ValueError as exc:
            raise CliError(str(exc)) from None
        print((out / "sweep.md").read_text(), end="")
        print(f"== {campaign_summary(json.loads((out / 'campaign.json').read_text()))}")
    else:
        out = Path(args.out or "out/study")
        result = run_study(config, out=out, progress=progress, backend=backend)
        print(result.table())
        print(f"== {result.campaign.summary()}")
    print(f"== {time.perf_counter() - started:.0f} s; results in {out}")
    return EXIT_OK


def _check(args: argparse.Namespace) -> int:
    """``--check DIR``: rerun a sample of DIR's programs, compare, write check.json."""
    from cip_bt.progress import ProgressLines
    from cip_bt.study.check import CHECK_PER_METHOD, check_lines, run_check

    folder = Path(args.check)
    if not (folder / "results.json").exists():
        raise CliError(f"{args.check}: no results.json to check")
    per_method = args.sample if args.sample is not None else CHECK_PER_METHOD
    if per_method < 1:
        raise CliError(f"--sample must be at least 1, got {per_method}")
    backend = backend_of(args, workers=args.workers)
    started = time.perf_counter()
    record = run_check(
        folder, per_method=per_method, backend=backend, progress=ProgressLines(print)
    )
    record["wall_time_s"] = time.perf_counter() - started
    out = Path(args.out or "out/check")
    out.mkdir(parents=True, exist_ok=True)
    (out / "check.json").write_text(json.dumps(record, indent=2) + "\n")
    print("\n".join(check_lines(record)))
    print(f"== {record['wall_time_s']:.0f} s; the check in {out / 'check.json'}")
    return EXIT_OK if all(row["agrees"] for row in record["programs"]) else EXIT_DIFFERS


def _cip_inbox(args: argparse.Namespace, config, progress) -> int:
    """``cip-bt study --cip-inbox``: live CIP against CIP with an inbox, user by user."""
    from cip_bt.study.inbox_variant import run_inbox_comparison, run_inbox_program

    if args.sweep is not None:
        raise CliError("--cip-inbox runs its own comparison: give no --sweep")
    out = Path(args.out or "out/study-inbox")
    backend = backend_of(args, workers=config.workers, program=run_inbox_program)
    comparison = run_inbox_comparison(config, backend=backend, progress=progress, out=out)
    print(comparison.table())
    print(f"== {comparison.seconds:.0f} s; results in {out / 'inbox_variant.json'}")
    return EXIT_OK


def _config(args: argparse.Namespace):
    """The StudyConfig of the arguments (a sweep's users and executions by default)."""
    from cip_bt.study import StudyConfig
    from cip_bt.study.sweeps import SWEEP_EXECUTIONS, SWEEP_USERS

    sweep = args.sweep is not None
    default_users, default_executions = (SWEEP_USERS, SWEEP_EXECUTIONS) if sweep else (21, 5)
    settings = {
        "users": args.users if args.users is not None else default_users,
        "executions": args.executions if args.executions is not None else default_executions,
        "seed": args.seed,
        "workers": args.workers,
        "protocol": args.protocol,
        "threshold_floor": args.floors == "on",
        "exclude_visited": args.exclude_visited,
    }
    if args.methods:
        settings["methods"] = tuple(_names(args.methods))
    if args.tasks:
        settings["tasks"] = tuple(_names(args.tasks))
    try:
        return StudyConfig(**settings)
    except (TypeError, ValueError) as exc:
        raise CliError(str(exc)) from None


def _names(text: str) -> list[str]:
    return [name.strip() for name in text.split(",") if name.strip()]


def add_parsers(sub) -> None:
    """Add ``study`` to the subcommands."""
    study = sub.add_parser(
        "study",
        help="the simulated user study comparing CIP, SBP and UIP",
        description="Simulated users program both tasks with all three methods within one "
        "budget; each program is executed on both conditions of its task. --sweep runs one "
        "of the sweeps instead; --report writes a folder's report.md again.",
    )
    add = study.add_argument
    add("--users", type=int, default=None, help="simulated users (default 21; sweeps 10)")
    add(
        "--executions",
        type=int,
        default=None,
        help="executions per condition and program (default 5; sweeps 3)",
    )
    add("--seed", type=int, default=0, help="seed of the study (default 0)")
    add("--workers", type=int, default=None, help="worker processes (default: one per core)")
    add("--out", default=None, help="where results go (default out/study, out/sweeps/NAME)")
    add(
        "--protocol",
        choices=("equal", "paper"),
        default="equal",
        help="equal budgets for all methods (default), or the paper's strict protocols",
    )
    add(
        "--floors",
        choices=("on", "off"),
        default="on",
        help="off: thresholds of pure Eq. 3-4, without the chi-square floor",
    )
    add(
        "--exclude-visited",
        action="store_true",
        help="SBP's pool leaves solutions it already executed out of its entry-point search",
    )
    add("--methods", default=None, help="comma-separated methods (default CIP,SBP,UIP)")
    add(
        "--tasks",
        default=None,
        help="comma-separated tasks (default reorientation,contact-sorting)",
    )
    add("--sweep", choices=SWEEP_NAMES, default=None, help="run this sweep")
    add(
        "--cip-inbox",
        action="store_true",
        help="compare live CIP with CIP whose questions wait in an inbox, answered after "
        "each round (answers and demonstrations needed)",
    )
    add_backend_options(add)
    _add_folder_options(add)
    study.set_defaults(func=cmd_study)


def _add_folder_options(add) -> None:
    """The options that work on a study's folder: --report, --check, --sample."""
    add(
        "--report",
        default=None,
        metavar="DIR",
        help="write DIR/report.md again from its results, variants, sweeps and check, "
        "and the variants' reports and the sweeps' tables and figures",
    )
    add(
        "--check",
        default=None,
        metavar="DIR",
        help="rerun a seeded sample of DIR's programs and compare them with its "
        "results.json (exit code 1 if any differs); check.json goes to --out "
        "(default out/check)",
    )
    add(
        "--sample",
        type=int,
        default=None,
        help="with --check: programs of each method to rerun (default 2)",
    )
