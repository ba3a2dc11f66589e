"""SBP's switches: what the pool made at an anomaly, and what it entered there.

A solution pool switches at an anomaly to the state of another solution nearest in
Mahalanobis distance under the step's full covariance (the entry point,
:func:`~cip_bt.teaching.sbp.entry.entry_point`) and records the switch as a
:class:`Transition`, which keeps that distance and the per-modality ones. A
:class:`Switch` tells from the solutions which phase that state lies in, how far the
hand had turned there, and how far the measured position was from it and from the
nearest state that holds the object, with the distances per modality at both: the
figures behind the perceptual aliasing of Sect. 6.6.1. :class:`Switch` is the one form
of these figures, in the study's results.json and in its report.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, TypedDict

import numpy as np

from cip_bt.learning import ActionModel
from cip_bt.state import ORIENTATION, held_steps, quat_angle
from cip_bt.teaching.sbp.entry import full_distances, full_whitening


@dataclass(frozen=True)
class Transition:
    """A switch of a :class:`~cip_bt.teaching.sbp.pool.SolutionPool` to another solution
    at an anomaly, as the pool made it.

    Attributes:
        from_solution: index of the solution that was executing.
        from_step: its step at the anomaly.
        modality: the modality of the anomaly.
        to_solution: index of the solution switched to.
        to_step: the entry step in it.
        distance: the Mahalanobis distance of the measurement to the entry state, under
            the entry step's full covariance.
        measured: the state sample measured at the anomaly.
        distances: the Mahalanobis distance per modality there (each modality's block of
            the covariance), by modality name.
    """

    from_solution: int
    from_step: int
    modality: str
    to_solution: int
    to_step: int
    distance: float
    measured: tuple[float, ...] = ()
    distances: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {
            "from_solution": self.from_solution,
            "from_step": self.from_step,
            "modality": self.modality,
            "to_solution": self.to_solution,
            "to_step": self.to_step,
            "distance": float(self.distance),
            "measured": [float(v) for v in self.measured],
            "distances": {k: float(v) for k, v in self.distances.items()},
        }


def phase_of(model: ActionModel, step: int) -> str:
    """The phase of a solution at ``step``: "before grasp", "holding" or "after release"."""
    held = held_steps(model.mean)
    if len(held) == 0 or step < held[0]:
        return "before grasp"
    return "holding" if step <= held[-1] else "after release"


class _EntryFigures(TypedDict):
    """The figures of every switch (Python 3.10 has no ``Required``)."""

    entry_distance_m: float
    entry_mahalanobis: float


class EntryGeometry(_EntryFigures, total=False):
    """What :func:`entry_geometry` finds, by the :class:`Switch` fields it fills; the
    ``nearest_holding`` ones only when the solution holds the object."""

    nearest_holding_m: float
    nearest_holding_mahalanobis: float
    nearest_holding_distances: dict[str, float]


def entry_geometry(model: ActionModel, measured: np.ndarray, step: int) -> EntryGeometry:
    """How far [m] the measured position was from the entry state, and from the nearest
    state of the solution while it holds the object, with the Mahalanobis distances
    there: the figures that show whether a switch chose a near state or an uncertain one.

    The keys are the :class:`Switch` fields they fill; the ``nearest_holding`` ones
    are missing when the solution never holds the object. Mahalanobis distances are
    under the full covariance, as the pool chose by; the per-modality ones use each
    modality's block.
    """
    measured = np.asarray(measured, dtype=np.float64)
    position = measured[:3]
    held = held_steps(model.mean)
    total = full_distances(model, measured, full_whitening(model))
    out: EntryGeometry = {
        "entry_distance_m": float(np.linalg.norm(model.mean[step, :3] - position)),
        "entry_mahalanobis": float(total[step]),
    }
    if len(held):
        gaps = np.linalg.norm(model.mean[held, :3] - position, axis=1)
        nearest = int(held[np.argmin(gaps)])
        out["nearest_holding_m"] = float(gaps.min())
        out["nearest_holding_mahalanobis"] = float(total[nearest])
        out["nearest_holding_distances"] = model.mahalanobis(nearest, measured)
    return out


def turn_done_at(model: ActionModel, step: int) -> float:
    """How far [deg] the hand of a solution has turned at ``step`` since it grasped."""
    held = held_steps(model.mean)
    start = int(held[0]) if len(held) else 0
    angle = quat_angle(model.mean[step, ORIENTATION], model.mean[start, ORIENTATION])
    return math.degrees(float(angle))


def turn_while_holding(model: ActionModel) -> float:
    """The largest turn [deg] of a solution's hand, from its grasp, while it holds."""
    held = held_steps(model.mean)
    if len(held) == 0:
        return 0.0
    angles = quat_angle(model.mean[held, ORIENTATION], model.mean[held[0], ORIENTATION])
    return math.degrees(float(np.max(angles)))


_OPTIONAL = {
    "measured",
    "distances",
    "nearest_holding_m",
    "nearest_holding_mahalanobis",
    "nearest_holding_distances",
}
"""Fields of :class:`Switch`'s dict form that may be missing."""


@dataclass(frozen=True)
class Switch:
    """One switch of an SBP execution to another solution, with what it entered.

    Attributes:
        transition: the switch as the solution pool made it.
        entry_phase: the phase of the entered solution at the entry step (:func:`phase_of`).
        turn_done_deg: how far its hand had turned there since its grasp.
        turn_total_deg: the largest turn of its hand while it holds the object.
        entry_distance_m: the measured position's distance to the entry state.
        entry_mahalanobis: the measurement's Mahalanobis distance to the entry state.
        nearest_holding_m: its distance to the nearest state of the solution that holds
            the object; None when the solution never holds it.
        nearest_holding_mahalanobis: the Mahalanobis distance to that state, or None.
        nearest_holding_distances: the per-modality distances there, or None.
    """

    transition: Transition
    entry_phase: str
    turn_done_deg: float
    turn_total_deg: float
    entry_distance_m: float
    entry_mahalanobis: float
    nearest_holding_m: float | None = None
    nearest_holding_mahalanobis: float | None = None
    nearest_holding_distances: dict[str, float] | None = None

    @classmethod
    def of(cls, transition: Transition, solutions: Sequence[ActionModel]) -> Switch:
        """Analyse ``transition`` against the solutions of its pool."""
        model = solutions[transition.to_solution]
        step = transition.to_step
        return cls(
            transition=transition,
            entry_phase=phase_of(model, step),
            turn_done_deg=turn_done_at(model, step),
            turn_total_deg=turn_while_holding(model),
            **entry_geometry(model, np.array(transition.measured), step),
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON: the transition's, then the figures that are known."""
        out = self.transition.to_dict()
        for f in fields(self)[1:]:
            value = getattr(self, f.name)
            if value is not None:
                out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Switch:
        """The switch of :meth:`to_dict`'s form; ValueError names a missing field."""
        known = [f.name for f in (*fields(Transition), *fields(cls)[1:])]
        missing = [name for name in known if name not in data and name not in _OPTIONAL]
        if missing:
            raise ValueError(f"a switch needs the fields {missing}; got {sorted(data)}")
        values = {f.name: data[f.name] for f in fields(Transition) if f.name in data}
        values["measured"] = tuple(values.get("measured", ()))
        values["distances"] = dict(values.get("distances", {}))
        figures: dict[str, Any] = {f.name: data.get(f.name) for f in fields(cls)[1:]}
        return cls(transition=Transition(**values), **figures)
