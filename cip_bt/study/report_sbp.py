"""The report's sections on SBP: where its switches entered, how long they took to arrive
(against the limit, the duration of the solution entered), and the sbp-timeout sweep.

Every figure is computed from the :class:`~cip_bt.study.results.StudyResult` (or its
results.json).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from typing import Any

from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.study.report_text import cm, median, table
from cip_bt.study.results import ProgramResult, StudyResult
from cip_bt.teaching import Switch

FORMER_LIMIT_S = 3.0
"""The arrival limit the solution pool had before it was derived (a constant without a
stated reason); the report counts what it would have decided."""
NOT_REACHED = "the entry state of the alternative solution was not reached"
"""The pool's reason when a switch does not arrive in time."""


def switches(program: ProgramResult) -> list[Switch]:
    """The switches of every evaluation execution of an SBP program."""
    return [Switch.from_dict(t) for e in program.executions for t in e.get("transitions", [])]


def switches_section(result: StudyResult) -> list[str]:
    """Where SBP's switches entered, and the per-modality distances that chose it."""
    if "SBP" not in result.config.methods:
        return []
    lines = ["", "## SBP: where the switches entered", ""]
    lines.append(
        "Distances are Mahalanobis distances of the state measured at the anomaly: the "
        "total under the entry step's full covariance, and per modality (each modality's "
        "block), at the entry state and at the alternative's nearest state that holds the "
        "object."
    )
    rows = []
    for task in result.config.tasks:
        found = [
            s for p in result.programs if p.task == task and p.method == "SBP" for s in switches(p)
        ]
        if not found:
            rows.append([task, 0, "-", "-", "-", "-", "-"])
            continue
        phases = Counter(s.entry_phase for s in found)
        back = sum(s.transition.to_solution == 0 for s in found)
        rows.append(
            [
                task,
                len(found),
                ", ".join(f"{n} {phase}" for phase, n in phases.most_common()),
                back,
                _distances(found, entry=True),
                _distances(found, entry=False),
                f"{cm(median(s.entry_distance_m for s in found))} / "
                f"{cm(median(s.nearest_holding_m for s in found))}",
            ]
        )
    head = [
        "task",
        "switches",
        "entry phase",
        "back to solution 0",
        "at the entry: total (pose, wrench, gripper)",
        "at the nearest holding state",
        "position gap: entry / holding",
    ]
    return lines + ["", *table(head, rows)]


def _distances(found: list[Switch], *, entry: bool) -> str:
    """Median total and per-modality distances of switches, at the entry or holding."""
    if entry:
        total = median(s.entry_mahalanobis for s in found)
        parts = [s.transition.distances for s in found]
    else:
        total = median(s.nearest_holding_mahalanobis for s in found)
        parts = [s.nearest_holding_distances or {} for s in found]
    per = [median(d.get(m) for d in parts) for m in ("pose", "wrench", "gripper")]
    return f"{total:.0f} ({', '.join(f'{v:.0f}' for v in per)})"


def arrivals_section(result: StudyResult) -> list[str]:
    """How long SBP's switches took to reach their entry states, against the limits."""
    if "SBP" not in result.config.methods:
        return []
    limit = result.config.sbp_timeout
    lines = [
        "",
        "### How long the switches took to arrive",
        "",
        "A switch fails when the hand does not reach its entry state (5 mm, 3 degrees) "
        + (
            f"within {limit:g} s (this study's setting)."
            if limit is not None
            else "within the duration of the solution it enters: in that time the robot "
            "could have executed the whole solution."
        )
        + f" The pool had a limit of {FORMER_LIMIT_S:g} s before, chosen without a stated "
        "reason; the last column counts the programs that limit would have failed where "
        "this one did not.",
        "",
    ]
    rows = []
    for task in result.config.tasks:
        programs = [p for p in result.programs if (p.task, p.method) == (task, "SBP")]
        times = [a for p in programs for e in p.executions for a in _arrivals(e)]
        took = [t for t in times if t is not None]
        slow = [p for p in programs if p.success and _slower_than(p, FORMER_LIMIT_S)]
        timed_out = sum(_timed_out(p) for p in programs)
        rows.append(
            [
                task,
                len(times),
                f"{median(took):.2f} s" if took else "-",
                f"{max(took):.2f} s" if took else "-",
                sum(t > FORMER_LIMIT_S for t in took),
                timed_out,
                len(slow),
            ]
        )
    head = [
        "task",
        "switches",
        "median time to arrive",
        "longest",
        f"arrived after {FORMER_LIMIT_S:g} s",
        "programs failed by not arriving",
        f"succeeded, failed at {FORMER_LIMIT_S:g} s",
    ]
    return lines + table(head, rows)


def _arrivals(execution: Mapping[str, Any]) -> list[float | None]:
    """The seconds each switch of an execution took to arrive (None: it never did)."""
    return [None if a is None else a / CONTROL_RATE_HZ for a in execution.get("arrivals", [])]


def _slower_than(program: ProgramResult, seconds: float) -> bool:
    """Did any switch of the program take longer than ``seconds`` to arrive?"""
    return any(
        a is not None and a > seconds for e in program.executions for a in _arrivals(e)
    )


def _timed_out(program: ProgramResult) -> bool:
    """Did the program fail because a switch did not arrive?"""
    failed = [e for e in program.executions if not e["success"]]
    return bool(failed) and NOT_REACHED in (failed[0].get("reason") or "")


def demonstrations_line(result: StudyResult) -> list[str]:
    """How many demonstrations SBP's users gave of each solution."""
    counts = Counter(u.get("solution_demonstrations") for u in result.users)
    counts.pop(None, None)
    if not counts or "SBP" not in result.config.methods:
        return []
    shown = ", ".join(f"{k} by {n} users" for k, n in sorted(counts.items()))
    return [
        "",
        f"Each SBP solution is encoded from the user's demonstrations of it ({shown}; "
        "a user parameter, uniform over 2 to 4) and the robot's repetition of the first.",
    ]
