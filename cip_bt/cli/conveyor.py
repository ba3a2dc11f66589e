"""``cip-bt conveyor``: keep working while the question waits.

Teaches box sorting once, then runs unattended shifts on the running belt under hold and
under reject-and-continue, answers each shift's inbox later, and runs a new shift with
what it taught; prints the transcript and the figures and writes each policy's graph
(with its policies and inbox) and ``summary.json`` into ``--out``.
"""

from __future__ import annotations

import argparse

from cip_bt.cli.common import EXIT_OK
from cip_bt.errors import CliError


def cmd_conveyor(args: argparse.Namespace) -> int:
    """``cip-bt conveyor``: the experiment of :mod:`cip_bt.conveyor`."""
    from cip_bt.conveyor import run_conveyor

    if args.parts < 2:
        raise CliError(f"--parts must be at least 2, got {args.parts}")
    if not args.operator_s > 0:
        raise CliError(f"--operator-s must be positive, got {args.operator_s}")
    result = run_conveyor(seed=args.seed, parts=args.parts, operator_s=args.operator_s,
                          out=args.out)
    after = result.runs["reject"].after.counts
    print(f"== after the inbox: {after['lost']} parts lost under reject; "
          f"{result.seconds:.0f} s")
    return EXIT_OK


def add_parsers(sub) -> None:
    """Add ``conveyor``."""
    from cip_bt.conveyor import OPERATOR_S, PARTS

    conveyor = sub.add_parser(
        "conveyor", help="a running belt, unattended: policies at an anomaly, the inbox",
        description="Teach box sorting once; run unattended shifts on the running belt "
        "under hold and under reject-and-continue, the questions kept in an inbox; answer "
        "each inbox later; run a new shift with what it taught.",
    )
    conveyor.add_argument("--parts", type=int, default=PARTS,
                          help=f"parts a shift (default {PARTS})")
    conveyor.add_argument("--operator-s", type=float, default=OPERATOR_S, metavar="S",
                          help="under hold, how long until an operator comes to the stopped "
                          f"robot [s] (default {OPERATOR_S:g})")
    conveyor.add_argument("--seed", type=int, default=0, help="seed of the whole run (default 0)")
    conveyor.add_argument("--out", default="out/conveyor",
                          help="where results go (default out/conveyor)")
    conveyor.set_defaults(func=cmd_conveyor)
