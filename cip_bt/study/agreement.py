"""Whether two runs of one program agree: their outcomes and their encodings.

:func:`encodings` takes what a check compares from a program's results.json form: the
outcome (the program's success and each evaluation execution's), every action's
thresholds (Eq. 4's raw value and the one used, per modality), the entry of every SBP
switch (solution and step), the split step of every decision state and the tick of every
UIP press. :func:`compare` holds integers to equality and thresholds to a relative
:data:`TOLERANCE`. ``cip-bt study --check`` (:mod:`~cip_bt.study.check`) and the report
(two runs of the same users) use them.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

TOLERANCE = 1e-6
"""Relative tolerance of a threshold: a sum in another order moves one by about 1e-16,
a trajectory that took another way by 1e-3 or more."""


def encodings(program: Mapping[str, Any]) -> dict[str, Any]:
    """What a check compares of one program (its results.json form)."""
    return {
        "outcome": [bool(program["success"]), *(bool(e["success"]) for e in program["executions"])],
        "thresholds": {
            f"{r['action']} {modality} {kind}": float(r[kind][modality])
            for r in program.get("thresholds", [])
            for kind in ("raw", "used")
            for modality in r[kind]
        },
        "entry steps": [
            [(t["to_solution"], t["to_step"]) for t in e.get("transitions", [])]
            for e in program["executions"]
        ],
        "decision-state steps": [
            (d["id"], d.get("split_step")) for d in program.get("decision_states", [])
        ],
        "press ticks": [r.get("tick") for r in program.get("details", {}).get("presses", [])],
    }


def compare(shipped: Mapping[str, Any], rerun: Mapping[str, Any]) -> list[str]:
    """How ``rerun`` departs from ``shipped`` (both :func:`encodings`), one line each;
    none when they agree."""
    out = []
    for key in shipped:
        a, b = shipped[key], rerun[key]
        if key == "thresholds":
            for name in sorted(set(a) | set(b)):
                x, y = a.get(name), b.get(name)
                if x is None or y is None or not math.isclose(x, y, rel_tol=TOLERANCE):
                    out.append(f"threshold {name}: {_num(x)} shipped, {_num(y)} here")
        elif plain_json(a) != plain_json(b):
            out.append(f"{key}: {plain_json(a)} shipped, {plain_json(b)} here")
    return out


def _num(value: float | None) -> str:
    return "missing" if value is None else f"{value:.6g}"


def plain_json(value: Any) -> Any:
    """``value`` as JSON reads it back (tuples become lists)."""
    return json.loads(json.dumps(value))


def counts(found: Mapping[str, Any]) -> dict[str, int]:
    """How many numbers of each kind a check compared."""
    return {
        "outcomes": len(found["outcome"]),
        "thresholds": len(found["thresholds"]),
        "entry steps": sum(len(e) for e in found["entry steps"]),
        "decision-state steps": len(found["decision-state steps"]),
        "press ticks": len(found["press ticks"]),
    }
