"""``cip-bt export``: the compiled tree as BehaviorTree.CPP v4 XML."""

from __future__ import annotations

import argparse

from cip_bt.cli.common import EXIT_OK, graph_help, load


def cmd_export(args: argparse.Namespace) -> int:
    """``cip-bt export``: write the XML and print where."""
    from cip_bt.btcpp import write_xml

    graph = load(args.graph)
    print(write_xml(graph, args.btcpp))
    return EXIT_OK


def add_parsers(sub) -> None:
    """Add ``export`` to the subcommands."""
    export = sub.add_parser(
        "export", help="write the behaviour tree as BehaviorTree.CPP v4 XML",
        description="Write the compiled tree as BehaviorTree.CPP v4 XML (for BT.CPP and "
        "Groot2); run it with cip_bt.btcpp.register.",
    )
    export.add_argument("graph", help=graph_help())
    export.add_argument("--btcpp", required=True, metavar="FILE.xml", help="the XML file")
    export.set_defaults(func=cmd_export)
