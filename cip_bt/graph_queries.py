"""What a task graph can be asked: its nodes and actions, paths, validity, summary, and
where a new action belongs (:mod:`cip_bt.graph_match`'s rules).

:class:`GraphQueries` is the read-only half of :class:`~cip_bt.graph.TaskGraph`, which
adds the edits and the files.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from cip_bt.errors import GraphError
from cip_bt.graph_checks import check_graph
from cip_bt.graph_edits import anomaly_fields
from cip_bt.graph_match import MergeMatch, branch_decision, merge_match
from cip_bt.graph_parts import Action, Node

__all__ = ["GraphQueries"]


class GraphQueries:
    """The queries of a task graph (a base of :class:`~cip_bt.graph.TaskGraph`).

    Attributes:
        name: the task's name.
        parameters: ``consecutive`` (e) and ``alpha`` of Eq. 5.
        revision: the graph's revision.
    """

    name: str
    parameters: dict[str, float]
    revision: int
    _nodes: dict[str, Node]
    _actions: dict[str, Action]
    _checked: tuple[dict[str, Node], dict[str, Action]] | None = None

    # -- queries --------------------------------------------------------------------

    @property
    def nodes(self) -> Mapping[str, Node]:
        """The nodes by id (read-only)."""
        return MappingProxyType(self._nodes)

    @property
    def actions(self) -> Mapping[str, Action]:
        """The actions by name, in insertion order (read-only)."""
        return MappingProxyType(self._actions)

    @property
    def start(self) -> Node:
        """The start node."""
        return next(n for n in self._nodes.values() if n.kind == "start")

    @property
    def decisions(self) -> list[Node]:
        """The decision states, in insertion order."""
        return [n for n in self._nodes.values() if n.kind == "decision"]

    @property
    def merges(self) -> list[Node]:
        """The merge nodes, in insertion order."""
        return [n for n in self._nodes.values() if n.kind == "merge"]

    @property
    def back_edges(self) -> list[Action]:
        """The actions leading back to an earlier node (each with its retry limit)."""
        return [a for a in self._actions.values() if a.retries is not None]

    @property
    def consecutive(self) -> int:
        """e, the number of consecutive steps over threshold that raise an anomaly."""
        return int(self.parameters["consecutive"])

    @property
    def alpha(self) -> float:
        """alpha of Eq. 5, placing decision states between t_thresh and t_anomaly."""
        return float(self.parameters["alpha"])

    def outgoing(self, node: str) -> list[Action]:
        """The actions leaving ``node``, in the order they were added."""
        self._require_node(node)
        return [a for a in self._actions.values() if a.source == node]

    def action(self, name: str) -> Action:
        """The action called ``name``; raises GraphError naming the known ones if absent."""
        try:
            return self._actions[name]
        except KeyError:
            raise GraphError(
                f"unknown action {name!r}; the graph has {sorted(self._actions)}"
            ) from None

    def incoming(self, node: str) -> list[Action]:
        """The actions reaching ``node``, in the order they were added."""
        self._require_node(node)
        return [a for a in self._actions.values() if a.target == node]

    def paths(self) -> list[list[str]]:
        """Every path from the start to an end node or along a back edge, as lists of
        action names (a path that ends with a back edge goes on in a loop)."""
        out: list[list[str]] = []

        def walk(node: str, prefix: list[str]) -> None:
            leaving = self.outgoing(node)
            if not leaving:
                out.append(prefix)
            for act in leaving:
                if act.retries is None:
                    walk(act.target, prefix + [act.name])
                else:
                    out.append(prefix + [act.name])

        walk(self.start.id, [])
        return out

    def validate(self) -> None:
        """Raise GraphError unless the graph is valid.

        Valid means: one start node; every node reachable from it; every path ends at
        an end node; cycles only through back edges with a retry limit, each enclosed
        by its loop; decision states name their modalities; merge nodes join two or
        more actions into one; every action's model
        is a finite :class:`~cip_bt.learning.ActionModel` of the 15-D state, all at one
        sample rate and noise floor (see :mod:`cip_bt.graph_checks`).

        The maps of nodes and actions are replaced by every edit, never changed in
        place, and what they hold is immutable; so maps that passed (at the edit, or
        an earlier call) are not checked again.
        """
        checked = self._checked
        if checked is not None and checked[0] is self._nodes and checked[1] is self._actions:
            return
        check_graph(self._nodes, self._actions)
        self._checked = (self._nodes, self._actions)

    def summary(self) -> str:
        """A short text picture: one line per path, plus the decision states, merge
        nodes and back edges."""
        lines = [f"{self.name} (revision {self.revision})"]
        for path in self.paths():
            last = self._actions[path[-1]] if path else None
            ending = f"back to {last.target}" if last and last.back_edge else "end"
            lines.append("  start -> " + " -> ".join(path) + f" -> {ending}")
        for node in self.decisions:
            lines.append(
                f"  {node.id}: decides on {'+'.join(node.modalities)} "
                f"(split of {node.split_action} at step {node.split_step})"
            )
        for node in self.merges:
            joined = ", ".join(a.name for a in self.incoming(node.id))
            lines.append(
                f"  {node.id}: merges {joined} (split of {node.split_action} at step "
                f"{node.split_step})"
            )
        for act in self.back_edges:
            lines.append(f"  {act.name} leads back to {act.target} (up to {act.retries} retries)")
        return "\n".join(lines)

    def branch_decision(self, anomaly: Any) -> str | None:
        """The decision state ``anomaly`` calls for a new branch at, or None when it
        calls for :meth:`extend` (see :mod:`cip_bt.graph_match`).

        Raises:
            GraphError: an anomaly without ``action``, ``t_thresh`` or ``modality``,
                or of an unknown action.
        """
        fields = anomaly_fields(anomaly)
        if "action" not in fields:
            raise GraphError("anomaly must carry 'action' to find its decision state")
        self.action(fields["action"])
        return branch_decision(
            self._nodes,
            self._actions,
            fields["action"],
            fields["t_thresh"],
            consecutive=self.consecutive,
        )

    def merge_match(self, action: str) -> MergeMatch | None:
        """The state of another action that ``action``'s end matches, or None (the test
        of :mod:`cip_bt.graph_match`): where :meth:`merge` could let it end."""
        self.action(action)
        return merge_match(self._nodes, self._actions, action, consecutive=self.consecutive)

    # -- internals --------------------------------------------------------------------

    def _require_node(self, node: str) -> Node:
        try:
            return self._nodes[node]
        except KeyError:
            raise GraphError(
                f"unknown node {node!r}; the graph has {sorted(self._nodes)}"
            ) from None
