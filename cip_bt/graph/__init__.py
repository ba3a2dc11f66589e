"""The task graph (Sect. 4.3) and its files: one package, one module per concept.

* :mod:`~cip_bt.graph.task_graph`: :class:`TaskGraph`, what it can be asked and its
  edits committed as revisions, saved and loaded;
* :mod:`~cip_bt.graph.parts`: :class:`Node`, :class:`Action`, :class:`Edit` and
  :class:`GraphParts`, and their plain forms;
* :mod:`~cip_bt.graph.edits`: the edits as changes of the maps, Eq. 5
  (:func:`split_step`), and where a new action belongs (a new branch, or a state to
  merge into: :class:`MergeMatch`);
* :mod:`~cip_bt.graph.invariants`: what a valid graph is, checked by the constructor
  and every edit;
* :mod:`~cip_bt.graph.schema`: the fields of ``graph.yaml`` and their strict reading;
* :mod:`~cip_bt.graph.files`: the saved folder: the bytes of its two files, one atomic
  save, locks, loading;
* :mod:`~cip_bt.graph.codec`: the bytes of those files, and the parts they decode to;
* :mod:`~cip_bt.graph.archive`: the arrays file, written deterministically and read
  within limits;
* :mod:`~cip_bt.graph.limits`: how large a saved graph may be (:class:`GraphLimits`),
  and how to raise it.

Every name below is importable from here.
"""

from cip_bt.errors import GraphError, GraphFileError, GraphFileWarning
from cip_bt.graph.edits import END_SAMPLES, MERGE_THRESHOLD, MergeMatch, split_step
from cip_bt.graph.files import GRAPH_FILE, saved_files
from cip_bt.graph.invariants import (
    DEFAULT_PARAMETERS,
    DEFAULT_RETRIES,
    EDIT_KINDS,
    MAX_TASK_NAME_LENGTH,
    NODE_KINDS,
    ORIGINS,
)
from cip_bt.graph.limits import GraphLimits
from cip_bt.graph.parts import Action, Edit, GraphParts, Node
from cip_bt.graph.schema import SCHEMA_VERSION
from cip_bt.graph.task_graph import TaskGraph

__all__ = [
    "DEFAULT_PARAMETERS",
    "DEFAULT_RETRIES",
    "EDIT_KINDS",
    "END_SAMPLES",
    "GRAPH_FILE",
    "MAX_TASK_NAME_LENGTH",
    "MERGE_THRESHOLD",
    "NODE_KINDS",
    "ORIGINS",
    "SCHEMA_VERSION",
    "Action",
    "Edit",
    "GraphError",
    "GraphFileError",
    "GraphFileWarning",
    "GraphLimits",
    "GraphParts",
    "MergeMatch",
    "Node",
    "TaskGraph",
    "saved_files",
    "split_step",
]
