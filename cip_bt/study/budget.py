"""The common budget in practice: a teacher who stops at the allowance, and the rounds.

:func:`checking_rounds` is the one stopping rule of every method's protocol
(:mod:`~cip_bt.study.programming`): rounds of one programming execution per condition
until ``clean_rounds`` rounds in a row are clean, or the user's patience or the budget
runs out; a demonstration the budget no longer allows ends programming where it is.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cip_bt.sim import World
    from cip_bt.study.config import StudyConfig
    from cip_bt.study.users import SimulatedUser


class BudgetExhausted(RuntimeError):
    """The user has no demonstration left in the budget."""


class BudgetedTeacher:
    """A teacher who gives at most ``limit`` demonstrations, then raises BudgetExhausted.

    The sessions ask for a demonstration before they change anything, so the program
    stays as it was before the refused request.
    """

    def __init__(self, teacher: Any, *, limit: int) -> None:
        self.teacher = teacher
        self.limit = int(limit)
        self.given = 0

    def demonstrate(self, world: World) -> Any:
        """The wrapped teacher's demonstration, if the budget allows one."""
        if self.given >= self.limit:
            raise BudgetExhausted(f"all {self.limit} demonstrations of the budget given")
        self.given += 1
        return self.teacher.demonstrate(world)

    def choose(self, anomaly: Any, *, world: World, graph: Any) -> Any:
        """The wrapped teacher's answer."""
        return self.teacher.choose(anomaly, world=world, graph=graph)

    def restore(self, world: World) -> None:
        """The wrapped teacher restores the scene."""
        self.teacher.restore(world)


def checking_rounds(
    run: Callable[[str], dict[str, Any]],
    conditions: Sequence[str],
    *,
    rounds: int,
    clean_rounds: int,
    executions: int,
) -> dict[str, Any]:
    """Run rounds of ``run(condition)`` (each returns a dict with ``clean``) until done.

    Returns the trace (one list of run dicts per round), the executions used and why the
    user stopped: ``clean`` (the stopping rule), ``patience``, ``executions`` or
    ``demonstrations`` (the budget).
    """
    trace: list[list[dict[str, Any]]] = []
    used, in_a_row = 0, 0
    for _ in range(rounds):
        trace.append([])
        for condition in conditions:
            if used >= executions:
                return {"rounds": trace, "executions": used, "stopped": "executions"}
            used += 1
            try:
                trace[-1].append({"condition": condition, **run(condition)})
            except BudgetExhausted:
                trace[-1].append({"condition": condition, "clean": False, "kind": "no demo"})
                return {"rounds": trace, "executions": used, "stopped": "demonstrations"}
        in_a_row = in_a_row + 1 if all(r["clean"] for r in trace[-1]) else 0
        if in_a_row >= clean_rounds:
            return {"rounds": trace, "executions": used, "stopped": "clean"}
    return {"rounds": trace, "executions": used, "stopped": "patience"}


def user_rounds(
    run: Callable[[str], dict[str, Any]],
    user: SimulatedUser,
    config: StudyConfig,
    conditions: Sequence[str],
) -> dict[str, Any]:
    """The equal protocol's rounds (:func:`checking_rounds`): the other conditions first,
    the nominal one last, within the user's patience and the budget."""
    return checking_rounds(
        run,
        [*conditions[1:], conditions[0]],
        rounds=rounds_for(user, config, conditions),
        clean_rounds=config.budget.clean_rounds,
        executions=config.budget.executions,
    )


def once(
    run: Callable[[str], dict[str, Any]], conditions: Sequence[str], *, stopped: str
) -> dict[str, Any]:
    """The paper's protocols: one programming execution of each of ``conditions`` and
    nothing more; ``stopped`` says why the user stopped."""
    done = checking_rounds(
        run, conditions, rounds=1, clean_rounds=1, executions=len(conditions)
    )
    done["stopped"] = stopped
    return done


def rounds_for(user: SimulatedUser, config: StudyConfig, conditions: Sequence[str]) -> int:
    """The rounds a user runs at most: their patience, within the budget's executions."""
    per_round = max(1, len(conditions))
    return min(user.profile.patience, -(-config.budget.executions // per_round))


def fit_options(config: StudyConfig) -> dict[str, Any]:
    """The keywords every encoding of the study gets."""
    return {} if config.threshold_floor else {"threshold_rule": "eq4"}


def graph_session_options(world: Any, user: Any, config: StudyConfig) -> dict[str, Any]:
    """The keywords of a CIP or UIP session: the user's placements, e, alpha, encoding."""
    return {
        "seed": user.session_seed(world.scene),
        "parameters": {"consecutive": config.consecutive, "alpha": config.alpha},
        "fit_options": fit_options(config),
    }
