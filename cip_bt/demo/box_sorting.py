"""The box-sorting experiment of Sect. 5 in simulation: the main demo of cip_bt.

A scripted user teaches the robot to sort boxes by geometry, ignoring their weight:

1. the user demonstrates once with a wide light box; the robot repeats; s1 is encoded;
2. with a wide heavy box the robot senses an unexpected f_z (a wrench anomaly); the
   box is of a known geometry, so the user lets the robot finish (auto-refine) and s1's
   f_z band widens (Fig. 6g);
3. with a small box the robot senses the fingers closing further (a gripper anomaly);
   the user demonstrates a new action placing it at its own spot; a decision state is
   inserted at the grasp (Fig. 6i-j);
4. teaching goes on over all four conditions until a whole round has no anomaly;
5. a final evaluation runs every condition with fresh placements, learning nothing.

:func:`run_demo` returns the figures and writes the graph, pictures, plots and a summary.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.demo.plots import plot_action, plot_execution
from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.records import plain
from cip_bt.render import render_task_graph, render_tree
from cip_bt.state import DIMENSION_NAMES, held_steps
from cip_bt.teaching import CipSession, Execution, ScriptedTeacher

SCENE = "box-sorting"
CONDITIONS = ("wide-light", "wide-heavy", "small-light", "small-heavy")
"""The four boxes of the experiment."""
TEACHING_ORDER = ("wide-heavy", "small-light", "small-heavy", "wide-light")
"""The order boxes arrive in while teaching, after the first demonstration (wide-light)."""

_FZ = DIMENSION_NAMES.index("fz")


@dataclass
class DemoResult:
    """What the demo did.

    Attributes:
        graph: the final task graph.
        session: the teaching session (log, executions, anomalies).
        evaluation: the final evaluation, one execution per condition and repeat.
        first: the first action as first encoded, before any refinement.
        rounds: teaching rounds until one had no anomaly.
        seconds: wall time of the whole demo.
        files: what was written, by kind.
    """

    graph: TaskGraph
    session: CipSession
    evaluation: list[Execution]
    first: ActionModel
    rounds: int
    seconds: float
    files: dict[str, list[str]] = field(default_factory=dict)

    def sigma_fz(self) -> dict[str, float]:
        """sigma of f_z while the box is held: first encoding against the final actions."""
        out = {"s1 as first encoded": _held_sigma_fz(self.first)}
        for name, action in self.graph.actions.items():
            value = _held_sigma_fz(action.model)
            if value is not None:
                out[name] = value
        return out

    def summary(self) -> dict[str, Any]:
        """The figures of ``summary.json``."""
        by_condition: dict[str, dict[str, Any]] = {}
        for execution in self.evaluation:
            entry = by_condition.setdefault(
                execution.condition, {"runs": 0, "successes": 0, "anomalies": []}
            )
            entry["runs"] += 1
            entry["successes"] += int(execution.success)
            if execution.anomaly is not None:
                entry["anomalies"].append(execution.anomaly.to_dict())
            entry["path"] = execution.path
        return {
            "scene": SCENE,
            "final_evaluation": by_condition,
            "all_succeeded": all(e.success and e.anomaly is None for e in self.evaluation),
            "demonstrations_asked": self.session.log.count("demonstration"),
            "teaching_rounds": self.rounds,
            "interactions": self.session.summary(),
            "decision_states": [node.to_dict() for node in self.graph.decisions],
            "actions": {
                name: {"n_steps": a.n_steps, "trials": len(a.model.trials), "origin": a.origin}
                for name, a in self.graph.actions.items()
            },
            "sigma_fz_held": self.sigma_fz(),
            "wall_time_s": round(self.seconds, 2),
            "log": self.session.log.to_dicts(),
        }


def _held_sigma_fz(model: ActionModel) -> float | None:
    """The median sigma of f_z over the steps where the action holds a box (Fig. 6g).

    The median stands for the carrying; the grasp and the release add short peaks.
    """
    held = held_steps(model.mean)
    if len(held) == 0:
        return None
    return float(np.median(model.std[held, _FZ]))


def run_demo(
    *,
    out: str | Path | None = None,
    seed: int = 0,
    gui: bool = False,
    echo: Callable[[str], None] | None = print,
    evaluation_repeats: int = 1,
) -> DemoResult:
    """Run the box-sorting experiment; write its results into ``out`` if given."""
    from cip_bt.sim import make_world

    start = time.perf_counter()
    say = echo or (lambda text: None)
    with make_world(SCENE, condition=CONDITIONS[0], seed=seed, gui=gui) as world:
        world.realtime = gui
        teacher = ScriptedTeacher(seed=seed)
        session = CipSession(world, teacher, seed=seed, task_name=SCENE, echo=echo)
        say(f"== teaching: the user demonstrates with the {CONDITIONS[0]} box")
        graph = session.teach(CONDITIONS[0])
        first = graph.action("s1").model
        say(f"== executions: boxes arrive as {', '.join(TEACHING_ORDER)}, until none surprises")
        rounds = session.teach_until_clean(TEACHING_ORDER)
        say(f"== final evaluation: every box once more, {evaluation_repeats} time(s), no learning")
        evaluation = session.evaluate(CONDITIONS, repeats=evaluation_repeats)
    result = DemoResult(
        graph=graph,
        session=session,
        evaluation=evaluation,
        first=first,
        rounds=rounds,
        seconds=time.perf_counter() - start,
    )
    say("== learned task")
    say(graph.summary())
    for name, value in result.sigma_fz().items():
        say(f"  sigma f_z while holding, {name}: {value:.2f} N")
    if out is not None:
        result.files = write_outputs(result, Path(out))
        say(f"== wrote {sum(len(v) for v in result.files.values())} files into {out}")
    return result


def write_outputs(result: DemoResult, out: Path) -> dict[str, list[str]]:
    """The graph, pictures of graph and tree, plots and summary.json, into ``out``."""
    from cip_bt.task_tree import TaskTree
    from cip_bt.testing import FakeRobot

    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, list[str]] = {}
    result.graph.save(out / "graph")
    files["graph"] = [str(out / "graph" / n) for n in ("graph.yaml", "models.npz")]
    pictures = render_task_graph(result.graph, out / "task_graph")
    first = result.graph.action(result.graph.outgoing(result.graph.start.id)[0].name)
    tree = TaskTree(result.graph, FakeRobot(initial=first.model.mean[0]), namespace="/render")
    pictures += render_tree(tree, out / "behaviour_tree")
    files["pictures"] = [str(p) for p in pictures]
    plots = [
        plot_action(
            result.first,
            out / "plots" / "action_s1_first.png",
            title="s1 as first encoded (Fig. 6b)",
        )
    ]
    for name, action in result.graph.actions.items():
        plots.append(
            plot_action(
                action.model,
                out / "plots" / f"action_{name}.png",
                title=f"{name}: {len(action.model.trials)} trials",
            )
        )
    for k, (anomaly, model) in enumerate(result.session.anomalies, start=1):
        plots.append(
            plot_execution(
                model,
                anomaly,
                out / "plots" / f"anomaly_{k}_{anomaly.action}_{anomaly.modality}.png",
            )
        )
    files["plots"] = [str(p) for p in plots]
    summary = out / "summary.json"
    summary.write_text(json.dumps(plain(result.summary()), indent=2) + "\n")
    files["summary"] = [str(summary)]
    return files
