"""The report's sections on what the methods did: UIP's presses, SBP's switches, the
thresholds, the users, where decision states went, the effort, and why programs failed.

Every figure is computed from the :class:`~cip_bt.study.results.StudyResult` (or its
results.json); the paper's observations appear only as the comparison they are.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from typing import Any

import numpy as np

from cip_bt.study.report_text import cm, median, table
from cip_bt.study.results import ProgramResult, StudyResult, before_close, first_press
from cip_bt.teaching import Switch

PAPER_EARLY = {
    "reorientation": (13, 21, "close", "pressed before the gripper closed"),
    "contact-sorting": (
        16,
        21,
        "t_sense",
        "pressed before the robot could sense the occupied target",
    ),
}
"""The paper's observation of its participants (Sect. 6.6.1), for comparison only:
(count, of, what our figure is measured against, the paper's words)."""


def _uip(result: StudyResult, task: str) -> list[ProgramResult]:
    return [p for p in result.programs if p.task == task and p.method == "UIP"]


def presses_section(result: StudyResult) -> list[str]:
    """When UIP users pressed, against what they saw and against t_sense."""
    if "UIP" not in result.config.methods:
        return []
    lines = ["", "## UIP: when users pressed the button", ""]
    lines.append(
        "Offsets are press tick minus t_sense (the tick at which a monitored execution of "
        "the same placement, unseen, first crossed a threshold), in seconds. t_sense is the "
        "monitor's view (e steps over a threshold that the training spread widens); a "
        "decision state compares measured values with its branches' first mean samples in "
        "units of the sensor resolution, so a press somewhat before t_sense can still give "
        "a decision that tells the conditions apart (the uip-press sweep measures how far)."
    )
    for task in result.config.tasks:
        lines += ["", f"### {task}", ""] + _presses_of(result, task)
    return lines + ["", "![UIP presses](uip_presses.png)"]


def _presses_of(result: StudyResult, task: str) -> list[str]:
    programs = _uip(result, task)
    firsts = [(p, first_press(p)) for p in programs]
    made = [(p, f) for p, f in firsts if f is not None]
    rows = []
    for cue in sorted({f["cue"] for _, f in made}):
        group = [(p, f) for p, f in made if f["cue"] == cue]
        rows.append(
            [
                cue,
                len(group),
                sum(before_close(f) for _, f in group),
                sum(bool(f.get("early")) for _, f in group),
                _signed(median(f.get("offset_s") for _, f in group)),
                sum(p.success for p, _ in group),
            ]
        )
    head = [
        "first cue",
        "users",
        "before closing",
        "before t_sense",
        "median offset [s]",
        "programs succeeded",
    ]
    lines = ["First presses by cue:", "", *table(head, rows), ""]
    lines += _early_line(task, made)
    early = [p for p, f in made if f.get("early")]
    late = [p for p, f in made if f.get("early") is False]
    retried = [
        p
        for p in programs
        if sum(r.get("pressed", False) for r in p.details.get("presses", [])) > 1
    ]
    unsensed = [p for p, f in made if "early" not in f]
    lines.append(
        f"- Programs whose first press came before t_sense: {sum(p.success for p in early)} "
        f"of {len(early)} succeeded; after it: {sum(p.success for p in late)} of {len(late)}; "
        f"without a t_sense (the unseen monitored execution of that placement sensed "
        f"nothing): {sum(p.success for p in unsensed)} of {len(unsensed)}."
    )
    lines.append(
        f"- Users who pressed again after a failed check: {len(retried)} "
        f"({sum(p.success for p in retried)} of their programs succeeded); users who never "
        f"pressed: {len(programs) - len(made)}."
    )
    return lines


def _signed(value: float) -> str:
    return "-" if not np.isfinite(value) else f"{value:+.2f}"


def _early_line(task: str, made: list[tuple[ProgramResult, dict[str, Any]]]) -> list[str]:
    if task not in PAPER_EARLY:
        return []
    count, of, measure, words = PAPER_EARLY[task]
    if measure == "close":
        ours = sum(before_close(f) for _, f in made)
        what = "before the fingers were seen to start closing"
    else:
        ours = sum(bool(f.get("early")) for _, f in made)
        what = "before t_sense"
    return [
        f"- First presses {what}: {ours} of {len(made)}. The paper: {count} of {of} "
        f"participants {words} (a comparison only: no simulated user is told when to press)."
    ]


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


def thresholds_section(result: StudyResult) -> list[str]:
    """How often the chi-square floor, not Eq. 4, set a threshold."""
    floors = result.floor_decisions()
    lines = ["", "## Thresholds: Eq. 4 or the floor", ""]
    lines.append(
        "Eq. 4 sets a modality's threshold to the largest Mahalanobis distance of its "
        "training samples; the floor is the chi-square quantile of MIN_THRESHOLDS "
        + ("(on in this study)." if result.config.threshold_floor else "(off in this study).")
    )
    rows = []
    for method, per in floors.items():
        cells = []
        for modality in ("pose", "wrench", "gripper"):
            entry = per.get(modality, {"thresholds": 0, "floor": 0})
            share = entry["floor"] / entry["thresholds"] if entry["thresholds"] else 0.0
            cells.append(f"{entry['floor']}/{entry['thresholds']} ({100 * share:.0f} %)")
        ratio = _raw_ratio(result, method)
        rows.append([method, *cells, ratio])
    head = ["method", "pose: floor decides", "wrench", "gripper", "median raw / used"]
    return lines + ["", *table(head, rows)]


def _raw_ratio(result: StudyResult, method: str) -> str:
    ratios = [
        r["raw"][m] / r["used"][m]
        for p in result.programs
        if p.method == method
        for r in p.thresholds
        for m in r["raw"]
    ]
    return f"{median(ratios):.2f}" if ratios else "-"


def population_section(result: StudyResult) -> list[str]:
    """The users' parameters and how far their demonstrations lie apart."""
    if not result.users:
        return []
    lines = ["", "## The simulated users", ""]
    numeric = [
        k
        for k, v in result.users[0].items()
        if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "patience"
    ]
    rows = []
    for key in numeric:
        scale, unit = _UNITS.get(key, (1.0, ""))
        values = (f"{scale * f(result.users, key):.3g}" for f in (_min, _median, _max))
        rows.append([f"{key} [{unit}]" if unit else key, *values])
    lines += table(["parameter", "min", "median", "max"], rows) + [""]
    for key in ("turn", "path", "belief", "patience", "solution_demonstrations"):
        counts = Counter(u[key] for u in result.users)
        lines.append(f"- {key}: " + ", ".join(f"{v} {n}" for v, n in sorted(counts.items())))
    return lines + _spread(result.population)


_UNITS = {
    "speed": (1.0, "x"),
    "pause_max": (1.0, "s"),
    "via_scale": (1.0, "x"),
    "approach_azimuth": (180.0 / np.pi, "deg"),
    "approach_offset": (100.0, "cm"),
    "approach_height": (100.0, "cm"),
    "grasp_depth": (1000.0, "mm"),
    "grasp_along": (1.0, "of half the extent"),
    "tremor": (1000.0, "mm RMS"),
}
"""How the users' table shows each parameter: the factor and the unit."""


def _min(users, key):
    return float(np.min([u[key] for u in users]))


def _median(users, key):
    return float(np.median([u[key] for u in users]))


def _max(users, key):
    return float(np.max([u[key] for u in users]))


def _spread(population: Mapping[str, Any]) -> list[str]:
    if not population:
        return []
    lines = [
        "",
        "DTW distance between the first demonstrations of two users, and between a "
        "demonstration and its robot repetition (median, range): position in mm, and all "
        "15 dimensions in noise-floor units.",
        "",
    ]
    rows = []
    for task, conditions in population.items():
        for condition, entry in conditions.items():
            cells = []
            for group in ("between_users", "within_user"):
                for key in ("position_mm", "floor_units"):
                    s = entry[group][key]
                    cells.append(
                        f"{s['median']:.1f} ({s['min']:.1f}-{s['max']:.1f})" if s["n"] else "-"
                    )
            rows.append([task, condition, entry["users"], *cells])
    head = [
        "task",
        "condition",
        "users",
        "between users: mm",
        "floor units",
        "demonstration vs repetition: mm",
        "floor units",
    ]
    return lines + table(head, rows)
