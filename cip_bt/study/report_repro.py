"""The report's sections on reproducing the study and on its size: what the workers
computed with, what a rerun elsewhere found (``cip-bt study --check``), and how wide the
intervals are at the paper's number of participants and at three times it."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

from cip_bt.study.agreement import compare, encodings
from cip_bt.study.report_text import table
from cip_bt.study.results import StudyResult
from cip_bt.study.statistics import wilson

WIDTH_RATES = (0.5, 0.8, 0.95)
"""The success rates at which the report gives the Wilson intervals' widths."""


def environment_section(result: StudyResult, check: Mapping[str, Any] | None) -> list[str]:
    """What the study's workers computed with, what is pinned, and the check's rerun."""
    found = Counter(_key(p.environment) for p in result.programs if p.environment)
    lines = [
        "",
        "## Reproducing the study",
        "",
        "Every program runs in a world of its own, seeded from the study's seed, the user "
        "and the task alone, so on one machine the same seeds give the same results.json "
        "on every backend (local processes, Ray). On another machine three things can make "
        "the same arithmetic round otherwise, and DTW's warping path, k-means' first "
        "assignment, a contact in the physics and a threshold crossed each turn a last-bit "
        "difference into a different program:",
        "",
        "- **threads** (how BLAS and OpenMP split a sum): pinned; every job runs on one "
        "BLAS and one OpenMP thread (threadpoolctl), and every worker starts with "
        "OMP_NUM_THREADS, OPENBLAS_NUM_THREADS and MKL_NUM_THREADS at 1;",
        "- **kernels** (OpenBLAS picks them for the CPU it finds, numpy dispatches to the "
        "SIMD extensions the CPU has): recorded, not pinned, as a library picks them when "
        "it loads; OPENBLAS_CORETYPE and NPY_DISABLE_CPU_FEATURES set before cip-bt starts "
        "choose them, on a CPU that has the shipped study's;",
        "- **versions** of numpy, scipy, scikit-learn, PyBullet and Python: recorded.",
        "",
    ]
    if not found:
        return lines + ["This study's results.json records no environment."]
    lines.append(f"This study's programs ran in {len(found)} distinct environment(s):")
    lines.append("")
    for key, count in found.most_common():
        lines.append(f"- {count} programs: {key}")
    return lines + _check_lines(check)


def _key(record: Mapping[str, Any]) -> str:
    """An environment record in one line."""
    packages = ", ".join(f"{k} {v}" for k, v in record.get("packages", {}).items())
    kernels = sorted(
        {f"{lib['internal_api']} {lib.get('architecture', '')}".strip()
         for lib in record.get("libraries", [])}
    )
    threads = sorted({lib.get("num_threads") for lib in record.get("libraries", [])} - {None})
    simd = " ".join(record.get("numpy_simd", {}).get("dispatched", [])) or "none"
    knobs = ", ".join(f"{k}={v}" for k, v in record.get("knobs", {}).items()) or "none set"
    return (
        f"Python {record.get('python')} on {record.get('platform')}; {packages}; "
        f"libraries {', '.join(kernels)}, {'/'.join(threads)} thread(s); numpy dispatching "
        f"to {simd}; kernel variables {knobs}"
    )


def _check_lines(check: Mapping[str, Any] | None) -> list[str]:
    """The rerun of ``cip-bt study --check``, program by program."""
    lines = [
        "",
        "`cip-bt study --check DIR` reruns a sample of a study's programs (2 per method "
        "unless told otherwise, drawn by a generator seeded with the study's seed) and "
        "compares each with results.json: its outcome and its encodings (every threshold, "
        "raw and used, within a relative 1e-6; every SBP entry, decision-state step and "
        "press tick exactly). It exits with 1 when any program differs. A mismatch means "
        "that the machine computed some number otherwise (the environments of both are "
        "set side by side) and the program then took another way: the shipped figures are "
        "one draw of that user's program, which the other machine replaces with another, "
        "so the study's statistics stay comparable while its programs one by one do not.",
    ]
    if not check:
        return lines
    rows = []
    for row in check["programs"]:
        counts = ", ".join(f"{n} {k}" for k, n in row["compared"].items() if n)
        rows.append(
            [
                row["user"],
                row["task"],
                row["method"],
                "yes" if row["agrees"] else "no: " + "; ".join(row["differences"]),
                counts,
                "; ".join(row["environment"]) or "the same",
            ]
        )
    agree = sum(r["agrees"] for r in check["programs"])
    head = ["user", "task", "method", "agrees", "compared", "environment against the shipped"]
    return lines + [
        "",
        f"The shipped check (check.json): {agree} of {len(rows)} programs agree; "
        f"{check.get('wall_time_s', 0) / 60:.0f} min.",
        "",
        *table(head, rows),
    ]


def size_section(results: Sequence[tuple[str, StudyResult]]) -> list[str]:
    """Interval widths at the paper's 21 participants and at 63; what each study cost."""
    lines = [
        "",
        "## How many users",
        "",
        "The 95 % Wilson interval of a success rate, its width in points (and its "
        "bounds), at the paper's 21 participants and at three times as many (simulated "
        "users cost the same per program, whatever their number):",
        "",
    ]
    rows = []
    for rate in WIDTH_RATES:
        cells = []
        for n in (21, 63):
            k = round(rate * n)
            low, high = wilson(k, n)
            cells.append(f"{k}/{n}: {100 * (high - low):.0f} ({100 * low:.0f}-{100 * high:.0f})")
        rows.append([f"{100 * rate:.0f} %", *cells])
    lines += table(["rate", "21 users", "63 users"], rows)
    lines.append("")
    for label, result in results:
        lines.append(f"- {label}: " + _cost(result) + ".")
    papers = [r for _, r in results if r.config.protocol == "paper"]
    if len(papers) > 1:
        lines += replication_lines(papers[0], papers[-1], label="The 63-user run")
    if not any(result.config.users >= 63 for _, result in results):
        lines.append("- " + _projection(results[-1][1], users=63))
    return lines


def _per_program(result: StudyResult) -> float:
    seconds = [p.seconds for p in result.programs]
    return sum(seconds) / len(seconds) if seconds else 0.0


def _cost(result: StudyResult) -> str:
    workers = result.config.workers
    return (
        f"{len(result.programs)} programs, {_per_program(result):.0f} s of a worker per "
        f"program on average, {result.seconds / 60:.0f} min of wall time"
        + (f" on {workers} workers" if workers else "")
    )


def _projection(result: StudyResult, *, users: int) -> str:
    """What the same study with ``users`` users would take, at its cost per program."""
    config = result.config
    programs = users * len(config.tasks) * len(config.methods)
    workers = config.workers or 1
    minutes = programs * _per_program(result) / workers / 60
    return (
        f"{users} users under the {config.protocol} protocol were not run: {programs} "
        f"programs at {_per_program(result):.0f} s each on {workers} workers would take "
        f"about {minutes:.0f} min."
    )


def replication_lines(first: StudyResult, again: StudyResult, *, label: str) -> list[str]:
    """Whether the programs of the users two runs share agree (the check's comparison)."""
    theirs = {(p.user, p.task, p.method): p for p in again.programs}
    pairs = [(p, theirs[k]) for p in first.programs if (k := (p.user, p.task, p.method)) in theirs]
    if not pairs:
        return []
    differing = [
        a for a, b in pairs if compare(encodings(a.to_dict()), encodings(b.to_dict()))
    ]
    return [
        "",
        f"{label}: its programs of the users both ran agree with the other run's in "
        f"{len(pairs) - len(differing)} of {len(pairs)} (outcomes and encodings, as the "
        "check compares them): the same seeds, another campaign, the same programs"
        + ("." if not differing else f"; differing: {_names(differing)}."),
    ]


def _names(programs: list[Any]) -> str:
    return ", ".join(f"user {p.user} {p.task} {p.method}" for p in programs[:5])
