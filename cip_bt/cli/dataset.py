"""``cip-bt dataset export`` and ``import``: recorded demonstrations in HDF5."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cip_bt.cli.common import EXIT_OK, FILL_HELP, fills, graph_help, load
from cip_bt.cli.existing import EXISTING, Output
from cip_bt.errors import CliError
from cip_bt.text import printable, printable_lines

IMPORT_EXISTING = tuple(c for c in EXISTING if c != "continue")
"""``dataset import --existing``: a new graph from a file cannot continue another."""


def cmd_dataset_export(args: argparse.Namespace) -> int:
    """``cip-bt dataset export``: a graph's trials, models and edit log to HDF5."""
    from cip_bt.dataset import export_dataset

    graph = load(args.graph)
    path = export_dataset(graph, args.file, scene=args.scene)
    trials = {a.name: len(a.model.trials) for a in graph.actions.values()}
    samples = sum(len(t) for a in graph.actions.values() for t in a.model.trials)
    print(
        f"wrote {path}: {sum(trials.values())} demos of {len(trials)} actions "
        f"({', '.join(f'{k} {v}' for k, v in trials.items())}), {samples} samples, "
        f"the models and {len(graph.edits)} edits"
    )
    return EXIT_OK


def cmd_dataset_import(args: argparse.Namespace) -> int:
    """``cip-bt dataset import``: a task graph from an HDF5 file, saved."""
    from cip_bt.dataset import read_dataset
    from cip_bt.teaching.cip import SESSION_COMPONENTS_PER_SECOND

    limits = _limits(args.limit)  # the arguments first, then what is in the folder
    output = Output(
        Path(args.out),
        graph=lambda out: out,
        existing=args.existing,
        choices=IMPORT_EXISTING,
        command="dataset import",
        say=lambda text: print(f"cip-bt dataset import: {text}", file=sys.stderr),
    )
    recording = read_dataset(
        args.file,
        fill=fills(args.fill),
        rate_hz=args.rate,
        allow_external=args.allow_external or args.external_root is not None,
        external_root=args.external_root,
        limits=limits,
    )
    print(
        printable(f"{recording.path}: {len(recording.demonstrations)} demos; observations mapped:")
    )
    for line in recording.mapping:
        print(printable(f"  {line}"))
    exact = recording.exact and not args.refit
    graph = recording.to_graph(
        refit=args.refit, seed=args.seed, components_per_second=SESSION_COMPONENTS_PER_SECOND
    )
    how = (
        "restored exactly from the stored models and trials" if exact
        else "encoded again: ActionModel.fit on each action's trials"
    )
    print(printable_lines(f"{how}; {graph.summary()}"))
    out = output.for_save()
    graph.save(out)
    print(f"saved to {out}")
    return EXIT_OK


def _limits(settings: list[str] | None):
    """``--limit NAME=N`` as DatasetLimits (a bad name or value is a CliError)."""
    from cip_bt.dataset import DEFAULT_LIMITS

    pairs = dict(item.partition("=")[::2] for item in settings or [])
    try:
        return DEFAULT_LIMITS.raised(pairs)
    except ValueError as exc:
        raise CliError(f"--limit: {exc}") from None


def add_parsers(sub) -> None:
    """Add ``dataset`` with its actions ``export`` and ``import`` to the subcommands."""
    dataset = sub.add_parser(
        "dataset", help="recorded demonstrations in HDF5 (robomimic's layout)",
        description="Export a task graph's trials, models and edit log to HDF5, or "
        "import a task graph from such a file (see cip_bt.dataset for the layout).",
    )
    actions = dataset.add_subparsers(dest="dataset_command", metavar="ACTION", required=True)
    export = actions.add_parser(
        "export", help="write every action's trials and the session log to FILE.h5",
        description="Write every trial of every action, the models and the edit log.",
    )
    export.add_argument("graph", help=graph_help())
    export.add_argument("file", help="the HDF5 file to write (replaced whole)")
    export.add_argument("--scene", default=None,
                        help="the scene it was taught in (default: the graph's name)")
    export.set_defaults(func=cmd_dataset_export)
    load_ = actions.add_parser(
        "import", help="a task graph from FILE.h5",
        description="Encode a task graph from a demonstration file and save it. A file "
        "written by export is restored exactly; --refit, or a file without models, "
        "encodes every action again from its trials. Prints which observation key "
        "became which state dimension.",
    )
    load_.add_argument("file", help="the HDF5 file")
    load_.add_argument("--out", required=True, help="the graph folder to write")
    load_.add_argument(
        "--existing", choices=IMPORT_EXISTING, default="refuse",
        help="when OUT holds a graph already: refuse (default), write a revision folder "
        "OUT.2 beside it, or replace it",
    )
    load_.add_argument("--refit", action="store_true",
                       help="encode every action again even when its model is stored")
    load_.add_argument("--fill", action="append", metavar="NAME=VALUE", help=FILL_HELP)
    load_.add_argument("--rate", type=float, default=None, metavar="HZ",
                       help="sample rate of a file that states none")
    load_.add_argument("--seed", type=int, default=0, help="seed of a fit (default 0)")
    load_.add_argument("--allow-external", action="store_true",
                       help="follow external links, external storage and virtual datasets "
                       "(refused otherwise), only to files in the file's own folder")
    load_.add_argument("--external-root", default=None, metavar="DIR",
                       help="with --allow-external: the folder they may lead into instead")
    load_.add_argument("--limit", action="append", metavar="NAME=N",
                       help="raise one of the reading limits (cip_bt.dataset.DatasetLimits), "
                       "e.g. --limit max_total_samples=10000000")
    load_.set_defaults(func=cmd_dataset_import)
