"""The common budget: one stopping rule, the patience, and a teacher who stops giving."""

from __future__ import annotations

import pytest

from cip_bt.study import StudyConfig
from cip_bt.study.budget import BudgetedTeacher, BudgetExhausted, checking_rounds, rounds_for
from cip_bt.study.config import Budget
from cip_bt.study.users import SimulatedUser


def script(outcomes):
    """A run function that returns the given clean flags in turn."""
    flags = iter(outcomes)

    def run(condition):
        return {"kind": "check", "clean": next(flags)}

    return run


def test_users_stop_after_two_clean_rounds_in_a_row():
    done = checking_rounds(
        script([False, True, True, True, True, True]),
        ["b", "a"],
        rounds=6,
        clean_rounds=2,
        executions=12,
    )
    assert done["stopped"] == "clean" and done["executions"] == 6
    assert [[r["condition"] for r in rnd] for rnd in done["rounds"]] == [["b", "a"]] * 3


def test_patience_and_the_executions_of_the_budget_end_programming():
    never = script([False] * 20)
    tired = checking_rounds(never, ["b", "a"], rounds=3, clean_rounds=2, executions=12)
    assert tired["stopped"] == "patience" and tired["executions"] == 6
    spent = checking_rounds(
        script([False] * 20), ["b", "a"], rounds=6, clean_rounds=2, executions=5
    )
    assert spent["stopped"] == "executions" and spent["executions"] == 5


def test_a_demonstration_beyond_the_budget_ends_programming_where_it_is():
    class Teacher:
        def demonstrate(self, world):
            return "a demonstration"

    teacher = BudgetedTeacher(Teacher(), limit=2)
    assert teacher.demonstrate(None) == teacher.demonstrate(None) == "a demonstration"
    with pytest.raises(BudgetExhausted):
        teacher.demonstrate(None)
    assert teacher.given == 2

    def run(condition):
        teacher.demonstrate(None)
        return {"clean": False}

    done = checking_rounds(run, ["b"], rounds=4, clean_rounds=2, executions=12)
    assert done["stopped"] == "demonstrations"
    assert done["rounds"][-1][-1] == {"condition": "b", "clean": False, "kind": "no demo"}


def test_the_rounds_a_user_runs_are_their_patience_within_the_budget():
    config = StudyConfig(budget=Budget(executions=6))
    patient = next(u for u in range(50) if SimulatedUser(u, 0).profile.patience == 6)
    assert rounds_for(SimulatedUser(patient, 0), config, ["a", "b"]) == 3
    hasty = next(u for u in range(50) if SimulatedUser(u, 0).profile.patience == 3)
    assert rounds_for(SimulatedUser(hasty, 0), StudyConfig(), ["a", "b"]) == 3
    with pytest.raises(ValueError, match="Budget.executions must be at least 1"):
        Budget(executions=0)
