"""How a simulated user programs one task with one method, and how the program is evaluated.

Every user has the same :class:`~cip_bt.study.config.Budget` whatever the method, and the
same stopping rule: rounds of programming executions, one per condition (the other
conditions first, the nominal one last), until ``clean_rounds`` rounds in a row are
clean (every condition visibly done: the scene's goal reached and the robot never
stopped), or the user's patience (rounds, a user parameter) or the budget runs out. A
demonstration the budget no longer allows ends programming where it is. Within that,
each method has its own protocol (``protocol="equal"``, the default):

* **CIP**: the first demonstration on the nominal condition; then monitored executions
  in rounds, the user answering the robot at every anomaly (extend or refine, the
  :class:`~cip_bt.teaching.ScriptedTeacher`'s rule).
* **SBP**: each condition's solution into the solution pool, up front, from the
  user's several demonstrations of it (a user parameter) and the robot's repetition of
  the first; then the user checks the pool in rounds, and replaces the solution of a
  condition that failed with as many new demonstrations of it.
* **UIP**: the first demonstration; then executions in rounds, not monitored (in UIP the
  robot detects nothing itself while programming). The user knows the other condition
  needs another behaviour, so in its first execution they watch and press the button
  (:mod:`~cip_bt.study.pressing`); every other execution is a check. After a failed
  check, the next execution of the failing condition is again one with a press, at a
  later cue.

``protocol="paper"`` is the paper's strict protocols, the programs then evaluated with
the user absent (as every evaluation here is): CIP with its first demonstration and one
monitored execution of every other condition (answering the anomaly it raises), SBP
without checking (its demonstrations only), UIP with one press and no check or retry.

The sessions are imported inside the functions, which run in the worker processes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cip_bt.study.budget import (
    BudgetedTeacher,
    fit_options,
    graph_session_options,
    once,
    user_rounds,
)
from cip_bt.study.config import StudyConfig
from cip_bt.study.pressing import program_uip
from cip_bt.study.results import ProgramResult
from cip_bt.study.users import SimulatedUser

if TYPE_CHECKING:
    from cip_bt.sim import World
    from cip_bt.teaching import Execution, Switch


def program(
    method: str,
    task: str,
    world: World,
    user: SimulatedUser,
    result: ProgramResult,
    config: StudyConfig,
    *,
    save_graph: Path | None = None,
) -> Any:
    """Program ``task`` in ``world`` with ``method`` as ``user``; returns the session.

    Fills the effort of ``result`` (demonstrations, interactions, programming
    executions), the rounds the user ran, the decision states, the thresholds of every
    action, and the method's details (UIP's presses). Any failure of a programming step
    raises. With ``save_graph`` a CIP or UIP task graph is saved there.
    """
    from cip_bt.teaching import ScriptedTeacher

    teacher = BudgetedTeacher(
        ScriptedTeacher(seed=user.seed, manner=user.profile.manner()),
        limit=config.budget.demonstrations,
    )
    conditions = list(world.conditions)
    if method == "SBP":
        session = program_sbp(world, teacher, user, result, config, conditions)
        actions = {f"solution {i}": m for i, m in enumerate(session.solutions)}
    else:
        run = program_cip if method == "CIP" else program_uip
        session = run(world, teacher, user, result, config, conditions)
        result.decision_states = [n.to_dict() for n in session.graph.decisions]
        actions = {name: a.model for name, a in session.graph.actions.items()}
        if save_graph:
            session.graph.save(Path(save_graph))
    result.demonstrations = teacher.given
    result.thresholds = [threshold_record(name, model) for name, model in actions.items()]
    return session


def program_cip(world, teacher, user, result, config, conditions) -> Any:
    """CIP's protocol (module docs)."""
    from cip_bt.teaching import CipSession

    session = CipSession(world, teacher, **graph_session_options(world, user, config))
    graph = session.teach(conditions[0])
    result.series = {conditions[0]: first_trials(graph.action("s1").model)}

    def run(condition: str) -> dict[str, Any]:
        execution = session.run(condition)
        clean = execution.anomaly is None and execution.fault is None and execution.success
        out = {"kind": "run", "clean": bool(clean), "success": bool(execution.success)}
        if execution.anomaly is not None:
            out["anomaly"] = execution.anomaly.modality
            out["answer"] = session.log.of("choice")[-1].data["choice"]
        return out

    if config.protocol == "paper":
        result.rounds = once(run, conditions[1:], stopped="one execution")
    else:
        result.rounds = user_rounds(run, user, config, conditions)
    result.programming_runs = result.rounds["executions"]
    result.interactions = session.log.count("choice")
    return session


def program_sbp(world, teacher, user, result, config, conditions) -> Any:
    """SBP's protocol (module docs)."""
    from cip_bt.learning import DEFAULT_NOISE_FLOOR
    from cip_bt.teaching import SbpSession

    session = SbpSession(
        world,
        teacher,
        seed=user.session_seed(world.scene),
        consecutive=config.consecutive,
        exclude_visited=config.exclude_visited,
        noise_floor=DEFAULT_NOISE_FLOOR * config.sbp_noise_floor_scale,
        fit_options=fit_options(config),
        demonstrations=user.profile.solution_demonstrations,
        arrival_ticks=arrival_ticks(config),
    )
    session.program(conditions)
    result.series = {c: all_trials(m) for c, m in zip(conditions, session.solutions, strict=True)}
    if config.protocol == "paper":
        result.rounds = {"rounds": [], "executions": 0, "stopped": "no checking"}
        return session
    replaced = []

    def run(condition: str) -> dict[str, Any]:
        execution = session.run(condition)
        clean = bool(execution.success and execution.status.name == "SUCCESS")
        out = {"kind": "check", "clean": clean, "success": bool(execution.success)}
        out["switches"] = len(execution.details.get("transitions", []))
        if not clean:
            session.replace(condition)
            replaced.append(condition)
            out["replaced"] = True
        return out

    result.rounds = user_rounds(run, user, config, conditions)
    result.programming_runs = result.rounds["executions"]
    result.interactions = len(replaced)
    return session


def first_trials(model: Any) -> tuple[Any, Any]:
    """An action's demonstration and its (aligned) robot repetition."""
    return model.trials[0].copy(), model.trials[1].copy()


def all_trials(model: Any) -> tuple[Any, ...]:
    """An action's demonstration, its (aligned) robot repetition, then its further
    (aligned) demonstrations."""
    return tuple(trial.copy() for trial in model.trials)


def arrival_ticks(config: StudyConfig) -> int | None:
    """SBP's arrival limit in ticks; None: the duration of the solution entered."""
    if config.sbp_timeout is None:
        return None
    from cip_bt.state import CONTROL_RATE_HZ

    return max(1, int(round(config.sbp_timeout * CONTROL_RATE_HZ)))


def threshold_record(name: str, model: Any) -> dict[str, Any]:
    """An action's thresholds: Eq. 4's raw value and the one used, per modality."""
    raw = getattr(model, "raw_thresholds", None) or model.thresholds
    return {"action": name, "raw": dict(raw), "used": dict(model.thresholds)}


class OverThreshold:
    """Watches a CIP program's monitors during an execution: per modality the longest run
    of steps over its threshold, in any action (the monitor fires at e of them)."""

    def __init__(self, tree: Any) -> None:
        self.tree = tree
        self.guards: list[Any] | None = None
        self.longest = {"pose": 0, "wrench": 0, "gripper": 0}

    def __call__(self) -> None:
        """After a tick: take the monitors' current runs."""
        if self.guards is None:
            from cip_bt.behaviours import AnomalyGuard

            self.guards = [n for n in self.tree.decorated.iterate() if isinstance(n, AnomalyGuard)]
        for guard in self.guards:
            if guard.status.name != "RUNNING":  # others hold runs of earlier executions
                continue
            for modality, run in guard.monitor.runs.items():
                if run > self.longest[modality]:
                    self.longest[modality] = run


def evaluate(session: Any, conditions: Sequence[str], *, repeats: int) -> list[dict[str, Any]]:
    """Execute the program ``repeats`` times on each condition; one summary per execution.

    A CIP execution also tells the longest run over threshold per modality; an SBP one
    its switches.
    """
    from cip_bt.teaching import CipSession, SbpSession, Switch, UipSession

    if isinstance(session, SbpSession):
        executions = session.evaluate(conditions, repeats=repeats)
        made = session.transitions[len(session.transitions) - len(executions) :]
        return [
            execution_summary(e, [Switch.of(t, session.solutions) for t in transitions])
            for e, transitions in zip(executions, made, strict=True)
        ]
    if isinstance(session, UipSession) or not isinstance(session, CipSession):
        return [execution_summary(e) for e in session.evaluate(conditions, repeats=repeats)]
    out = []
    for condition in conditions:
        for _ in range(repeats):
            watch = OverThreshold(session.tree)
            execution = session.run(condition, learn=False, watch=watch)
            out.append({**execution_summary(execution), "longest_over": dict(watch.longest)})
    return out


def execution_summary(
    execution: Execution, switches: Sequence[Switch] | None = None
) -> dict[str, Any]:
    """An execution as results.json keeps it; SBP's switches replace its raw transitions."""
    out = {
        "condition": execution.condition,
        "success": bool(execution.success),
        "anomaly": execution.anomaly.modality if execution.anomaly else None,
        "anomaly_action": execution.anomaly.action if execution.anomaly else None,
        "path": execution.path,
    }
    out.update(execution.details)
    if switches is not None:
        out["transitions"] = [s.to_dict() for s in switches]
    return out
