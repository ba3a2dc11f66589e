"""The report's sections on the thresholds (Eq. 4 or the floor) and on the users: their
parameters and how far their demonstrations lie apart.

Every figure is computed from the :class:`~cip_bt.study.results.StudyResult` (or its
results.json); the paper's observations appear only as the comparison they are.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from typing import Any

import numpy as np

from cip_bt.study.report_text import median, table
from cip_bt.study.results import StudyResult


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
        if isinstance(v, (int, float))
        and not isinstance(v, bool)
        and k not in ("patience", "solution_demonstrations")
    ]
    rows = []
    for key in numeric:
        scale, unit = _UNITS.get(key, (1.0, ""))
        values = (f"{scale * f(result.users, key):.3g}" for f in (_min, _median, _max))
        rows.append([f"{key} [{unit}]" if unit else key, *values])
    lines += table(["parameter", "min", "median", "max"], rows) + [""]
    for key in ("turn", "path", "belief", "patience", "solution_demonstrations"):
        counts = Counter(u[key] for u in result.users if key in u)
        if not counts:
            continue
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
    "eye_azimuth": (180.0 / np.pi, "deg"),
    "eye_distance": (100.0, "cm"),
    "eye_height": (100.0, "cm"),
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
        "DTW distance (median, range) between the first demonstrations of two users, "
        "between two demonstrations one user gave of the same solution (SBP's several "
        "demonstrations per solution, every pair), and between a demonstration and its "
        "robot repetition: position in mm, and all 15 dimensions in noise-floor units.",
        "",
    ]
    rows = []
    for task, conditions in population.items():
        for condition, entry in conditions.items():
            cells = []
            for group in ("between_users", "between_demonstrations", "within_user"):
                for key in ("position_mm", "floor_units"):
                    s = entry.get(group, {}).get(key, {"n": 0})
                    cells.append(
                        f"{s['median']:.1f} ({s['min']:.1f}-{s['max']:.1f})" if s["n"] else "-"
                    )
            pairs = entry.get("between_demonstrations", {}).get("position_mm", {"n": 0})["n"]
            rows.append([task, condition, entry["users"], pairs, *cells])
    head = [
        "task",
        "condition",
        "users",
        "pairs of one user's demonstrations",
        "between users: mm",
        "floor units",
        "one user's demonstrations: mm",
        "floor units",
        "demonstration vs repetition: mm",
        "floor units",
    ]
    return lines + table(head, rows)
