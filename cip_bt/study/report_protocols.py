"""The report's comparison with the paper, protocol by protocol: rates, Cochran's Q,
McNemar between each pair of methods with Holm's adjustment, and what each departure
comes from, in figures.

Programs are paired within one protocol only (the same users, each with every method),
as the paper's tests pair its participants (Sect. 6.1.4). The equal protocol gives every
method the same budget and lets every user check and retry; the paper's protocols
evaluate what one demonstration (SBP: one set), one press or one answered execution
made, with the user absent.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from cip_bt.study.report_outcomes import failures
from cip_bt.study.report_paper import PAPER_MCNEMAR, PAPER_PARTICIPANTS, SIGNIFICANCE
from cip_bt.study.report_sbp import switches
from cip_bt.study.report_text import fmt_p, rate_cell, table
from cip_bt.study.results import StudyResult, first_press
from cip_bt.study.statistics import fewest_discordant

Protocols = Sequence[tuple[str, StudyResult]]
"""The protocols to set side by side: a label and the study that ran it."""


def protocols_section(protocols: Protocols) -> list[str]:
    """Rates and tests of every protocol beside the paper's findings."""
    lines = ["", "## Beside the paper, protocol by protocol (Sect. 6.1.4, 6.5.1)", ""]
    lines.append(
        "Each protocol is tested on its own users: Cochran's Q over the methods, then "
        "exact McNemar between each pair, Holm-adjusted over the task's pairs. Rate "
        "(successful/programs; 95 % Wilson interval in %)."
    )
    rows = []
    for label, result in protocols:
        successes, tests = result.successes(), result.tests()
        for task in result.config.tasks:
            test = tests[task]
            cells = [rate_cell(successes[task][m]) for m in result.config.methods]
            q = f"{test['cochran_q']:.2f} (p {fmt_p(test['p'])})"
            rows.append([task, label, *cells, q])
    methods = list(protocols[0][1].config.methods)
    lines += ["", *table(["task", "protocol", *methods, "Cochran's Q"], rows), ""]
    lines += _pairs_table(protocols)
    return lines + ["", *_h11_note(), "", *_against(protocols), *_between(protocols)]


def _pairs_table(protocols: Protocols) -> list[str]:
    """Per task and pair: the paper's finding, then each protocol's counts and p."""
    first = protocols[0][1]
    rows = []
    for task in first.config.tasks:
        for pair in first.tests()[task]["mcnemar"]:
            cells = []
            for _, result in protocols:
                values = result.tests()[task]["mcnemar"].get(pair)
                cells.append(_cell(pair, values) if values else "-")
            rows.append([task, pair, _paper_said(task, pair), *cells])
    head = ["task", "McNemar", "the paper"]
    head += [f"{label}: only first / only second, p (Holm)" for label, _ in protocols]
    return table(head, rows)


def _cell(pair: str, values: Mapping[str, Any]) -> str:
    a, b = pair.split(" vs ")
    return f"{values[f'only {a}']} / {values[f'only {b}']}, {fmt_p(values['p_holm'])}"


def _paper_said(task: str, pair: str) -> str:
    paper = PAPER_MCNEMAR.get(task, {}).get(pair)
    return f"{_paper_p(paper[0])} ({paper[1]} better)" if paper else "not reported significant"


def _h11_note() -> list[str]:
    return [
        "The paper's text marks H1.1 (CIP programs are more often successful than SBP's) "
        "as not holding for task 1 and holding for task 2, while the significant SBP vs "
        "CIP difference it reports is in task 1, and its explanation (SBP needs the "
        "precise entry point in task 1) also points to task 1. The text contradicts itself; "
        "we read the marks as swapped: H1.1 holds for task 1 (reorientation) and not for "
        "task 2, which is how the table above states the paper's finding.",
    ]


def _paper_p(bound: float) -> str:
    return "p < " + f"{bound:g}".replace("0.", ".", 1)


def _implied(bound: float) -> str:
    """What a significant McNemar difference at ``bound`` says about the paper's rates."""
    count = fewest_discordant(bound)
    return (
        f"{_paper_p(bound)} needs at least {count} of its {PAPER_PARTICIPANTS} participants "
        f"successful with the better method only, so rates at least "
        f"{100 * count / PAPER_PARTICIPANTS:.0f} points apart"
    )


def _against(protocols: Protocols) -> list[str]:
    """Each pairwise finding of the paper beside each protocol's; departures in figures."""
    bounds = sorted({b for pairs in PAPER_MCNEMAR.values() for b, _ in pairs.values()})
    lines = [
        "### Point by point",
        "",
        "What the paper's significant differences imply for its rates (under the exact "
        "McNemar test used here, which puts every discordant pair on one side at best): "
        + "; ".join(_implied(b) for b in reversed(bounds))
        + ". A pair not reported significant fell short of that, by its count or its split.",
        "",
    ]
    first = protocols[0][1]
    for task in first.config.tasks:
        for pair in first.tests()[task]["mcnemar"]:
            said = PAPER_MCNEMAR.get(task, {}).get(pair)
            wording = f"{said[1]} better ({_paper_p(said[0])})" if said else "no difference"
            lines.append(f"- **{task}, {pair}**: the paper: {wording}.")
            for label, result in protocols:
                values = result.tests()[task]["mcnemar"].get(pair)
                if values:
                    lines.append(f"  - {label}: " + point(result, task, pair, values))
    return lines


def point(result: StudyResult, task: str, pair: str, values: Mapping[str, Any]) -> str:
    """One protocol's finding on one pair, against the paper's; a departure's figures."""
    a, b = pair.split(" vs ")
    only_a, only_b = values[f"only {a}"], values[f"only {b}"]
    ours = None
    if values["p_holm"] < SIGNIFICANCE:
        ours = a if only_a > only_b else b
    paper = PAPER_MCNEMAR.get(task, {}).get(pair)
    found = f"{ours} better" if ours else "no significant difference"
    rates = result.success_rates()[task]
    line = (
        f"{found} ({only_a} / {only_b}, Holm p {fmt_p(values['p_holm'])}; "
        f"{100 * rates[a]:.0f} % vs {100 * rates[b]:.0f} %)"
    )
    if (paper[1] if paper else None) == ours:
        return line + ": as the paper."
    return line + ": a departure. " + " ".join(account(result, task, m) for m in (a, b))


def account(result: StudyResult, task: str, method: str) -> str:
    """A method's failures on a task, in figures."""
    programs = [p for p in result.programs if p.task == task and p.method == method]
    reasons = failures(result, task, method)
    failed = sum(not p.success for p in programs)
    text = f"{method} failed {failed} of {len(programs)}"
    if reasons:
        text += " (" + "; ".join(f"{n} x {r}" for r, n in reasons.most_common(3)) + ")"
    if method == "UIP":
        text += "; " + _uip_account(programs)
    if method == "SBP":
        found = [s for p in programs for s in switches(p)]
        holding = sum(s.entry_phase == "holding" for s in found)
        text += f"; {holding} of {len(found)} switches entered a state that holds the object"
    return text + "."


def _uip_account(programs: list[Any]) -> str:
    """How early UIP's first presses came, and what one press alone achieved."""
    firsts = [(p, first_press(p)) for p in programs]
    early = [p for p, f in firsts if f and f.get("early")]
    text = (
        f"{len(early)} first presses came before t_sense, "
        f"{sum(p.success for p in early)} of those programs succeeded"
    )
    single = [(p, f) for p, f in firsts if f and _presses(p) == 1 and p.success]
    text += f"; {len(single)} programs succeeded with their first press alone"
    ahead = [-f["offset_s"] for _, f in single if f.get("early")]
    if ahead:
        text += f", {len(ahead)} of them pressed before t_sense, by at most {max(ahead):.2f} s"
    return text


def _presses(program: Any) -> int:
    return sum(bool(r.get("pressed")) for r in program.details.get("presses", []))


def _between(protocols: Protocols) -> list[str]:
    """The same users under two protocols: who succeeded under one only, and what the
    equal protocol's checks and retries did for them."""
    if len(protocols) < 2:
        return []
    (label_a, a), (label_b, b) = protocols[0], protocols[1]
    lines = [
        "",
        f"### Between the protocols: {label_a} and {label_b}",
        "",
        "The same users (by their number) under both; only first / only second counts "
        "users whose program succeeded under one protocol only; interactions are answers "
        "(CIP), presses (UIP) and replaced solutions (SBP) while programming.",
        "",
    ]
    rows = []
    for task in b.config.tasks:
        for method in b.config.methods:
            one = {p.user: p for p in a.programs if (p.task, p.method) == (task, method)}
            two = {p.user: p for p in b.programs if (p.task, p.method) == (task, method)}
            users = sorted(set(one) & set(two))
            if not users:
                continue
            only_a = [u for u in users if one[u].success and not two[u].success]
            only_b = [u for u in users if two[u].success and not one[u].success]
            extra = [one[u].interactions - two[u].interactions for u in only_a]
            mean = f"{sum(extra) / len(extra):+.1f}" if extra else "-"
            rows.append([task, method, len(users), len(only_a), len(only_b), mean])
    head = ["task", "method", "users", "only first", "only second", "their extra interactions"]
    return lines + table(head, rows)
