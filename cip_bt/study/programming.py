"""How a simulated user programs one task with one method, and how the program is evaluated.

* **CIP**: the first demonstration on the nominal condition; then executions of both
  conditions, the user answering the robot at every anomaly, until
  :data:`~cip_bt.study.config.CIP_CLEAN_ROUNDS` rounds in a row of both have no anomaly
  (at most :data:`~cip_bt.study.config.CIP_ROUNDS` rounds): a user who has seen every
  condition go right twice in a row stops teaching.
* **SBP**: one demonstration (and robot repetition) per condition into the solution pool.
* **UIP**: the first demonstration; then one execution of the other condition during
  which the user presses the button (:meth:`SimulatedUser.press_step
  <cip_bt.study.users.SimulatedUser.press_step>`), the decision state goes in there, and
  the user demonstrates the new action from there.

The sessions are imported inside the functions, which run in the worker processes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cip_bt.study.config import CIP_CLEAN_ROUNDS, CIP_ROUNDS
from cip_bt.study.results import ProgramResult
from cip_bt.study.switches import Switch
from cip_bt.study.users import SimulatedUser

if TYPE_CHECKING:
    from cip_bt.sim import World
    from cip_bt.teaching import Execution


def program(
    method: str,
    task: str,
    world: World,
    user: SimulatedUser,
    result: ProgramResult,
    *,
    save_graph: Path | None = None,
) -> Any:
    """Program ``task`` in ``world`` with ``method`` as ``user``; returns the session.

    Fills the effort of ``result`` (demonstrations, interactions, programming runs), the
    decision states, and UIP's press in ``details``. A CIP session that ends without a
    clean round sets ``result.error`` and returns the session all the same; any other
    failure raises. With ``save_graph`` a CIP or UIP task graph is saved there.
    """
    from cip_bt.teaching import CipSession, ScriptedTeacher
    from cip_bt.teaching.cip import SessionError
    from cip_bt.teaching.sbp import SbpSession
    from cip_bt.teaching.uip import UipSession

    conditions = list(world.conditions)
    nominal, other = conditions[0], conditions[1:]
    teacher = ScriptedTeacher(seed=user.seed)
    seed = user.session_seed(task)
    if method == "SBP":
        session = SbpSession(world, teacher, seed=seed)
        session.program(conditions)
        result.demonstrations = session.log.count("demonstration")
        return session
    if method == "CIP":
        session = CipSession(world, teacher, seed=seed)
        session.teach(nominal)
        try:
            session.teach_until_clean(
                [*other, nominal], max_rounds=CIP_ROUNDS, clean_rounds=CIP_CLEAN_ROUNDS
            )
        except SessionError as exc:
            result.error = str(exc)
        result.interactions = session.log.count("choice")
    else:
        session = UipSession(world, teacher, seed=seed)
        session.teach(nominal)
        result.details = _press(session, task, other[0], user)
        result.interactions = 1
    result.demonstrations = session.log.count("demonstration")
    result.programming_runs = session.log.count("run")
    result.decision_states = [n.to_dict() for n in session.graph.decisions]
    if save_graph:
        session.graph.save(Path(save_graph))
    return session


def _press(session: Any, task: str, condition: str, user: SimulatedUser) -> dict[str, Any]:
    """The user presses UIP's button during an execution of ``condition``."""
    action = session.graph.action("s1")
    t_sense = session.sense_step(condition)
    sensed = t_sense is not None
    if t_sense is None:  # nothing to sense: the user's timing has no reference
        t_sense = action.n_steps // 2
    step, early = user.press_step(task, t_sense, action.n_steps)
    session.press(condition, step)
    return {"t_sense": t_sense, "sensed": sensed, "press": step, "early": early}


def evaluate(session: Any, conditions: Sequence[str], *, repeats: int) -> list[dict[str, Any]]:
    """Execute the program ``repeats`` times on each condition; one summary per execution."""
    from cip_bt.teaching.sbp import SbpSession

    executions = session.evaluate(conditions, repeats=repeats)
    if not isinstance(session, SbpSession):
        return [execution_summary(e) for e in executions]
    made = session.transitions[len(session.transitions) - len(executions) :]
    return [
        execution_summary(e, [Switch.of(t, session.solutions) for t in transitions])
        for e, transitions in zip(executions, made, strict=True)
    ]


def execution_summary(
    execution: Execution, switches: Sequence[Switch] | None = None
) -> dict[str, Any]:
    """An execution as results.json keeps it; SBP's switches replace its raw transitions."""
    out = {
        "condition": execution.condition,
        "success": bool(execution.success),
        "anomaly": execution.anomaly.modality if execution.anomaly else None,
        "path": execution.path,
    }
    out.update(execution.details)
    if switches is not None:
        out["transitions"] = [s.to_dict() for s in switches]
    return out
