"""The ``cip-bt`` command.

Subcommands::

    cip-bt demo    [--out DIR] [--seed N] [--gui]        the box-sorting experiment
                   [--scene box-sorting-3 | late-part]   ... or a demo beyond the paper
    cip-bt teach   --scene NAME [--gui] [--out DIR]      teach a task yourself
    cip-bt run     GRAPH --scene NAME --condition C      execute a saved task [--json]
    cip-bt render  GRAPH [--out DIR]                     pictures of a saved task
    cip-bt trees                                         the task graphs that ship
    cip-bt export  GRAPH --btcpp FILE.xml                the tree as BehaviorTree.CPP XML
    cip-bt study   [--users N] [--executions K] ...      the simulated user study
    cip-bt study   --sweep NAME [--users N] ...          one of the study's sweeps
    cip-bt dataset export GRAPH FILE.h5                  trials and log to HDF5
    cip-bt dataset import FILE.h5 --out DIR              a task graph from HDF5

GRAPH is a folder with ``graph.yaml`` and ``models.npz``, or, when no such folder
exists, the name of a shipped task graph (``cip-bt trees`` lists them). ``teach`` and
``run`` take ``--robot FILE``, a robot description in place of the bundled Panda.
``teach`` saves what was taught when the input ends, on Ctrl-C, SIGTERM or SIGHUP, and
says where; ``teach`` and ``dataset import`` never replace a graph already in their
output folder unasked (``--existing``, :mod:`~cip_bt.cli.existing`);
``teach --from-dataset FILE.h5`` takes its first demonstration from a recorded file.
``run --json`` prints one JSON object (see :func:`run_record`); when it fails it prints
``{"error": {"type": ..., "message": ...}}`` instead, with the same exit status as
without ``--json``. A graph taught in another scene than ``--scene`` gets a warning on
standard error.

Errors are reported as one line on standard error naming the file (and field) they are
about, with a non-zero exit status (``--debug`` shows the traceback instead). Names and
messages that come from files are printed with control characters escaped
(:func:`cip_bt.text.printable`), so a file cannot fake a line of output.

The package: :mod:`~cip_bt.cli.parser` builds the parser from the groups of
subcommands, each a module with its ``cmd_*`` functions and ``add_parsers``:
:mod:`~cip_bt.cli.tasks` (demo, teach, run, render, trees), :mod:`~cip_bt.cli.study`,
:mod:`~cip_bt.cli.dataset` and :mod:`~cip_bt.cli.export`; :mod:`~cip_bt.cli.common`
holds what they share, :mod:`~cip_bt.cli.existing` what teach and dataset import do
with a graph already at their output.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
from collections.abc import Sequence

from cip_bt.cli.common import EXIT_ERROR, EXIT_GOAL_NOT_REACHED, EXIT_OK, first_line
from cip_bt.cli.parser import build_parser
from cip_bt.cli.tasks import run_record
from cip_bt.text import printable

__all__ = ["EXIT_ERROR", "EXIT_GOAL_NOT_REACHED", "EXIT_OK", "build_parser", "main", "run_record"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``cip-bt``; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    said = io.StringIO()
    try:
        with contextlib.redirect_stderr(said):
            args = parser.parse_args(argv)
    except SystemExit as done:
        sys.stderr.write(said.getvalue())
        # a usage error (argparse exits 2) of a --json command still prints JSON
        if done.code == EXIT_ERROR and "--json" in argv:
            lines = said.getvalue().strip().splitlines() or ["invalid arguments"]
            _json_error("UsageError", lines[-1].split(": error: ", 1)[-1])
        raise
    sys.stderr.write(said.getvalue())
    # progress lines must show up at once when the output goes to a pipe or a log file
    if hasattr(sys.stdout, "reconfigure"):
        sys.stdout.reconfigure(line_buffering=True)
    as_json = bool(getattr(args, "json", False))
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("cip-bt: interrupted", file=sys.stderr)
        if as_json:
            _json_error("KeyboardInterrupt", "interrupted")
        return EXIT_ERROR
    except Exception as exc:  # every error is one line unless --debug
        if as_json:
            _json_error(type(exc).__name__, first_line(exc))
        if args.debug:
            raise
        print(f"cip-bt {args.command}: error: {printable(first_line(exc))}", file=sys.stderr)
        return EXIT_ERROR


def _json_error(kind: str, message: str) -> None:
    """What a ``--json`` command prints on standard output when it fails:
    ``{"error": {"type": ..., "message": ...}}``, one line (the exit status as always)."""
    print(json.dumps({"error": {"type": kind, "message": message}}))
