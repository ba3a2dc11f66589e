"""The parts of a task graph (nodes, actions, edits) and their plain forms.

:class:`Node`, :class:`Action` and :class:`Edit` are what a
:class:`~cip_bt.graph.TaskGraph` is made of; :class:`GraphParts` holds all of them with
the graph's name, revision and parameters, as its constructor takes them and a saved
folder holds them. This module is the one place where the parts become plain values
(``to_dict``) and plain values become parts again (``from_dict``): the saved
``graph.yaml`` (:mod:`cip_bt.graph.files`, :mod:`cip_bt.graph.schema`), the HDF5
datasets (:mod:`cip_bt.dataset`) and the demo's summary all go through it.

``from_dict`` builds a part from the fields it names and checks nothing: the graph's
invariants are checked where a graph is made (:mod:`cip_bt.graph.invariants`), and the
readers of files check each field first.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

from cip_bt.learning import ActionModel

__all__ = ["Action", "Edit", "GraphParts", "Node", "model_summary"]

Position = tuple[float, float, float]
"""A decision state's mean end-effector position [m]."""


@dataclass(frozen=True)
class Node:
    """A node of the task graph.

    Attributes:
        id: unique id, such as "start", "end", "ds1" or "m1".
        kind: "start", "end", "decision" or "merge" (a state several actions lead to,
            where the task goes on as one).
        modality: for a decision state, the first (or only) modality its choice
            compares (Eq. 6): the one it was made on.
        split_action: for a decision state or a merge node, the action that was split
            to make it.
        split_step: for a decision state or a merge node, the step of that action
            where it was split.
        position: for a decision state or a merge node, the mean end-effector position
            there [m].
        modalities: for a decision state, every modality its choice compares, the
            first being ``modality``; a state gains one when a branch is added for an
            anomaly of another modality. Given either ``modality`` or ``modalities``,
            the other is filled in.
    """

    id: str
    kind: str
    modality: str | None = None
    split_action: str | None = None
    split_step: int | None = None
    position: Position | None = None
    modalities: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        modalities = tuple(self.modalities or ())
        if not modalities and self.modality is not None:
            modalities = (self.modality,)
        object.__setattr__(self, "modalities", modalities)
        if self.modality is None and modalities:
            object.__setattr__(self, "modality", modalities[0])

    def to_dict(self) -> dict[str, Any]:
        """Plain values for YAML and JSON: id and kind, and the fields of a decision
        state (``modalities`` only when it decides on more than one) or a merge node."""
        out: dict[str, Any] = {"id": self.id, "kind": self.kind}
        if self.kind == "decision":
            out["modality"] = self.modality
            if len(self.modalities) > 1:
                out["modalities"] = list(self.modalities)
        if self.kind in ("decision", "merge"):
            out.update(
                split_action=self.split_action,
                split_step=self.split_step,
                position=list(self.position) if self.position is not None else None,
            )
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> Node:
        """The node of :meth:`to_dict`'s values; a decision state's fields may be absent.

        Raises:
            KeyError: no ``id`` or ``kind``.
            TypeError: a ``position`` or ``modalities`` that is not a sequence.
        """
        position = values.get("position")
        return cls(
            id=values["id"],
            kind=values["kind"],
            modality=values.get("modality"),
            split_action=values.get("split_action"),
            split_step=values.get("split_step"),
            position=cast(Position, tuple(position)) if position is not None else None,
            modalities=tuple(values.get("modalities") or ()),
        )


@dataclass(frozen=True)
class Action:
    """A link of the task graph: an encoded action leading from one node to another.

    Attributes:
        name: unique name, such as "s1", "s1A" or "s2".
        source: id of the node it leaves.
        target: id of the node it reaches.
        model: the probabilistic encoding the robot tracks and is monitored against.
        origin: how it came to be: "demonstration", "split", "extension" or
            "refinement" (the latest edit that gave it its model).
        retries: None for an action that leads on; for a back edge (an action leading
            back to an earlier node, a recovery that tries again from there), how many
            times it may restart the task from that node in one run before the task
            fails (see :mod:`cip_bt.graph.invariants`).
    """

    name: str
    source: str
    target: str
    model: ActionModel = field(repr=False)
    origin: str = "demonstration"
    retries: int | None = None

    @property
    def back_edge(self) -> bool:
        """Whether the action leads back to an earlier node (it has a retry limit)."""
        return self.retries is not None

    @property
    def n_steps(self) -> int:
        """Number of 50 Hz steps of the action."""
        return int(self.model.n_steps)

    @property
    def duration(self) -> float:
        """Duration of the action in seconds."""
        return self.model.n_steps / float(self.model.rate_hz)

    def to_dict(self) -> dict[str, Any]:
        """The link as plain values: name, source, target, origin, and a back edge's
        ``retries`` (not the model)."""
        out: dict[str, Any] = {
            "name": self.name,
            "source": self.source,
            "target": self.target,
            "origin": self.origin,
        }
        if self.retries is not None:
            out["retries"] = self.retries
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], model: ActionModel) -> Action:
        """The action of :meth:`to_dict`'s values with its ``model``; ``retries`` may
        be absent (an action that leads on).

        Raises:
            KeyError: a field missing.
        """
        return cls(
            values["name"],
            values["source"],
            values["target"],
            model,
            values["origin"],
            values.get("retries"),
        )


def model_summary(model: ActionModel) -> dict[str, Any]:
    """What a saved graph tells of a model besides its arrays, as plain values: the
    number of steps and trials, the duration [s], the thresholds and the rule that made
    them."""
    return {
        "n_steps": int(model.n_steps),
        "n_trials": len(model.trials),
        "duration_s": round(model.n_steps / model.rate_hz, 3),
        "thresholds": {k: float(v) for k, v in model.thresholds.items()},
        "threshold_rule": model.threshold_rule,
    }


@dataclass(frozen=True)
class Edit:
    """One entry of the edit log.

    Attributes:
        revision: the graph revision this edit produced.
        kind: "create", "split", "add_action", "extend", "add_branch", "merge" or
            "refine".
        summary: one line for a person.
        details: the edit's arguments and results, as plain values.
        anomaly: the anomaly that caused the edit, as plain values, or None.
    """

    revision: int
    kind: str
    summary: str
    details: dict[str, Any] = field(default_factory=dict)
    anomaly: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain values: revision, kind, summary, details and anomaly."""
        return {
            "revision": self.revision,
            "kind": self.kind,
            "summary": self.summary,
            "details": self.details,
            "anomaly": self.anomaly,
        }

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> Edit:
        """The edit of :meth:`to_dict`'s values; details and anomaly may be absent.

        Raises:
            KeyError: no ``revision``, ``kind`` or ``summary``.
        """
        return cls(
            values["revision"],
            values["kind"],
            values["summary"],
            values.get("details") or {},
            values.get("anomaly"),
        )


@dataclass(frozen=True)
class GraphParts:
    """Everything a task graph is made of, as :class:`~cip_bt.graph.TaskGraph` takes it.

    Attributes:
        nodes: the nodes.
        actions: the actions, in the order their decision states list them.
        name: the task's name.
        parameters: ``consecutive`` (e) and ``alpha`` of Eq. 5; None for the defaults.
        revision: the graph's revision.
        edits: the edit log.
    """

    nodes: Sequence[Node]
    actions: Sequence[Action]
    name: str = "task"
    parameters: Mapping[str, float] | None = None
    revision: int = 0
    edits: Sequence[Edit] = ()
