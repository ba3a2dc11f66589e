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
With ``scene`` it runs the other demos of :data:`~cip_bt.demo.plans.PLANS` the same way:
``box-sorting-3`` (three box widths, one decision state with three branches),
``late-part`` (a loop back with a retry limit, through a merge node) and
``colour-sorting`` (boxes told apart by the camera alone: a decision on vision; the demo
also shows what each modality sees of the conditions, :mod:`cip_bt.demo.modalities`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.demo.modalities import TellsApart, camera_views, tells_apart
from cip_bt.demo.plans import PLANS, DemoPlan
from cip_bt.demo.plots import plot_action, plot_camera_views, plot_execution, plot_ratio_runs
from cip_bt.graph import TaskGraph, saved_files
from cip_bt.learning import ActionModel
from cip_bt.records import plain
from cip_bt.render import render_task_graph, render_tree
from cip_bt.state import DIMENSION_NAMES, held_steps
from cip_bt.teaching import CipSession, Execution, ScriptedTeacher

SCENE = "box-sorting"
CONDITIONS = PLANS[SCENE].conditions
"""The four boxes of the experiment."""
TEACHING_ORDER = PLANS[SCENE].teaching_order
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
        plan: the demo that ran (box-sorting unless another was asked for).
        apart: the first action run unmonitored in every condition (plans that ask).
        views: the camera's frame of each condition (worlds with a camera).
    """

    graph: TaskGraph
    session: CipSession
    evaluation: list[Execution]
    first: ActionModel
    rounds: int
    seconds: float
    files: dict[str, list[str]] = field(default_factory=dict)
    plan: DemoPlan = PLANS[SCENE]
    apart: TellsApart | None = None
    views: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def sigma_fz(self) -> dict[str, float]:
        """sigma of f_z while the box is held: first encoding against the final actions
        (the actions that never hold one left out)."""
        models = {"s1 as first encoded": self.first}
        models.update((name, action.model) for name, action in self.graph.actions.items())
        out = {}
        for name, model in models.items():
            value = _held_sigma_fz(model)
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
            "scene": self.plan.scene,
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
            **self._shapes(),
            **({"tells_apart": self.apart.to_dict()} if self.apart is not None else {}),
            "sigma_fz_held": self.sigma_fz(),
            "wall_time_s": round(self.seconds, 2),
            "log": self.session.log.to_dicts(),
        }

    def _shapes(self) -> dict[str, Any]:
        """The merge nodes and back edges of the graph, for graphs that have any."""
        out: dict[str, Any] = {}
        if self.graph.merges:
            out["merge_nodes"] = [node.to_dict() for node in self.graph.merges]
        if self.graph.back_edges:
            out["back_edges"] = [a.to_dict() for a in self.graph.back_edges]
        return out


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
    scene: str = SCENE,
) -> DemoResult:
    """Run the box-sorting experiment (or the demo of ``scene``, one of
    :data:`~cip_bt.demo.plans.PLANS`); write its results into ``out`` if given.

    Raises:
        ValueError: ``scene`` has no demo.
    """
    from cip_bt.sim import make_world

    if scene not in PLANS:
        raise ValueError(f"no demo for scene {scene!r}; demos: {', '.join(PLANS)}")
    plan = PLANS[scene]
    conditions, order, thing = plan.conditions, plan.teaching_order, plan.thing
    start = time.perf_counter()
    say = echo or (lambda text: None)
    with make_world(scene, condition=conditions[0], seed=seed, gui=gui) as world:
        world.realtime = gui
        teacher = ScriptedTeacher(seed=seed)
        session = CipSession(
            world, teacher, seed=seed, task_name=scene, echo=echo, parameters=plan.parameters
        )
        say(f"== teaching: the user demonstrates with the {conditions[0]} {thing}")
        graph = session.teach(conditions[0])
        first = graph.action("s1").model
        say(f"== executions: {plan.things} arrive as {', '.join(order)}, until none surprises")
        rounds = session.teach_until_clean(order)
        say(
            f"== final evaluation: every {thing} once more, {evaluation_repeats} time(s), "
            "no learning"
        )
        evaluation = session.evaluate(conditions, repeats=evaluation_repeats)
        apart = _tells_apart(session, first, plan, say)
        views = camera_views(world, conditions, seed=session.next_seed())
    result = DemoResult(
        graph=graph,
        session=session,
        evaluation=evaluation,
        first=first,
        rounds=rounds,
        seconds=time.perf_counter() - start,
        plan=plan,
        apart=apart,
        views=views,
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
    files["graph"] = [str(path) for path in saved_files(out / "graph")]
    pictures = render_task_graph(result.graph, out / "task_graph")
    first = result.graph.action(result.graph.outgoing(result.graph.start.id)[0].name)
    with TaskTree(result.graph, FakeRobot(initial=first.model.mean[0])) as tree:
        pictures += render_tree(tree, out / "behaviour_tree")
    files["pictures"] = [str(p) for p in pictures]
    files["plots"] = [str(p) for p in _plots(result, out / "plots")]
    summary = out / "summary.json"
    summary.write_text(json.dumps(plain(result.summary()), indent=2) + "\n")
    files["summary"] = [str(summary)]
    return files


def _tells_apart(
    session: CipSession, first: ActionModel, plan: DemoPlan, say: Callable[[str], None]
) -> TellsApart | None:
    """The first action run unmonitored in every condition, for plans that ask."""
    if not plan.tells_apart:
        return None
    apart = tells_apart(session, first, plan.conditions)
    say(
        f"== what tells the {plan.things} apart: s1 as first encoded, run to its end from "
        f"home unmonitored; per modality the largest D/epsilon (held for e = "
        f"{apart.consecutive} steps)"
    )
    for line in apart.lines():
        say(line)
    return apart


def _plots(result: DemoResult, folder: Path) -> list[Path]:
    """The actions (Fig. 6b, f, j), the anomalies (Fig. 6e, i), and where there are,
    the runs of :func:`tells_apart` and the camera's views."""
    dims = result.plan.dimensions
    plots = [
        plot_action(
            result.first, folder / "action_s1_first.png", dimensions=dims,
            title="s1 as first encoded (Fig. 6b)",
        )
    ]
    for name, action in result.graph.actions.items():
        plots.append(
            plot_action(
                action.model, folder / f"action_{name}.png", dimensions=dims,
                title=f"{name}: {len(action.model.trials)} trials",
            )
        )
    for k, (anomaly, model) in enumerate(result.session.anomalies, start=1):
        path = folder / f"anomaly_{k}_{anomaly.action}_{anomaly.modality}.png"
        plots.append(plot_execution(model, anomaly, path, dimensions=dims))
    if result.apart is not None:
        plots.append(
            plot_ratio_runs(
                result.first, result.apart.series, folder / "tells_apart.png",
                title="s1 as first encoded, run unmonitored in each condition",
            )
        )
    if result.views:
        plots.append(plot_camera_views(result.views, folder / "camera_views.png"))
    return plots
