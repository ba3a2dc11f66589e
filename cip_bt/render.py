"""Pictures of task graphs and behaviour trees with graphviz.

Both functions write ``<path>.dot`` always and ``<path>.svg`` and ``<path>.png`` when
the graphviz ``dot`` binary is installed; without it they say so in a warning and
return only the .dot file. :func:`render_tree` draws a task graph's compiled tree
without any robot: the behaviours are built around :class:`DrawingOnly`, a stand-in
that refuses to be measured or commanded.
"""

from __future__ import annotations

import shutil
import subprocess
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import graphviz
import numpy as np
import py_trees

from cip_bt.graph import TaskGraph
from cip_bt.state import BASE_LAYOUT, StateLayout
from cip_bt.text import printable

if TYPE_CHECKING:
    from cip_bt.task_tree import TaskTree

FORMATS = ("svg", "png")
"""The picture formats written next to the .dot source."""

_NODE_STYLE = {
    "start": {"shape": "circle", "style": "filled", "fillcolor": "palegreen", "width": "0.5"},
    "end": {"shape": "doublecircle", "style": "filled", "fillcolor": "lightcoral", "width": "0.4"},
    "decision": {"shape": "diamond", "style": "filled", "fillcolor": "gold"},
    "merge": {"shape": "circle", "style": "filled", "fillcolor": "lightskyblue"},
}


def have_dot() -> bool:
    """Whether the graphviz ``dot`` binary is on the PATH."""
    return shutil.which("dot") is not None


def task_graph_source(graph: TaskGraph, *, svg_ids: bool = False) -> graphviz.Digraph:
    """The graphviz description of a task graph (Fig. 3h style).

    Start, end, decision states and merge nodes are drawn as distinct shapes; decision
    states are labelled with their modalities and split step, merge nodes with their
    split step, actions with name and duration. A merge node is one node with several
    incoming edges. A back edge is dashed, labelled with its retry limit, and leaves the
    left-to-right ranking alone (``constraint=false``), so a loop reads as going back.

    With ``svg_ids`` every node's SVG element gets the id ``node-<id>`` and every
    action's edge ``action-<name>`` (so a page can mark them), with classes ``node`` or
    ``action`` and the node's kind; the pictures look the same.
    """
    title = dot_text(graph.name)
    dot = graphviz.Digraph(
        name=title,
        graph_attr={
            "rankdir": "LR",
            "label": f"{title} (revision {graph.revision})",
            "labelloc": "t",
            "fontname": "Helvetica",
        },
    )
    dot.attr("node", fontname="Helvetica", fontsize="11")
    dot.attr("edge", fontname="Helvetica", fontsize="10")
    for node in graph.nodes.values():
        if node.kind == "decision":
            modalities = "+".join(node.modalities)
            label = f"{node.id}\n{modalities}\n{node.split_action} @ {node.split_step}"
        elif node.kind == "merge":
            label = f"{node.id}\n{node.split_action} @ {node.split_step}"
        else:
            label = node.id
        ids = {"id": f"node-{node.id}", "class": f"node {node.kind}"} if svg_ids else {}
        dot.node(node.id, label=label, **_NODE_STYLE[node.kind], **ids)
    for action in graph.actions.values():
        label = f"{action.name}\n{action.duration:.2f} s ({action.n_steps} steps)"
        ids = {"id": f"action-{action.name}", "class": "action"} if svg_ids else {}
        if action.back_edge:
            label += f"\nback, <= {action.retries} retries"
            dot.edge(action.source, action.target, label=label, style="dashed",
                     constraint="false", **ids)
        else:
            dot.edge(action.source, action.target, label=label, **ids)
    return dot


def dot_text(text: str) -> str:
    """``text`` as DOT shows it verbatim: control characters as their escapes
    (:func:`~cip_bt.text.printable`), backslashes doubled (DOT reads ``\\N``, ``\\l``
    and a backslash before the closing quote as its own)."""
    return printable(text).replace("\\", "\\\\")


def render_task_graph(graph: TaskGraph, path: str | Path) -> list[Path]:
    """Draw ``graph`` to ``<path>.dot`` (and .svg, .png); return the files written."""
    return _write(task_graph_source(graph).source, Path(path))


class DrawingOnly:
    """A robot stand-in for trees that are only drawn: every call raises RuntimeError.

    Args:
        layout: the state layout it stands in for (the drawn graph's).
    """

    def __init__(self, layout: StateLayout = BASE_LAYOUT) -> None:
        self.layout = layout

    def measure(self) -> np.ndarray:
        """Refuse: a tree built for a picture measures nothing."""
        raise RuntimeError("this tree was compiled only to be drawn; it has no robot")

    def command(self, target: np.ndarray) -> None:
        """Refuse: a tree built for a picture commands nothing."""
        raise RuntimeError("this tree was compiled only to be drawn; it has no robot")

    def hold(self) -> None:
        """Refuse: a tree built for a picture holds nothing."""
        raise RuntimeError("this tree was compiled only to be drawn; it has no robot")


def drawing_tree(graph: TaskGraph) -> TaskTree:
    """The :class:`~cip_bt.task_tree.TaskTree` of ``graph`` as ``cip-bt run`` ticks it, with
    :class:`DrawingOnly` for its robot: the same nodes, for pictures only."""
    from cip_bt.task_tree import TaskTree

    return TaskTree(graph, DrawingOnly(graph.layout), name=dot_text(graph.name))


def render_tree(
    tree: TaskGraph | py_trees.behaviour.Behaviour | py_trees.trees.BehaviourTree,
    path: str | Path,
) -> list[Path]:
    """Draw a behaviour tree through ``py_trees.display``; return the files written.

    Args:
        tree: a task graph (its compiled tree is drawn, see :func:`drawing_tree`), a root
            behaviour (for example a :class:`~cip_bt.task_tree.TaskTree` or the result of
            :func:`~cip_bt.compiler.compile_tree`) or a BehaviourTree.
        path: the output path without suffix.
    """
    if isinstance(tree, TaskGraph):
        with drawing_tree(tree) as task:  # closed after: its namespace is released
            return render_tree(task, path)
    root = tree.root if isinstance(tree, py_trees.trees.BehaviourTree) else tree
    source = py_trees.display.dot_tree(root).to_string()
    # py_trees marks memory composites with a unicode glyph most dot fonts lack.
    for key in ("memory", "synchronised"):
        source = source.replace(
            py_trees.display.unicode_symbols[key], py_trees.display.ascii_symbols[key]
        )
    return _write(source, Path(path))


def _write(source: str, path: Path) -> list[Path]:
    if path.suffix in (".dot", ".svg", ".png"):
        path = path.with_suffix("")
    path.parent.mkdir(parents=True, exist_ok=True)
    dot_file = path.parent / f"{path.name}.dot"
    dot_file.write_text(source, encoding="utf-8")
    written = [dot_file]
    if not have_dot():
        warnings.warn(
            f"graphviz 'dot' binary not found: wrote {dot_file} only "
            "(install graphviz for .svg and .png)",
            stacklevel=3,
        )
        return written
    for fmt in FORMATS:
        out = path.parent / f"{path.name}.{fmt}"
        result = subprocess.run(
            ["dot", f"-T{fmt}", str(dot_file), "-o", str(out)],
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode != 0:
            raise RuntimeError(f"dot failed to draw {out}: {result.stderr.strip()}")
        written.append(out)
    return written
