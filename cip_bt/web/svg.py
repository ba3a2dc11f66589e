"""SVG pictures for the page: the task graph and the behaviour tree, laid out by dot.

Each picture is laid out once per shape (the graph at each revision, the tree at each
recompile); the page then only changes classes on its elements. The task graph comes
from :func:`cip_bt.render.task_graph_source` with element ids (``node-<id>``,
``action-<name>``); the behaviour tree's nodes get the id ``bt-<uuid>`` of their
behaviour and the class of their status, one letter of :data:`STATUS_LETTERS` (INVALID,
``I``, at first), which the page updates from each tick's statuses.
"""

from __future__ import annotations

import html
import shutil
import subprocess

import py_trees

from cip_bt.graph import TaskGraph
from cip_bt.render import task_graph_source

_SHAPES: tuple[tuple[type, str, str], ...] = (
    (py_trees.composites.Sequence, "box", "-> "),
    (py_trees.composites.Selector, "octagon", "? "),
    (py_trees.composites.Parallel, "parallelogram", "|| "),
    (py_trees.decorators.Decorator, "ellipse", ""),
)

STATUS_LETTERS = {"RUNNING": "R", "SUCCESS": "S", "FAILURE": "F", "INVALID": "I"}
"""The statuses as sent to the page, one letter each."""


def graph_source(graph: TaskGraph) -> str:
    """The dot source of ``graph`` with element ids for the page."""
    return str(task_graph_source(graph, svg_ids=True).source)


def tree_nodes(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """Every behaviour of the tree under ``root`` (``root`` first), in py_trees' order."""
    return list(root.iterate())


def tree_source(root: py_trees.behaviour.Behaviour) -> str:
    """The dot source of the behaviour tree under ``root``, one element per behaviour."""
    lines = [
        "digraph bt {",
        '  graph [ordering=out, rankdir=TB, nodesep=0.15, ranksep=0.3];',
        '  node [fontname="Helvetica", fontsize=10, style=filled, fillcolor=white, '
        'height=0.3];',
    ]
    for node in tree_nodes(root):
        shape, prefix = next(
            ((s, p) for kind, s, p in _SHAPES if isinstance(node, kind)), ("box", "")
        )
        if not node.children and shape == "box":
            shape = "note"
        label = html.escape(prefix + node.name, quote=True).replace("\\", "\\\\")
        lines.append(
            f'  "{node.id.hex}" [id="bt-{node.id.hex}", class="bt I", '
            f'shape={shape}, label="{label}"];'
        )
        for child in node.children:
            lines.append(f'  "{node.id.hex}" -> "{child.id.hex}";')
    lines.append("}")
    return "\n".join(lines)


def statuses(root: py_trees.behaviour.Behaviour) -> dict[str, str]:
    """Each behaviour's status on the last tick, ``{uuid hex: letter}``."""
    return {node.id.hex: STATUS_LETTERS[node.status.name] for node in root.iterate()}


def to_svg(source: str, *, timeout: float = 20.0) -> str:
    """Lay out dot ``source`` as SVG text (from ``<svg`` on).

    Raises:
        RuntimeError: the ``dot`` binary is missing or failed.
    """
    if shutil.which("dot") is None:
        raise RuntimeError("graphviz 'dot' binary not found: install graphviz")
    result = subprocess.run(
        ["dot", "-Tsvg"], input=source.encode("utf-8"), capture_output=True,
        timeout=timeout, check=False,
    )
    if result.returncode != 0:
        raise RuntimeError(f"dot failed: {result.stderr.decode(errors='replace').strip()}")
    text = result.stdout.decode("utf-8")
    return text[text.index("<svg"):]
