"""The conveyor experiment (``cip-bt conveyor``): keep working while the question waits.

1. A scripted user demonstrates box sorting once, with the nominal box (wide, light),
   in the conveyor's teaching mode; the robot repeats; s1 is encoded.
2. Unattended shifts: the belt brings parts of all four conditions, one per takt,
   whatever the robot does. The same shift runs under ``hold`` (CIP as published: the
   robot stands until someone comes, :data:`~cip_bt.conveyor.cell.OPERATOR_S` later)
   and under ``reject`` (the part goes to the reject tray, the robot takes the next).
   Every anomaly is a question in that shift's inbox.
3. The user answers each inbox later (:func:`~cip_bt.teaching.later.clear_inbox`): one
   answer per situation, the world restored from each question's snapshot, each
   answered situation checked by running it again.
4. A new shift, with other parts, under each policy with the graph its inbox taught.

Everything is seeded: the same seed gives the same figures.
"""

from __future__ import annotations

import copy
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cip_bt.atomic import write_atomically
from cip_bt.conveyor.cell import OPERATOR_S, ShiftResult, run_shift, schedule_of
from cip_bt.graph import TaskGraph
from cip_bt.inbox import Inbox, group_questions, save_inbox
from cip_bt.policies import NamedPose, TaskPolicies, write_policies
from cip_bt.records import plain
from cip_bt.teaching import CipSession, ScriptedTeacher
from cip_bt.teaching.later import Clearing, clear_inbox

SCENE = "conveyor"
POLICIES = ("hold", "reject")
"""The policies compared."""
PARTS = 10
"""Parts per shift by default."""


@dataclass
class PolicyRun:
    """One policy's way through the experiment.

    Attributes:
        before: the shift with the first graph.
        groups: how many situations its questions were about (groups), as first asked.
        clearing: what answering its inbox took.
        after: the new shift with the graph its inbox taught.
        graph: that graph.
        inbox: its inbox, every question closed or still open.
        asked: its inbox as the first shift left it, every question open.
    """

    before: ShiftResult
    groups: int
    clearing: Clearing
    after: ShiftResult
    graph: TaskGraph
    inbox: Inbox
    asked: Inbox


@dataclass
class ConveyorResult:
    """What the experiment did.

    Attributes:
        first: the graph of the one demonstration.
        runs: per policy, its shifts and its inbox's answering.
        parts: parts per shift.
        operator_s: how long an operator took to come under hold [s].
        seed: the experiment's seed.
        seconds: its wall time.
        files: what was written, by kind.
    """

    first: TaskGraph
    runs: dict[str, PolicyRun]
    parts: int
    operator_s: float
    seed: int
    seconds: float = 0.0
    files: dict[str, list[str]] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """The figures of ``summary.json``."""
        return plain({
            "scene": SCENE, "parts": self.parts, "operator_s": self.operator_s,
            "seed": self.seed,
            "policies": {
                name: {"before": run.before.to_dict(), "groups": run.groups,
                       "clearing": run.clearing.to_dict(), "after": run.after.to_dict(),
                       "revision": run.graph.revision, "inbox": run.inbox.counts()}
                for name, run in self.runs.items()
            },
            "wall_time_s": round(self.seconds, 2),
        })


def policies_for(policy: str, poses: dict[str, tuple[float, float, float]]) -> TaskPolicies:
    """The task's policies: ``policy`` for every action, the scene's named poses."""
    return TaskPolicies(default=policy, poses={k: NamedPose(v) for k, v in poses.items()},
                        retreat_to="safe", reject_to="reject")


def run_conveyor(
    *,
    seed: int = 0,
    parts: int = PARTS,
    operator_s: float = OPERATOR_S,
    out: str | Path | None = None,
    echo: Callable[[str], None] | None = print,
) -> ConveyorResult:
    """Run the experiment (see the module); write its results into ``out`` if given."""
    from cip_bt.sim import make_world

    started = time.perf_counter()
    say = echo or (lambda text: None)
    with make_world(SCENE, seed=seed) as world:
        session = CipSession(world, ScriptedTeacher(seed=seed), seed=seed, task_name=SCENE,
                             echo=echo)
        nominal = world.conditions[0]
        say(f"== teaching: the user demonstrates once, with the {nominal} box")
        first = session.teach(nominal)
        poses = world.scene_object().named_poses()  # type: ignore[attr-defined]
        shift = schedule_of(world.conditions, parts=parts, seed=seed)
        again = schedule_of(world.conditions, parts=parts, seed=seed + 1)
        say(f"== the line: {parts} parts, "
            f"{', '.join(sorted({c for c, _ in shift}))}, one every "
            f"{world.scene_object().period:g} s")  # type: ignore[attr-defined]
        runs = {
            policy: _policy_run(world, session, first, policies_for(policy, poses), shift,
                                again, operator_s, say)
            for policy in POLICIES
        }
    result = ConveyorResult(first, runs, parts, operator_s, seed,
                            seconds=time.perf_counter() - started)
    for line in figures_table(result):
        say(line)
    if out is not None:
        result.files = write_outputs(result, Path(out))
        say(f"== wrote {sum(len(v) for v in result.files.values())} files into {out}")
    return result


def _policy_run(world: Any, session: CipSession, first: TaskGraph, policies: TaskPolicies,
                shift: list, again: list, operator_s: float,
                say: Callable[[str], None]) -> PolicyRun:
    """One policy: the shift, its inbox answered, the new shift."""
    name = policies.default
    graph = copy_graph(first)
    inbox = Inbox(graph.name)
    say(f"== shift under {name}: nobody answers")
    before = run_shift(world, graph, schedule=shift, policies=policies, inbox=inbox,
                       operator_s=operator_s, echo=say)
    say(f"  {_shift_line(before)}")
    asked = Inbox(inbox.graph, list(inbox), next_id=inbox.next_id)
    groups = len(group_questions(graph, inbox.open()).groups)
    say(f"== the user answers the {name} shift's inbox: {len(inbox.open())} questions, "
        f"{groups} situations")
    # the same user, as they were after the first demonstration, for each inbox
    teacher = copy.deepcopy(session.teacher)
    answering = CipSession(world, teacher, seed=session.seed, task_name=first.name, echo=say)
    answering.resume(graph)
    clearing = clear_inbox(answering, inbox)
    for answered in clearing.answers:
        say(f"  answered {answered.describe()}")
    say(f"== a new shift under {name}, graph revision {graph.revision}")
    after = run_shift(world, graph, schedule=again, policies=policies, inbox=inbox,
                      operator_s=operator_s, echo=say)
    say(f"  {_shift_line(after)}")
    return PolicyRun(before, groups, clearing, after, graph, inbox, asked)


def _shift_line(result: ShiftResult) -> str:
    c = result.counts
    return (f"{c['sorted']} sorted, {c['rejected']} rejected, {c['dropped']} dropped, "
            f"{c['lost']} lost of {result.parts}; {len(result.questions)} questions; "
            f"{result.seconds:.0f} s")


def copy_graph(graph: TaskGraph) -> TaskGraph:
    """An independent copy of ``graph`` (its parts are immutable and shared)."""
    parts = graph.to_parts()
    return TaskGraph(parts.nodes, parts.actions, name=parts.name,
                     parameters=parts.parameters, revision=parts.revision, edits=parts.edits)


def figures_table(result: ConveyorResult) -> list[str]:
    """The figures, one line each, the policies side by side."""
    runs = result.runs
    head = f"{'':40s}" + "".join(f"{name:>10s}" for name in runs)

    def row(label: str, values: list[Any]) -> str:
        return f"  {label:38s}" + "".join(f"{v:>10}" for v in values)

    def shift_rows(pick: Callable[[PolicyRun], ShiftResult]) -> list[str]:
        return [
            row("parts sorted", [pick(r).counts["sorted"] for r in runs.values()]),
            row("parts rejected", [pick(r).counts["rejected"] for r in runs.values()]),
            row("parts dropped", [pick(r).counts["dropped"] for r in runs.values()]),
            row("parts lost", [pick(r).counts["lost"] for r in runs.values()]),
            row("sorted per minute", [f"{pick(r).per_minute:.2f}" for r in runs.values()]),
            row("questions asked", [len(pick(r).questions) for r in runs.values()]),
            row("robot held at an anomaly [s]", [f"{pick(r).held_s:.0f}" for r in runs.values()]),
            row("safety events", [pick(r).safety_events for r in runs.values()]),
        ]

    c = [r.clearing for r in runs.values()]
    return [
        f"== figures: {result.parts} parts a shift, seed {result.seed}; under hold an "
        f"operator comes {result.operator_s:g} s after the robot stops",
        head,
        "before the inbox is answered",
        *shift_rows(lambda r: r.before),
        row("situations (groups of questions)", [r.groups for r in runs.values()]),
        "answering the inbox",
        row("answers", [len(x.answers) for x in c]),
        row("questions closed by a group's answer", [sum(len(a.closed) for a in x.answers)
                                                      for x in c]),
        row("questions dismissed (known by then)", [len(x.dismissed) for x in c]),
        row("demonstrations", [x.demonstrations for x in c]),
        row("checks (questions they asked)", [f"{x.checks} ({len(x.asked)})" for x in c]),
        row("time to clear [s simulated]", [f"{x.ticks / 50.0:.0f}" for x in c]),
        "after the inbox is answered (a new shift, other parts)",
        *shift_rows(lambda r: r.after),
    ]


def write_outputs(result: ConveyorResult, out: Path) -> dict[str, list[str]]:
    """Per policy two graph folders, each with its policies and inbox: ``before`` (the
    one demonstration, the first shift's questions open: answer them yourself with
    ``cip-bt inbox``) and ``after`` (as the inbox taught it); summary.json."""
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, list[str]] = {"graphs": []}
    for name, run in result.runs.items():
        for stage, graph, inbox in (("before", result.first, run.asked),
                                    ("after", run.graph, run.inbox)):
            folder = out / name / stage
            graph.save(folder)
            write_policies(folder, _saved_policies(name))
            save_inbox(inbox, folder)
            files["graphs"].append(str(folder))
    summary = out / "summary.json"
    write_atomically(summary, (json.dumps(result.summary(), indent=2) + "\n").encode())
    files["summary"] = [str(summary)]
    return files


def _saved_policies(name: str) -> TaskPolicies:
    from cip_bt.sim.conveyor import ConveyorSorting

    return policies_for(name, ConveyorSorting().named_poses())
