"""Collaborative incremental programming (CIP, Sect. 4.3): the teaching session.

The user demonstrates once; the robot repeats the demonstration; both encode the first
action; the graph start -> s1 -> end compiles to a tree. Then executions follow, and
whenever the robot senses an anomaly it stops and asks its teacher:

* graph extension: the teacher demonstrates from where the robot stopped; the samples
  measured in [t_alpha, t_anomaly] are put in front; the scene is restored, the robot is
  brought back to its state at t_alpha (by running the graph up to there) and repeats
  the extended demonstration; both encode the new action, and a decision state is
  inserted at t_alpha (Eq. 5);
* a new branch, when the anomaly came in an action leaving a decision state before it
  moved on from the state (first over threshold within e steps of its start,
  :meth:`~cip_bt.graph.TaskGraph.branch_decision`): as an extension, but the samples
  measured from the branch's step 0 up to the anomaly are put in front, the robot is
  brought back to the decision state (the graph run up to the branch's step 0), and the
  new action becomes another branch of that decision state
  (:meth:`~cip_bt.graph.TaskGraph.add_branch`) rather than splitting the branch;
* refinement: the rest of the action comes from the teacher (user-refine) or from the
  robot finishing it with monitoring off (auto-refine); prefixed with the samples of this
  execution before the anomaly, it is encoded with the action's earlier trials.

After a new action is added, its end is tested against the states of the other actions
(:meth:`~cip_bt.graph.TaskGraph.merge_match`); if one matches, the teacher is asked
whether the task should go on from there, and on yes the graph is merged there
(:meth:`~cip_bt.graph.TaskGraph.merge`): a shared rest, or a loop back with a retry
limit when that state comes before the new action.

The task tree regenerates after each edit by itself (:class:`~cip_bt.task_tree.TaskTree`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from py_trees.common import Status

from cip_bt.behaviours import TaskBoard, unique_namespace
from cip_bt.compiler import compile_action
from cip_bt.errors import SessionError
from cip_bt.graph import MergeMatch, TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.records import AnomalyRecord
from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.task_tree import TaskTree
from cip_bt.teaching.encode import demonstrate, repeat_and_fit
from cip_bt.teaching.execution import Execution, execute, tick_in_world
from cip_bt.teaching.log import SessionLog
from cip_bt.teaching.teacher import Choice, Teacher

if TYPE_CHECKING:
    from cip_bt.sim import World

SESSION_COMPONENTS_PER_SECOND = 2.0
"""GMM components per second of the actions a session encodes. The paper uses 1 for
kinesthetic demonstrations of about 20 s; the scripted demonstrator does the box-sorting
task in about 10 s, so 2 keeps the paper's number of components per motion. With 1 the
mean cut corners by up to 2.5 cm at the grasp and knocked boxes (2 of 6 seeds of the
box-sorting experiment failed)."""


class CipSession:
    """A CIP teaching session in a simulated world.

    Args:
        world: the world; its robot executes and is demonstrated on.
        teacher: who demonstrates and answers at anomalies.
        seed: seeds the scene placements of the runs and the encodings.
        task_name: the graph's name; the scene's name by default.
        echo: called with each log line (``print`` gives a transcript).
        parameters: ``consecutive`` (e) and ``alpha`` of the graph.
        components_per_second: GMM components per second of each new action
            (:data:`SESSION_COMPONENTS_PER_SECOND` by default: why 2, not the paper's 1).
        fit_options: further keywords for :meth:`ActionModel.fit` of each new action.

    Attributes:
        graph: the task graph (None until :meth:`teach`).
        tree: the task's :class:`~cip_bt.task_tree.TaskTree`.
        log: every interaction, in order.
        executions: every execution of the tree, in order.
        anomalies: every anomaly, with the model of its action at that time.
    """

    def __init__(
        self,
        world: World,
        teacher: Teacher,
        *,
        seed: int = 0,
        task_name: str | None = None,
        echo: Callable[[str], None] | None = None,
        parameters: dict[str, float] | None = None,
        components_per_second: float = SESSION_COMPONENTS_PER_SECOND,
        fit_options: dict[str, Any] | None = None,
    ) -> None:
        self.world = world
        self.components_per_second = float(components_per_second)
        self.fit_options = dict(fit_options or {})
        self.teacher = teacher
        self.seed = int(seed)
        self.task_name = task_name or world.scene
        self.parameters = parameters
        self.log = SessionLog(echo=echo)
        self.graph: TaskGraph | None = None
        self.tree: TaskTree | None = None
        self.executions: list[Execution] = []
        self.anomalies: list[tuple[AnomalyRecord, ActionModel]] = []
        self._runs = 0

    # -- the session ------------------------------------------------------------------

    def next_seed(self) -> int:
        """A fresh placement seed for the next run of this session."""
        self._runs += 1
        return self.seed * 10_000 + self._runs

    def teach(self, condition: str | None = None) -> TaskGraph:
        """The initial demonstration, its repetition and the first action (Fig. 3a-b)."""
        world = self.world
        world.reset(condition, self.next_seed())
        demonstration = self.demonstrate("initial demonstration")
        model = self.repeat_and_encode(demonstration, name="s1")
        return self.resume(
            TaskGraph.from_action(model, task_name=self.task_name, parameters=self.parameters)
        )

    def resume(self, graph: TaskGraph) -> TaskGraph:
        """Go on teaching ``graph`` (a saved one, say) in place of :meth:`teach`."""
        if self.graph is not None and self.graph is not graph:
            raise SessionError(f"this session teaches {self.graph.name!r} already")
        self.graph = graph
        # a namespace of its own: sessions of one task may be open side by side
        namespace = unique_namespace(f"cip_bt/{self.task_name}")
        self.tree = TaskTree(graph, self.world.robot, namespace=namespace)
        self.log_edit()
        return graph

    def run(
        self,
        condition: str,
        *,
        seed: int | None = None,
        learn: bool = True,
        watch: Callable[[], object] | None = None,
    ) -> Execution:
        """Execute the task once on ``condition``; at an anomaly, ask and learn.

        Args:
            condition: the scene's condition.
            seed: the scene's placement; a fresh one by default.
            learn: False executes only (an evaluation run).
            watch: called after every tick (to record what the monitors saw); what it
                returns is ignored.
        """
        tree = self._require_tree()
        world = self.world
        world.reset(condition, self.next_seed() if seed is None else seed)
        until = None if watch is None else (lambda: bool(watch()) and False)
        execution = execute(tree, world, until=until)
        self.executions.append(execution)
        self.log.add("run", execution.describe(), **execution.to_dict())
        if execution.anomaly is not None:
            model = self._require_graph().action(execution.anomaly.action).model
            self.anomalies.append((execution.anomaly, model))
            anomaly = execution.anomaly
            ratios = ", ".join(f"{k} {v:.2f}" for k, v in anomaly.ratios.items())
            self.log.add(
                "anomaly",
                f'  the robot asks "new action, or refine {anomaly.action}?" '
                f"(over threshold since step {anomaly.t_thresh}; D/epsilon {ratios})",
                **anomaly.to_dict(),
            )
            if learn:
                self.handle(execution.anomaly, start=execution.anomaly_pass)
        return execution

    def teach_until_clean(
        self, conditions: Sequence[str], *, max_rounds: int = 4, clean_rounds: int = 1
    ) -> int:
        """Run every condition in turn, learning at anomalies, until rounds have none.

        Args:
            conditions: the conditions of one round, in order.
            max_rounds: give up after this many rounds.
            clean_rounds: stop after this many rounds in a row without an anomaly.

        Returns:
            The number of rounds run.

        Raises:
            SessionError: no ``clean_rounds`` clean rounds in a row within ``max_rounds``.
        """
        clean = 0
        for round_number in range(1, max_rounds + 1):
            runs = [self.run(condition) for condition in conditions]
            clean = clean + 1 if all(r.anomaly is None and r.fault is None for r in runs) else 0
            if clean >= clean_rounds:
                return round_number
        raise SessionError(
            f"not {clean_rounds} round(s) in a row without an anomaly after {max_rounds} "
            f"rounds of {list(conditions)}"
        )

    def evaluate(self, conditions: Sequence[str], *, repeats: int = 1) -> list[Execution]:
        """Execute each condition ``repeats`` times with fresh placements, learning nothing."""
        results = []
        for condition in conditions:
            for _ in range(repeats):
                execution = self.run(condition, learn=False)
                self.log.add(
                    "evaluation",
                    f"  evaluation {condition}: "
                    f"{'success' if execution.success else 'FAILED'}",
                    quiet=True,
                    condition=condition,
                    success=bool(execution.success),
                    anomaly=execution.anomaly is not None,
                )
                results.append(execution)
        return results

    # -- at an anomaly ----------------------------------------------------------------

    def handle(self, anomaly: AnomalyRecord, *, start: int = 1) -> Choice:
        """Ask the teacher what to do about ``anomaly`` and do it; ``start`` is which
        start of its action in the run the anomaly came in (a loop runs it again)."""
        graph = self._require_graph()
        choice = Choice(self.teacher.choose(anomaly, world=self.world, graph=graph))
        self.log.add("choice", f"  the user answers: {choice.value}", choice=choice.value)
        if choice == Choice.EXTEND and graph.branch_decision(anomaly) is not None:
            self.add_branch(anomaly, start=start)
        elif choice == Choice.EXTEND:
            self.extend(anomaly, start=start)
        elif choice == Choice.REFINE_AUTO:
            self.refine_auto(anomaly)
        elif choice == Choice.REFINE_USER:
            self.refine_user(anomaly)
        return choice

    def extend(self, anomaly: AnomalyRecord, *, start: int = 1) -> str:
        """Graph extension (Sect. 4.3); returns the new decision state's id."""
        graph = self._require_graph()
        rest = self.demonstrate("demonstration of a new action from where the robot stopped")
        user = np.concatenate([anomaly.measurements[anomaly.t_alpha :], rest])
        self._bring_back(anomaly.action, anomaly.t_alpha, start)
        model = self.repeat_and_encode(user, name="the new action")
        decision = graph.extend(anomaly.action, anomaly, model)
        self.log_edit()
        self.offer_merge(graph.outgoing(decision)[-1].name)
        return decision

    def add_branch(self, anomaly: AnomalyRecord, *, start: int = 1) -> str:
        """A new branch of the decision state the anomaly's action leaves (see the
        module); returns the new action's name."""
        graph = self._require_graph()
        decision = graph.action(anomaly.action).source
        rest = self.demonstrate(
            f"demonstration of a new branch of {decision} from where the robot stopped"
        )
        user = np.concatenate([anomaly.measurements, rest])
        self._bring_back(anomaly.action, 0, start)
        model = self.repeat_and_encode(user, name="the new branch")
        name = graph.add_branch(decision, model, anomaly=anomaly)
        self.log_edit()
        self.offer_merge(name)
        return name

    def offer_merge(self, action: str) -> MergeMatch | None:
        """Ask the teacher to merge ``action`` where its end matches another action's
        state, if it does; merge on yes. Returns the match taken, or None."""
        graph = self._require_graph()
        match = graph.merge_match(action)
        if match is None:
            return None
        ratios = ", ".join(f"{k} {v:.2f}" for k, v in match.ratios.items())
        self.log.add(
            "merge_offer",
            f'  the robot asks "go on from {match.into} step {match.step}?" ({action} ends '
            f"there: D/epsilon {ratios}; {'a loop back' if match.loop else 'a shared rest'})",
            **match.to_dict(),
        )
        accept = bool(self.teacher.merge(match, world=self.world, graph=graph))
        answer = "yes" if accept else "no"
        self.log.add("merge_answer", f"  the user answers: {answer}", accept=accept)
        if not accept:
            return None
        graph.merge(action, match.into, match.step)
        self.log_edit()
        return match

    def _bring_back(self, action: str, step: int, start: int) -> None:
        """Restore the scene and run the graph until ``action`` measured ``step`` in its
        ``start``-th start: the robot where it was then, held."""
        world = self.world
        seed = world.seed
        self.teacher.restore(world)
        world.reset(world.condition, seed)
        back = execute(self._require_tree(), world, stop_at=(action, step, start))
        if back.anomaly is not None or back.fault is not None or back.retry_limit is not None:
            raise SessionError(
                f"could not bring the robot back to {action} step {step}: " + back.describe()
            )

    def refine_auto(self, anomaly: AnomalyRecord) -> None:
        """Auto-refine: the robot finishes the action unmonitored; re-encode with that."""
        graph = self._require_graph()
        action = graph.action(anomaly.action)
        start = anomaly.t_anomaly + 1
        rest = np.zeros((0, anomaly.measurements.shape[1]))
        if start < action.n_steps:
            board = TaskBoard(f"/cip_bt/{self.task_name}/refine")
            guard = compile_action(
                action,
                self.world.robot,
                board=board,
                alpha=graph.alpha,
                consecutive=graph.consecutive,
                start_step=start,
                monitoring=False,
            )
            try:
                status, _ = tick_in_world(guard, self.world)  # holds the robot if it raises
            finally:
                board.close()
            if status != Status.SUCCESS:
                raise SessionError(f"auto-refine of {action.name} failed: {guard.feedback_message}")
            rest = guard.tracker.measurements()
        self._refine(action.name, np.concatenate([anomaly.measurements, rest]), anomaly, "robot")

    def refine_user(self, anomaly: AnomalyRecord) -> None:
        """User-refine: the teacher demonstrates the rest; re-encode with that.

        The demonstration shows the rest of the task, so this is offered for actions
        that end the task.
        """
        graph = self._require_graph()
        action = graph.action(anomaly.action)
        if graph.nodes[action.target].kind != "end":
            raise SessionError(
                f"user-refine needs an action that ends the task; {action.name} leads to "
                f"{action.target}: choose auto-refine or extend"
            )
        rest = self.demonstrate(f"demonstration of the rest of {action.name}")
        self._refine(action.name, np.concatenate([anomaly.measurements, rest]), anomaly, "user")

    # -- pieces -----------------------------------------------------------------------

    def demonstrate(self, what: str) -> np.ndarray:
        """Ask the teacher for a demonstration from the robot's current state."""
        text = f"the user gives the {what}"
        return demonstrate(self.world, self.teacher, self.log, text, what=what)

    def repeat_and_encode(self, demonstration: np.ndarray, *, name: str) -> ActionModel:
        """Restore the scene, let the robot repeat, encode both trials (Sect. 4.1).

        For the first demonstration the scene is restored and the robot starts at home;
        for an extension the caller has already brought the robot to t_alpha.
        """
        world = self.world
        if name == "s1":
            self.teacher.restore(world)
        model = repeat_and_fit(
            world,
            demonstration,
            self.log,
            seed=self.seed,
            components_per_second=self.components_per_second,
            **self.fit_options,
        )
        eps = ", ".join(f"{k} {v:.2f}" for k, v in model.thresholds.items())
        self.log.add(
            "encoding",
            f"  encoded {name}: {model.n_steps} steps, thresholds {eps}",
            n_steps=model.n_steps,
            thresholds=dict(model.thresholds),
        )
        return model

    def log_edit(self) -> None:
        """Log the graph's latest edit and its new shape."""
        graph = self._require_graph()
        edit = graph.edits[-1]
        paths = " | ".join(_path(graph, p) for p in graph.paths())
        self.log.add(
            "edit",
            f"  graph revision {graph.revision}: {edit.summary}; paths: {paths}",
            revision=graph.revision,
            edit=edit.kind,
            summary=edit.summary,
        )

    def summary(self) -> dict[str, Any]:
        """Counts of the session's interactions."""
        return {
            "demonstrations": self.log.count("demonstration"),
            "repetitions": self.log.count("repetition"),
            "runs": self.log.count("run"),
            "anomalies": self.log.count("anomaly"),
            "choices": [e.data["choice"] for e in self.log.of("choice")],
            "edits": self.log.count("edit"),
            **self._merges(),
        }

    def _merges(self) -> dict[str, Any]:
        """The merge offers and answers, for sessions that had any."""
        offers = self.log.count("merge_offer")
        if not offers:
            return {}
        answers = [e.data["accept"] for e in self.log.of("merge_answer")]
        return {"merge_offers": offers, "merges": sum(answers)}

    def _refine(self, action: str, trial: np.ndarray, anomaly: AnomalyRecord, by: str) -> None:
        graph = self._require_graph()
        before = graph.action(action).model
        graph.refine(action, trial, anomaly=anomaly)
        after = graph.action(action).model
        seconds = len(trial) / CONTROL_RATE_HZ
        self.log.add(
            "refinement",
            f"  {action} refined with the {by}'s completion ({seconds:.1f} s); "
            f"thresholds {_changes(before.thresholds, after.thresholds)}",
            action=action,
            by=by,
        )
        self.log_edit()

    def _require_graph(self) -> TaskGraph:
        if self.graph is None:
            raise SessionError("nothing taught yet: call teach() first")
        return self.graph

    def _require_tree(self) -> TaskTree:
        self._require_graph()
        assert self.tree is not None
        return self.tree


def _path(graph: TaskGraph, path: list[str]) -> str:
    """A path of the graph for the log; one that ends with a back edge says where to."""
    text = " -> ".join(path)
    last = graph.action(path[-1]) if path else None
    return f"{text} -> back to {last.target}" if last is not None and last.back_edge else text


def _changes(before: Mapping[str, float], after: Mapping[str, float]) -> str:
    return ", ".join(f"{k} {before[k]:.2f} -> {after[k]:.2f}" for k in before)
