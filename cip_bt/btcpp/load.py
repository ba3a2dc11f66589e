"""The py_trees tree of an exported BT.CPP XML: :func:`from_xml`.

py_trees 2.6 has an experimental BT.CPP XML parser (``py_trees.parsers``), but it
cannot load the exported XML: it knows only ``Sequence``, ``Selector``/``Fallback``,
``Parallel``, py_trees' own decorators, ``SubTree`` and ``PortsMixin`` leaves; it has no
``Switch`` and no ``AlwaysSuccess``, ignores BT.CPP's ``_skipIf``-style scripting, and a
leaf learns a subtree's port only through an attribute of its own, which the Python
BT.CPP bindings forbid. :func:`from_xml` reads the XML by its node types and ports and
builds the tree :func:`cip_bt.compiler.compile_tree` would, with the same behaviours,
so an XML rearranged in Groot2 runs in py_trees as well.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import py_trees

from cip_bt.behaviours import ActionSequence, DecisionSelector, TaskBoard
from cip_bt.btcpp.export import DECIDE, NO_BRANCH, TRACK, modality_label
from cip_bt.btcpp.xml_limits import MAX_XML_BEHAVIOURS, MAX_XML_DEPTH, check_xml
from cip_bt.compiler import compile_action
from cip_bt.errors import XmlError, XmlMismatch
from cip_bt.graph import TaskGraph
from cip_bt.robot import Robot

_CONTROLS = {
    "Sequence": (py_trees.composites.Sequence, True),
    "ReactiveSequence": (py_trees.composites.Sequence, False),
    "Fallback": (py_trees.composites.Selector, True),
    "ReactiveFallback": (py_trees.composites.Selector, False),
}
_LEAVES = {
    "AlwaysSuccess": py_trees.behaviours.Success,
    "AlwaysFailure": py_trees.behaviours.Failure,
}
_SWITCH = re.compile(r"^Switch([2-6])$")
SUPPORTED = (
    *_CONTROLS,
    *_LEAVES,
    "SubTree",
    f"{TRACK}.<action>",
    f"Switch2..Switch6 after {DECIDE}.<decision>",
)
"""The node types :func:`from_xml` reads."""


def decision_selector(
    graph: TaskGraph,
    decision: str,
    robot: Robot,
    board: TaskBoard,
    *,
    labels: Sequence[str],
    children: Sequence[py_trees.behaviour.Behaviour],
) -> DecisionSelector:
    """The ``DecisionSelector`` of a decision state, as ``compile_tree`` builds it.

    ``labels`` name the outgoing actions in the order of ``children``.
    """
    leaving = [graph.action(label) for label in labels]
    return DecisionSelector(
        decision,
        modality=modality_label(graph.nodes[decision]),
        robot=robot,
        references=[a.model.mean[0] for a in leaving],
        labels=list(labels),
        scale=np.max([a.model.noise_floor for a in leaving], axis=0),
        board=board,
        children=list(children),
    )


def from_xml(
    text: str,
    graph: TaskGraph,
    robot: Robot,
    *,
    board: TaskBoard | None = None,
    namespace: str | None = None,
    monitoring: bool = True,
    max_depth: int = MAX_XML_DEPTH,
    max_behaviours: int = MAX_XML_BEHAVIOURS,
) -> py_trees.behaviour.Behaviour:
    """Build the py_trees tree of a BT.CPP v4 XML written by :func:`~cip_bt.btcpp.export.to_xml`.

    The XML may be rearranged: branches reordered, nodes renamed, the task put under
    the standard control nodes listed in :data:`SUPPORTED`, other ``<BehaviorTree>``
    definitions used as subtrees (without ports). Its actions and decision states must
    be the graph's: each decision lists exactly the graph's branches and modality.

    Args:
        text: the XML text.
        graph: the task graph whose models the actions and decisions use.
        robot: what the behaviours command and measure.
        board: where the records go (as for ``compile_tree``); a new one by default.
        namespace: its namespace, ``/cip_bt/<graph name>`` by default.
        monitoring: False runs every action without anomaly detection.
        max_depth: the deepest nesting the XML may expand to, subtrees included
            (:data:`~cip_bt.btcpp.xml_limits.MAX_XML_DEPTH`).
        max_behaviours: the most behaviours the XML may expand to, each use of a
            subtree counted whole (:data:`~cip_bt.btcpp.xml_limits.MAX_XML_BEHAVIOURS`).

    Returns:
        The root behaviour; the records are on ``board`` (reset it between runs).

    Raises:
        TypeError: ``text`` is not a string or ``graph`` not a TaskGraph.
        XmlError: the XML is malformed, not BT.CPP v4, too large or too deep (checked
            before anything is built), or uses a node type that is not supported.
        XmlMismatch: the XML disagrees with the graph; the message names the element.
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be XML text (str), got {type(text).__name__}")
    if not isinstance(graph, TaskGraph):
        raise TypeError(f"graph must be a TaskGraph, got {type(graph).__name__}")
    graph.validate()
    root, trees, main = check_xml(text, max_depth=max_depth, max_behaviours=max_behaviours)
    board = board or TaskBoard(namespace or f"/cip_bt/{graph.name}")
    builder = _Builder(graph, robot, board, trees, monitoring=bool(monitoring))
    return builder.tree(main, path="")


class _Builder:
    def __init__(self, graph, robot, board, trees, *, monitoring: bool) -> None:
        self.graph = graph
        self.robot = robot
        self.board = board
        self.trees = trees
        self.monitoring = monitoring
        self.open: list[str] = []

    def tree(self, tree: str, *, path: str) -> py_trees.behaviour.Behaviour:
        here = f"{path}/BehaviorTree[{tree}]"
        if tree in self.open:
            raise XmlError(f"{here}: the subtree includes itself")
        children = list(self.trees[tree])
        if len(children) != 1:
            raise XmlError(f"{here}: needs exactly one child, has {len(children)}")
        self.open.append(tree)
        try:
            return self.build(children[0], path=here)
        finally:
            self.open.pop()

    def build(self, element: ET.Element, *, path: str) -> py_trees.behaviour.Behaviour:
        tag = element.tag
        name = element.get("name", tag)
        here = f"{path}/{tag}[{name}]"
        if tag in _CONTROLS:
            children = list(element)
            if tag == "Sequence" and children and _decided(children[0]) is not None:
                return self.decision(children, path=here)
            built = [self.build(c, path=here) for c in children]
            if tag == "Sequence" and children and _tracked(children[0]) is not None:
                return ActionSequence(name, children=built)  # what compile_tree builds
            composite, memory = _CONTROLS[tag]
            return composite(name, memory=memory, children=built)
        if tag in _LEAVES:
            return _LEAVES[tag](name=name)
        if tag == "SubTree":
            return self.subtree(element, path=here)
        if _tracked(element) is not None:
            return self.action(element, path=here)
        raise XmlError(
            f"{here}: node type {tag!r} is not supported here; from_xml reads "
            f"{', '.join(SUPPORTED)}"
        )

    def action(self, element: ET.Element, *, path: str) -> py_trees.behaviour.Behaviour:
        action = self.graph.actions.get(_tracked(element) or "")
        if action is None:
            raise XmlMismatch(
                f"{path}: action {_tracked(element)!r} is not in the task graph "
                f"{sorted(self.graph.actions)}"
            )
        return compile_action(
            action,
            self.robot,
            board=self.board,
            alpha=self.graph.alpha,
            consecutive=self.graph.consecutive,
            monitoring=self.monitoring,
        )

    def subtree(self, element: ET.Element, *, path: str) -> py_trees.behaviour.Behaviour:
        subtree = element.get("ID")
        if _decided(element) is not None:
            raise XmlError(f"{path}: {subtree} must open a Sequence, followed by its Switch")
        if subtree is None or subtree not in self.trees:
            raise XmlError(f"{path}: no <BehaviorTree ID={subtree!r}> in the XML")
        ports = sorted(set(element.attrib) - {"ID", "name"})
        if ports:
            raise XmlError(f"{path}: ports of subtree {subtree!r} are not supported: {ports}")
        return self.tree(subtree, path=path)

    def decision(self, children: list[ET.Element], *, path: str) -> DecisionSelector:
        if len(children) != 2:
            raise XmlError(f"{path}: a decision is {DECIDE} and its Switch, nothing else")
        decide, branches = children
        here = f"{path}/SubTree[{decide.get('name', decide.get('ID'))}]"
        decision = _decided(decide) or ""
        node = self.graph.nodes.get(decision)
        if node is None or node.kind != "decision":
            raise XmlMismatch(
                f"{here}: {decision!r} is not a decision state of the task graph "
                f"{[d.id for d in self.graph.decisions]}"
            )
        modality = _attribute(decide, "modality", here)
        if modality != modality_label(node):
            raise XmlMismatch(
                f"{here}: modality {modality!r}, but {decision} decides on {modality_label(node)!r}"
            )
        expected = [a.name for a in self.graph.outgoing(decision)]
        if len(expected) == 1 and not _SWITCH.match(branches.tag):
            cases = [(expected[0], branches)]
        else:
            variable = _attribute(decide, "chosen", here)
            cases = _cases(branches, variable, path=path)
        labels = [label for label, _ in cases]
        if sorted(labels) != sorted(expected):
            raise XmlMismatch(
                f"{path}: {decision} switches on {labels}; its branches in the task graph "
                f"are {expected}"
            )
        return decision_selector(
            self.graph,
            decision,
            self.robot,
            self.board,
            labels=labels,
            children=[self.build(element, path=path) for _, element in cases],
        )


def _cases(switch: ET.Element, variable: str, *, path: str) -> list[tuple[str, ET.Element]]:
    """The (case, branch) pairs of a switch, through switches nested in its default."""
    here = f"{path}/{switch.tag}[{switch.get('name', switch.tag)}]"
    match = _SWITCH.match(switch.tag)
    if match is None:
        raise XmlError(f"{here}: expected Switch2..Switch6 after {DECIDE}")
    if switch.get("variable") != variable:
        raise XmlError(
            f"{here}: switches on {switch.get('variable')!r}, but the decision writes {variable!r}"
        )
    n = int(match.group(1))
    children = list(switch)
    if len(children) != n + 1:
        raise XmlError(f"{here}: needs {n + 1} children ({n} cases and a default)")
    cases = [(_attribute(switch, f"case_{i}", here), children[i - 1]) for i in range(1, n + 1)]
    default = children[n]
    if default.tag == NO_BRANCH:
        return cases
    return cases + _cases(default, variable, path=here)


def _tracked(element: ET.Element) -> str | None:
    """The action a ``CipTrack.<action>`` element tracks; None for any other element."""
    prefix = f"{TRACK}."
    return element.tag[len(prefix) :] if element.tag.startswith(prefix) else None


def _decided(element: ET.Element) -> str | None:
    """The decision state of a ``<SubTree ID="CipDecide.<decision>">``; None otherwise."""
    prefix = f"{DECIDE}."
    subtree = element.get("ID") or ""
    if element.tag != "SubTree" or not subtree.startswith(prefix):
        return None
    return subtree[len(prefix) :]


def _attribute(element: ET.Element, name: str, path: str) -> str:
    value = element.get(name)
    if not value:
        raise XmlError(f"{path}: attribute {name!r} is missing")
    return value
