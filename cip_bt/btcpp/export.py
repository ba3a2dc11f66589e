"""A task graph's behaviour tree as BehaviorTree.CPP v4 XML, for BT.CPP and Groot2.

The XML has the shape of :func:`cip_bt.compiler.compile_tree`'s tree:

* an action becomes ``<Sequence name="s1A">`` holding ``<CipTrack.s1A name="track
  s1A"/>`` (the guarded tracker of that action) and the subtree of the node it reaches;
* a decision state becomes ``<Sequence name="ds1">`` holding
  ``<SubTree ID="CipDecide.ds1" name="decide ds1" modality="gripper"
  chosen="{ds1_chosen}"/>``, which writes the chosen action's name to the blackboard,
  and a BT.CPP ``Switch`` on that entry, which ticks exactly the chosen branch; its
  default child, ``CipNoBranch``, runs only if the choice matches no case (an XML
  edited apart from its task graph) and fails with the robot held;
* an end state becomes ``<AlwaysSuccess name="end after s1B"/>``;
* a merge node (several actions lead there) is where they go on as one: its subtree
  is written once for each way in, as the py_trees tree holds it.

Each action and each decision state is a node type of its own (``CipTrack.<action>``,
``CipDecide.<decision>``), which :func:`cip_bt.btcpp.register` registers for the
graph's actions and decision states only: an XML naming an action or a decision state
the graph does not have is refused by BehaviorTree.CPP itself when the factory builds
the tree ("Node not recognized"), before anything is ticked.

Why a subtree for a decision: the Python bindings register node types without ports,
and BT.CPP refuses attributes a node type does not declare, while a ``SubTree`` takes
the ports its ``<TreeNodesModel>`` entry declares and remaps them into its own
blackboard. So ``CipDecide.ds1`` is a one-leaf subtree whose leaf ``CipChoose.ds1``
reads ``modality`` from that blackboard and writes ``chosen`` there, which the
remapping carries to ``{ds1_chosen}``. The ``<TreeNodesModel>`` declares every node
type that is not built into BT.CPP, with every port, in the form BT.CPP's own
``writeTreeNodesModelXML`` writes, so Groot2 shows every node with its ports.

A decision state that decides on several modalities has them joined by "+" in its
``modality`` port ("gripper+pose"). Graphs with loops (back edges with a retry limit)
are refused: BT.CPP's ``RetryUntilSuccessful`` retries on any failure, an anomaly
included, while a loop of the task tries again only when its back edge comes round,
so a loop would need a control node of its own; run such a task in py_trees.

This module needs nothing but the standard library: exporting works without the
``btcpp`` extra.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from cip_bt.atomic import write_atomically
from cip_bt.graph import Action, GraphError, Node, TaskGraph

FORMAT = "4"
"""The ``BTCPP_format`` of the exported XML."""
TRACK = "CipTrack"
"""Prefix of an action's node type, ``CipTrack.<action>``: a stateful action that
tracks the action under its guard, one step per tick."""
DECIDE = "CipDecide"
"""Prefix of a decision state's subtree, ``CipDecide.<decision>``; ports ``modality``
and ``chosen``."""
CHOOSE = "CipChoose"
"""Prefix of the leaf inside ``CipDecide.<decision>``, ``CipChoose.<decision>``: a
synchronous action that measures and chooses (Eq. 6)."""
NO_BRANCH = "CipNoBranch"
"""Synchronous action, a switch's default: holds the robot and fails."""
MAX_CASES = 6
"""BT.CPP ships ``Switch2`` to ``Switch6``; a decision with more branches nests switches."""

_DECIDE_PORTS = [
    ("input_port", "modality", "the modality it compares: pose, wrench or gripper (several "
     "joined by +); it must be the task graph's"),
    ("output_port", "chosen", "the name of the chosen outgoing action"),
]
_NO_BRANCH = "the choice matched no case of the switch: holds the robot and fails"


def track_type(action: str) -> str:
    """The node type that tracks ``action``."""
    return f"{TRACK}.{action}"


def decide_id(decision: str) -> str:
    """The subtree ID of decision state ``decision``."""
    return f"{DECIDE}.{decision}"


def choose_type(decision: str) -> str:
    """The node type inside ``decide_id(decision)`` that measures and chooses."""
    return f"{CHOOSE}.{decision}"


def node_types(graph: TaskGraph) -> tuple[str, ...]:
    """The node types :func:`cip_bt.btcpp.register` registers for ``graph``."""
    return (
        *(track_type(a) for a in graph.actions),
        *(choose_type(d.id) for d in graph.decisions),
        NO_BRANCH,
    )


def chosen_key(decision: str) -> str:
    """The blackboard entry that holds what decision state ``decision`` chose."""
    return f"{decision}_chosen"


def modality_label(node: Node) -> str:
    """A decision state's ``modality`` port: its modalities joined by "+"."""
    return "+".join(node.modalities)


def tree_id(graph: TaskGraph) -> str:
    """The ID of the task's ``<BehaviorTree>``: the graph's name, unless that is taken."""
    taken = {decide_id(d.id) for d in graph.decisions} | set(node_types(graph))
    return graph.name if graph.name not in taken else f"{graph.name}_task"


def to_xml(graph: TaskGraph) -> str:
    """The compiled tree of ``graph`` as BehaviorTree.CPP v4 XML text.

    The main tree is named after the graph; the ``<TreeNodesModel>`` declares every
    node type that is not built into BT.CPP, with its ports, so Groot2 knows them all.

    Raises:
        TypeError: ``graph`` is not a :class:`~cip_bt.graph.TaskGraph`.
        GraphError: the graph is invalid, or has a loop (see the module documentation).
    """
    if not isinstance(graph, TaskGraph):
        raise TypeError(f"graph must be a TaskGraph, got {type(graph).__name__}")
    graph.validate()
    if graph.back_edges:
        loops = ", ".join(f"{a.name} -> {a.target} (retries {a.retries})" for a in graph.back_edges)
        raise GraphError(
            f"task graph {graph.name!r} has loops ({loops}); the BT.CPP export writes no "
            "loops, since RetryUntilSuccessful would also retry after an anomaly: run "
            "this task in py_trees (compile_tree or TaskTree)"
        )
    main = tree_id(graph)
    root = ET.Element("root", {"BTCPP_format": FORMAT, "main_tree_to_execute": main})
    root.append(
        ET.Comment(
            f" task graph {graph.name}, revision {graph.revision}; run it with "
            "cip_bt.btcpp.register(factory, graph, robot) "
        )
    )
    task = ET.SubElement(root, "BehaviorTree", {"ID": main})
    task.append(_node(graph, graph.start.id, after=""))
    for node in graph.decisions:
        definition = ET.SubElement(root, "BehaviorTree", {"ID": decide_id(node.id)})
        ET.SubElement(definition, choose_type(node.id), {"name": f"decide {node.id}"})
    root.append(_models(graph))
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_xml(graph: TaskGraph, path: str | Path) -> Path:
    """Write :func:`to_xml` of ``graph`` to ``path``, whole or not at all."""
    path = Path(path)
    text = to_xml(graph)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_atomically(path, text.encode("utf-8"))


def _node(graph: TaskGraph, node_id: str, *, after: str) -> ET.Element:
    node = graph.nodes[node_id]
    leaving = graph.outgoing(node_id)
    if node.kind == "end":
        return ET.Element("AlwaysSuccess", {"name": f"{node_id} after {after}"})
    if node.kind == "decision":
        sequence = ET.Element("Sequence", {"name": node_id})
        ET.SubElement(
            sequence,
            "SubTree",
            {
                "ID": decide_id(node_id),
                "name": f"decide {node_id}",
                "modality": modality_label(node),
                "chosen": "{" + chosen_key(node_id) + "}",
            },
        )
        branches = [(a.name, _action(graph, a)) for a in leaving]
        sequence.append(_switch(node_id, branches) if len(branches) > 1 else branches[0][1])
        return sequence
    return _action(graph, leaving[0])


def _action(graph: TaskGraph, action: Action) -> ET.Element:
    sequence = ET.Element("Sequence", {"name": action.name})
    ET.SubElement(sequence, track_type(action.name), {"name": f"track {action.name}"})
    sequence.append(_node(graph, action.target, after=action.name))
    return sequence


def _switch(decision: str, branches: list[tuple[str, ET.Element]]) -> ET.Element:
    """``SwitchN`` over the branches (2 <= N <= 6); more nest in the default child."""
    head = branches if len(branches) <= MAX_CASES else branches[: MAX_CASES - 1]
    rest = branches[len(head) :]
    attributes = {"name": f"branch of {decision}", "variable": "{" + chosen_key(decision) + "}"}
    attributes.update({f"case_{i}": label for i, (label, _) in enumerate(head, start=1)})
    switch = ET.Element(f"Switch{len(head)}", attributes)
    for _, element in head:
        switch.append(element)
    if rest:
        switch.append(_switch(decision, rest))
    else:
        ET.SubElement(switch, NO_BRANCH, {"name": f"{decision} chose no listed branch"})
    return switch


def _models(graph: TaskGraph) -> ET.Element:
    """Every custom node type with its ports, sorted by ID as BT.CPP writes them."""
    entries: list[tuple[str, str, list, str]] = [(NO_BRANCH, "Action", [], _NO_BRANCH)]
    for action in graph.actions.values():
        what = f"tracks {action.name} ({action.source} -> {action.target}) under its guard; "
        entries.append((track_type(action.name), "Action", [], what + "holds at an anomaly"))
    for node in graph.decisions:
        what = f"measures and picks the branch of {node.id} nearest on {modality_label(node)}"
        entries.append((choose_type(node.id), "Action", [], what + " (Eq. 6)"))
        entries.append((decide_id(node.id), "SubTree", _DECIDE_PORTS, ""))
    models = ET.Element("TreeNodesModel")
    for identifier, kind, ports, description in sorted(entries):
        element = ET.SubElement(models, kind, {"ID": identifier})
        for direction, name, text in ports:
            port = ET.SubElement(element, direction, {"name": name, "type": "std::string"})
            port.text = text
        if description:
            ET.SubElement(element, "MetadataFields").append(
                ET.Element("Metadata", {"description": description})
            )
    return models
