"""The argument parser of ``cip-bt``: each group of subcommands adds its own."""

from __future__ import annotations

import argparse

from cip_bt.cli import conveyor, dataset, evaluate, export, inbox, policy, study, tasks


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cip-bt`` (``--help`` on every subcommand)."""
    from cip_bt import __version__

    parser = argparse.ArgumentParser(
        prog="cip-bt",
        description="Teach robots conditional tasks by demonstration (collaborative "
        "incremental programming), as py_trees behaviour trees.",
    )
    parser.add_argument("--version", action="version", version=f"cip-bt {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    tasks.add_parsers(sub)  # demo, teach, run, render, trees
    study.add_parsers(sub)
    dataset.add_parsers(sub)
    export.add_parsers(sub)
    evaluate.add_parsers(sub)
    inbox.add_parsers(sub)
    policy.add_parsers(sub)
    conveyor.add_parsers(sub)
    return parser
