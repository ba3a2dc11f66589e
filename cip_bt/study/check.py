"""Rerunning a shipped study's programs: does this machine give the same numbers?

``cip-bt study --check DIR`` (:func:`run_check`) draws :data:`CHECK_PER_METHOD` programs
of every method from ``DIR/results.json``, by a generator seeded with the study's seed
and :data:`CHECK_KEY`, runs each again as the job it was, and compares them program by
program (:func:`~cip_bt.study.agreement.compare`):

* the outcome: whether the program succeeded, and each evaluation execution;
* the encodings: every action's thresholds (Eq. 4's raw value and the one used, per
  modality), the entry of every SBP switch (the solution and the step), the split step
  of every decision state (CIP, UIP), the tick of every UIP press.

Integers (outcomes, steps, ticks) must be equal; thresholds within a relative
:data:`~cip_bt.study.agreement.TOLERANCE`. A mismatch means that this machine computed
some number otherwise (another kernel, version or thread count:
:mod:`~cip_bt.study.machine`, whose records of both machines the check sets side by
side) and that the program then took another way: the shipped figures are then one draw
of that user's program, which this machine would replace with another; the study's
statistics stay comparable, its programs one by one do not.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.records import plain
from cip_bt.study.agreement import TOLERANCE, compare, counts, encodings, plain_json
from cip_bt.study.backends import Backend, make_backend
from cip_bt.study.config import StudyConfig
from cip_bt.study.jobs import Job
from cip_bt.study.machine import differences, kernel_settings
from cip_bt.study.runner import run_campaign

CHECK_PER_METHOD = 2
"""Programs of each method a check reruns, unless told otherwise."""
CHECK_KEY = 2023
"""Seeds the draw with the study's seed: the same study always checks the same programs."""

__all__ = ["CHECK_KEY", "CHECK_PER_METHOD", "TOLERANCE", "check_lines", "draw", "run_check"]


def draw(data: Mapping[str, Any], *, per_method: int = CHECK_PER_METHOD) -> list[dict[str, Any]]:
    """The programs of results.json ``data`` a check reruns: ``per_method`` of each method,
    drawn without replacement; in the order of results.json."""
    config = data["config"]
    rng = np.random.default_rng([int(config["seed"]), CHECK_KEY])
    chosen = []
    for method in config["methods"]:
        mine = [i for i, p in enumerate(data["programs"]) if p["method"] == method]
        picks = rng.choice(len(mine), size=min(per_method, len(mine)), replace=False)
        chosen += [mine[int(k)] for k in picks]
    return [data["programs"][i] for i in sorted(chosen)]


def run_check(
    folder: str | Path,
    *,
    per_method: int = CHECK_PER_METHOD,
    backend: Backend | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Rerun the drawn programs of the study in ``folder``; the check's record.

    Raises:
        FileNotFoundError: ``folder`` holds no results.json.
    """
    data = json.loads((Path(folder) / "results.json").read_text())
    config = StudyConfig.from_dict({**data["config"], "workers": None})
    drawn = draw(data, per_method=per_method)
    jobs = [Job(user=p["user"], task=p["task"], method=p["method"], config=config) for p in drawn]
    backend = backend if backend is not None else make_backend("local")
    campaign = run_campaign(jobs, backend=backend, progress=progress)
    shared = data.get("environments", [])
    rows = []
    for shipped, result in zip(drawn, campaign.programs, strict=True):
        rerun = plain_json(plain(result.to_dict()))
        found = compare(encodings(shipped), encodings(rerun))
        before = shipped.get("environment")
        here = rerun.get("environment", {})
        env = shared[before] if isinstance(before, int) and before < len(shared) else {}
        rows.append(
            {
                "user": shipped["user"],
                "task": shipped["task"],
                "method": shipped["method"],
                "agrees": not found,
                "compared": counts(encodings(shipped)),
                "differences": found,
                "environment": differences(env, here) if env else ["not recorded"],
                "kernels": kernel_settings(env) if env else {},
            }
        )
    return {"tolerance": TOLERANCE, "per_method": per_method, "programs": rows}


def check_lines(record: Mapping[str, Any]) -> list[str]:
    """The check's record as lines: one per program, then what differed."""
    lines = []
    for row in record["programs"]:
        counts = ", ".join(f"{n} {k}" for k, n in row["compared"].items() if n)
        verdict = "agrees" if row["agrees"] else "DIFFERS"
        lines.append(
            f"user {row['user']:2d} {row['task']:16s} {row['method']}: {verdict} ({counts})"
        )
        lines += [f"    {line}" for line in row["differences"]]
        if row["environment"]:
            lines.append("    environment: " + "; ".join(row["environment"]))
    agree = sum(row["agrees"] for row in record["programs"])
    lines.append(
        f"{agree} of {len(record['programs'])} programs agree (integers exactly, thresholds "
        f"within a relative {record['tolerance']:g})"
    )
    kernels: dict[str, str] = next(
        (r["kernels"] for r in record["programs"] if r["environment"]), {}
    )
    if kernels and agree < len(record["programs"]):
        settings = " ".join(f"{k}='{v}'" for k, v in kernels.items())
        lines.append(f"the shipped study's kernels, on a CPU that has them: {settings}")
    return lines
