"""Save and load task graphs as functions: :func:`save_graph` and :func:`load_graph`.

The same as ``graph.save(folder)`` and ``TaskGraph.load(folder)``. A saved graph is a
folder with ``graph.yaml`` and the arrays file it names, written in one atomic step;
:mod:`cip_bt.graph_folder` describes the layout, the locks and the checks, and
:mod:`cip_bt.graph_schema` the fields of ``graph.yaml``.
"""

from __future__ import annotations

from pathlib import Path

from cip_bt.errors import GraphFileError, GraphFileWarning
from cip_bt.graph import TaskGraph
from cip_bt.graph_folder import GRAPH_FILE, SCHEMA_VERSION, saved_files

__all__ = [
    "GRAPH_FILE",
    "SCHEMA_VERSION",
    "GraphFileError",
    "GraphFileWarning",
    "load_graph",
    "save_graph",
    "saved_files",
]


def save_graph(graph: TaskGraph, folder: str | Path) -> Path:
    """Write ``graph`` into ``folder`` (created if needed) in one atomic step.

    Returns:
        The folder.

    Raises:
        TypeError: ``graph`` is not a TaskGraph.
        GraphError: the graph is invalid or would not load back equal; nothing is written.
        OSError: the files cannot be written; the folder keeps the previous graph.
    """
    if not isinstance(graph, TaskGraph):
        raise TypeError(f"graph must be a TaskGraph, got {type(graph).__name__}")
    graph.save(folder)
    return Path(folder)


def load_graph(folder: str | Path) -> TaskGraph:
    """Read a graph written by :func:`save_graph` (schema 4, or schemas 1 to 3 of old folders).

    Raises:
        GraphFileError: anything that is not a graph this code would have saved; see
            :func:`cip_bt.graph_folder.read_graph`.
    """
    return TaskGraph.load(folder)
