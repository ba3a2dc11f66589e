"""Sweeps: one parameter of the study varied, the success rates measured at each value.

``cip-bt study --sweep NAME`` runs :func:`run_sweep` and writes ``sweep.json`` (for
each value, per task and method: successful programs, programs, rate and 95 % Wilson
interval), ``sweep.png`` and ``sweep.md``. Each sweep runs only the methods it concerns,
with fewer users than the default study (:data:`SWEEP_USERS`) and fewer evaluation
executions (:data:`SWEEP_EXECUTIONS`); the same users at every value (paired).

* ``uip-press``: UIP with every press imposed at t_sense plus an offset from -1.5 s to
  +1 s, one press and nothing else (the paper's protocol), so the curve shows what a
  press at that time gives, without retries mixed in;
* ``uip-belief``: UIP against the share of users who believe the robot can tell the
  conditions apart as soon as they can see them (the other beliefs sharing the rest
  equally), from none to all; the paper's protocol. Each point also counts the first
  presses before the fingers closed and before t_sense;
* ``sbp-timeout``: SBP against how long a switch may take to reach its entry state,
  fixed times and the default (the duration of the solution entered); the paper's
  protocol;
* ``sbp-floor``: SBP against the scale of the noise floor its solutions are encoded
  with (the floor sets how wide the confidence bound of a step with little spread is,
  and so the Mahalanobis entry point); the paper's protocol (no checking), so that the
  entry points alone decide;
* ``sbp-spacing``: SBP on contact-sorting against the distance between its two
  targets (how near the alternative's states lie); the paper's protocol;
* ``turn``: all three methods on reorientation, every user turning the block at one
  moment (while lifting, while carrying, just before placing); the equal protocol;
* ``cip-e``, ``cip-alpha``: CIP against e (the run length of an anomaly, Sect. 4.2) and
  alpha (where the decision state goes, Eq. 5); the equal protocol.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from cip_bt.records import plain
from cip_bt.study.backends import Backend, make_backend
from cip_bt.study.config import METHODS, TASKS, StudyConfig
from cip_bt.study.jobs import jobs_for
from cip_bt.study.results import ProgramResult, StudyResult, before_close, first_press
from cip_bt.study.runner import Campaign, run_campaign

SWEEP_USERS = 10
"""Users of a sweep, unless told otherwise."""
SWEEP_EXECUTIONS = 3
"""Evaluation executions per condition in a sweep, unless told otherwise."""


@dataclass(frozen=True)
class Sweep:
    """One sweep: the study setting it varies, its values, and what it runs.

    Attributes:
        name: the sweep's name on the command line.
        setting: the :class:`StudyConfig` field varied, or ``fixed:<user parameter>``.
        values: the values, in order.
        methods: the methods it runs.
        tasks: the tasks it runs.
        protocol: the protocol it runs.
        label: the axis label of the plot.
        none_label: how the value None is shown (the setting's default).
    """

    name: str
    setting: str
    values: tuple[Any, ...]
    methods: tuple[str, ...]
    tasks: tuple[str, ...]
    protocol: str
    label: str
    none_label: str = "default"

    def config(self, base: StudyConfig, value: Any) -> StudyConfig:
        """``base`` with this sweep's methods, tasks, protocol, and its setting at ``value``."""
        config = replace(base, methods=self.methods, tasks=self.tasks, protocol=self.protocol)
        if self.setting.startswith("fixed:"):
            name = self.setting.split(":", 1)[1]
            return replace(config, fixed=(*config.fixed, (name, value)))
        return replace(config, **{self.setting: value})


SWEEPS: dict[str, Sweep] = {
    s.name: s
    for s in (
        Sweep(
            "uip-press",
            "press_offset",
            (-1.5, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0),
            ("UIP",),
            TASKS,
            "paper",
            "press offset to t_sense [s]",
        ),
        Sweep(
            "uip-belief",
            "sight_share",
            (0.0, 0.25, 0.5, 0.75, 1.0),
            ("UIP",),
            TASKS,
            "paper",
            "share of users who believe the robot tells what they see",
        ),
        Sweep(
            "sbp-timeout",
            "sbp_timeout",
            (1.0, 2.0, 3.0, 6.0, None),
            ("SBP",),
            TASKS,
            "paper",
            "time a switch may take to reach its entry [s]",
            none_label="the solution's duration",
        ),
        Sweep(
            "sbp-floor",
            "sbp_noise_floor_scale",
            (0.25, 0.5, 1.0, 2.0, 4.0),
            ("SBP",),
            TASKS,
            "paper",
            "noise-floor scale",
        ),
        Sweep(
            "sbp-spacing",
            "spacing",
            (0.08, 0.11, 0.14, 0.20, 0.26),
            ("SBP",),
            ("contact-sorting",),
            "paper",
            "distance between the targets [m]",
        ),
        Sweep(
            "turn",
            "fixed:turn",
            ("lift", "carry", "place"),
            METHODS,
            ("reorientation",),
            "equal",
            "when the users turn the block",
        ),
        Sweep("cip-e", "consecutive", (15, 30, 45), ("CIP",), TASKS, "equal", "e [steps]"),
        Sweep("cip-alpha", "alpha", (1 / 6, 1 / 3, 2 / 3), ("CIP",), TASKS, "equal", "alpha"),
    )
}
"""Every sweep by name."""


def run_sweep(
    name: str,
    *,
    base: StudyConfig,
    out: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
    values: tuple[Any, ...] | None = None,
    backend: Backend | None = None,
) -> dict[str, Any]:
    """Run the sweep ``name`` from ``base`` (its users, executions, seed, workers).

    All values run in one campaign on ``backend`` (``base.workers`` local processes by
    default); ``values`` replaces the sweep's own (for a quick check). With ``out`` it
    writes sweep.json, sweep.png, sweep.md and campaign.json there. Returns the
    sweep.json contents.

    Raises:
        ValueError: an unknown sweep name.
    """
    import time

    if name not in SWEEPS:
        raise ValueError(f"unknown sweep {name!r}; valid: {', '.join(SWEEPS)}")
    sweep = SWEEPS[name]
    if values is not None:
        sweep = replace(sweep, values=tuple(values))
    started = time.perf_counter()
    configs = [sweep.config(base, value) for value in sweep.values]
    jobs = [job for config in configs for job in jobs_for(config)]
    backend = backend if backend is not None else make_backend("local", workers=base.workers)
    campaign = run_campaign(jobs, backend=backend, progress=progress)
    programs = campaign.programs
    points, start = [], 0
    for value, config in zip(sweep.values, configs, strict=True):
        count = len(jobs_for(config))
        points.append(_point(value, config, programs[start : start + count]))
        start += count
    data = plain(
        {
            "name": sweep.name,
            "setting": sweep.setting,
            "label": sweep.label,
            "protocol": sweep.protocol,
            "none_label": sweep.none_label,
            "users": base.users,
            "executions": base.executions,
            "seed": base.seed,
            "wall_time_s": time.perf_counter() - started,
            "points": points,
        }
    )
    if out is not None:
        write_sweep(data, Path(out), campaign)
    return data


def _point(value: Any, config: StudyConfig, programs: list[ProgramResult]) -> dict[str, Any]:
    """One value of a sweep: the successes per task and method, and UIP's offsets."""
    result = StudyResult(config=config, programs=programs, seconds=0.0)
    point: dict[str, Any] = {"value": value, "successes": result.successes()}
    offsets = [
        r["offset_s"]
        for p in programs
        for r in p.details.get("presses", [])
        if r.get("offset_s") is not None
    ]
    if offsets:
        point["press_offsets_s"] = offsets
        point["first_presses"] = _first_presses(programs)
    errors = [p.error for p in programs if p.error]
    if errors:
        point["errors"] = errors
    return point


def _first_presses(programs: list[ProgramResult]) -> dict[str, dict[str, int]]:
    """Per task: UIP's first presses, those before the fingers closed, before t_sense."""
    out: dict[str, dict[str, int]] = {}
    for program in programs:
        first = first_press(program)
        if first is None:
            continue
        counts = out.setdefault(program.task, {"n": 0, "before_close": 0, "before_t_sense": 0})
        counts["n"] += 1
        counts["before_close"] += int(before_close(first))
        counts["before_t_sense"] += int(bool(first.get("early")))
    return out


def write_sweep(data: dict[str, Any], out: Path, campaign: Campaign | None = None) -> None:
    """sweep.json, sweep.png and sweep.md into ``out``; campaign.json if given."""
    from cip_bt.study.plots import plot_sweep
    from cip_bt.study.report_extras import sweep_table

    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.json").write_text(json.dumps(data, indent=2) + "\n")
    plot_sweep(data, out / "sweep.png")
    (out / "sweep.md").write_text("\n".join(sweep_table(data)) + "\n")
    if campaign is not None:
        campaign.write(out)
