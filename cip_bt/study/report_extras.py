"""The report's sections on the variants beside the default study and on the sweeps.

A variant is a whole study with one thing changed (its own results.json in
``variants/NAME/``); a sweep varies one setting over values (``sweeps/NAME/sweep.json``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from cip_bt.study.report_text import fmt_p, median, rate_cell, table
from cip_bt.study.results import StudyResult
from cip_bt.study.statistics import holm, mcnemar, wilson

VARIANTS = {
    "paper": "the paper's strict protocols: CIP with one answered execution, SBP without "
    "checking, UIP with one press, none with a check or retry",
    "paper-63": "the paper's strict protocols with 63 users",
    "floors-off": "the thresholds of pure Eq. 3-4: no chi-square floor under any threshold",
    "sbp-exclude-visited": "SBP's pool leaves the solutions it has already executed out of "
    "its entry-point search (the departure from Sect. 2.3 the earlier pool had)",
}
"""The variants the report knows, and what each changes."""


def variants_section(main: StudyResult, variants: Mapping[str, StudyResult]) -> list[str]:
    """Each variant's success rates beside the default's, with paired McNemar tests."""
    if not variants:
        return []
    lines = ["", "## Variants", ""]
    lines.append(
        "Each variant is the same study (the same users, placements and seeds) with one "
        "thing changed; the McNemar test pairs each user's program in the default with "
        "the same user's in the variant. A variant run with fewer users is compared with "
        "the default's programs of those users (the default column's count says how "
        "many)."
    )
    for name, variant in variants.items():
        lines += ["", f"### {name}", "", f"{VARIANTS.get(name, name)}.{_ran(main, variant)}", ""]
        lines += _variant_table(main, variant)
        lines.append("")
        lines.append(
            f"Its own report: [variants/{name}/report.md](variants/{name}/report.md); "
            f"wall time {variant.seconds / 60:.0f} min."
        )
    return lines


def _ran(main: StudyResult, variant: StudyResult) -> str:
    """Which methods a variant ran, when not all of the default's."""
    left = [m for m in main.config.methods if m not in variant.config.methods]
    text = ""
    if variant.config.users < main.config.users:
        text += f" It ran the first {variant.config.users} users only."
    if left:
        text += (
            f" It ran {', '.join(variant.config.methods)} only: the change leaves "
            f"{', '.join(left)} as in the default."
        )
    return text


def _variant_table(main: StudyResult, variant: StudyResult) -> list[str]:
    """Rates of the default and the variant, McNemar p raw and Holm-adjusted over the rows."""
    ours, theirs = main.successes(), variant.successes()
    rows, ps = [], []
    for task in variant.config.tasks:
        for method in variant.config.methods:
            if task not in ours or method not in ours[task]:
                continue
            a, b = _paired(main, variant, task, method)
            only_a, only_b, p = mcnemar(a, b)
            ps.append(p)
            shown = ours[task][method]
            if len(a) < main.config.users:  # the default's rate over the variant's users
                shown = _cell(a)
            rows.append(
                [
                    task,
                    method,
                    rate_cell(shown),
                    rate_cell(theirs[task][method]),
                    f"{only_a} / {only_b}",
                    fmt_p(p),
                ]
            )
    for row, adjusted in zip(rows, holm(ps), strict=True):
        row.append(fmt_p(adjusted))
    head = ["task", "method", "default", "variant", "only default / only variant", "p"]
    return table([*head, "p (Holm)"], rows)


def _paired(
    main: StudyResult, variant: StudyResult, task: str, method: str
) -> tuple[list[bool], list[bool]]:
    """The outcomes of the users both ran, in the default and in the variant."""
    ours = {p.user: p.success for p in main.programs if (p.task, p.method) == (task, method)}
    theirs = {p.user: p.success for p in variant.programs if (p.task, p.method) == (task, method)}
    users = sorted(set(ours) & set(theirs))
    return [ours[u] for u in users], [theirs[u] for u in users]


def _cell(outcomes: list[bool]) -> dict[str, Any]:
    """A rate cell of :meth:`StudyResult.successes`'s form."""
    k, n = sum(outcomes), len(outcomes)
    return {"successes": k, "programs": n, "rate": k / n, "ci95": list(wilson(k, n))}


def sweep_table(data: Mapping[str, Any]) -> list[str]:
    """A sweep's success rates per value, as a markdown table."""
    points = data["points"]
    columns = [(t, m) for t in points[0]["successes"] for m in points[0]["successes"][t]]
    head = [data["label"], *(f"{m}, {t}" for t, m in columns)]
    offsets = any("press_offsets_s" in p for p in points)
    if offsets:
        head.append("median press offset [s]")
    rows = []
    for point in points:
        value = point["value"]
        shown = f"{value:.3g}" if isinstance(value, float) else str(value)
        if value is None:
            shown = data.get("none_label", "default")
        row = [shown, *(rate_cell(point["successes"][t][m]) for t, m in columns)]
        if offsets:
            row.append(f"{median(point.get('press_offsets_s', [])):+.2f}")
        rows.append(row)
    return table(head, rows)


def sweeps_section(sweeps: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Every sweep found: what it varied, its table and its plot."""
    if not sweeps:
        return []
    lines = ["", "## Sweeps", ""]
    lines.append(
        "Each cell: successful programs (successes/programs; 95 % Wilson interval). A sweep "
        "runs only the methods it concerns, with the users and executions it names."
    )
    for name, data in sweeps.items():
        lines += [
            "",
            f"### {name}",
            "",
            f"{data['label']}; {data['users']} users, {data['executions']} executions per "
            f"condition, {data['protocol']} protocol; {data['wall_time_s'] / 60:.0f} min.",
            "",
            *sweep_table(data),
            "",
            f"![{name}](sweeps/{name}/sweep.png)",
        ]
    return lines


def not_run_section(
    variants: Mapping[str, Any], sweeps: Mapping[str, Any], known_sweeps: list[str]
) -> list[str]:
    """The variants and sweeps ``scripts/study.sh`` runs that the folder does not hold, so
    that a reader knows what the report leaves out."""
    variants_left = [name for name in VARIANTS if name not in variants]
    sweeps_left = [name for name in known_sweeps if name not in sweeps]
    if not variants_left and not sweeps_left:
        return []
    parts = []
    if variants_left:
        parts.append(f"the variants {', '.join(variants_left)}")
    if sweeps_left:
        parts.append(f"the sweeps {', '.join(sweeps_left)}")
    return [
        "",
        "## Not run for this report",
        "",
        f"This folder does not hold {' and '.join(parts)}, which `scripts/study.sh` also "
        "runs; `cip-bt study --report DIR` adds each to the report once its folder is "
        "there (`variants/NAME`, `sweeps/NAME`).",
    ]
