"""The study's CIP with an inbox in place of an attending user: the comparison's
figures per task and method, and one real program of each method on a small config."""

from __future__ import annotations

import json

import pytest

from cip_bt.study import StudyConfig
from cip_bt.study.backends import InProcess
from cip_bt.study.inbox_variant import (
    COMPARED,
    METHOD,
    InboxComparison,
    run_inbox_comparison,
    run_inbox_program,
)
from cip_bt.study.results import ProgramResult

CONFIG = StudyConfig(users=2, executions=1, tasks=("reorientation",), methods=("CIP",))


def _program(user: int, method: str, **figures) -> ProgramResult:
    return ProgramResult(user=user, task="reorientation", method=method, **figures)


def test_the_figures_are_means_per_task_and_method_side_by_side():
    programs = [
        _program(0, "CIP", success=True, interactions=2, demonstrations=2, programming_runs=6),
        _program(1, "CIP", success=True, interactions=4, demonstrations=3, programming_runs=8),
        _program(0, METHOD, success=True, interactions=1, demonstrations=2,
                 programming_runs=9, details={"asked": 3, "checks": 1}),
        _program(1, METHOD, success=False, interactions=3, demonstrations=2,
                 programming_runs=12, details={"asked": 5, "checks": 3}),
    ]
    figures = InboxComparison(CONFIG, programs).figures()["reorientation"]
    assert figures["CIP"] == {"programs": 2, "successes": 2, "answers": 3.0,
                              "demonstrations": 2.5, "programming_runs": 7.0,
                              "questions": 0.0, "checks": 0.0}
    assert figures[METHOD]["successes"] == 1 and figures[METHOD]["answers"] == 2.0
    assert figures[METHOD]["questions"] == 4.0 and figures[METHOD]["checks"] == 2.0
    table = InboxComparison(CONFIG, programs).table().splitlines()
    assert table[0].split() == ["reorientation", *COMPARED]
    assert table[1].split()[-6:] == ["2", "of", "2", "1", "of", "2"]
    assert table[2].split()[-2:] == ["3.0", "2.0"]


@pytest.mark.slow
def test_both_methods_program_the_task_and_the_inbox_counts_its_answers(tmp_path):
    config = StudyConfig(users=1, executions=1, tasks=("reorientation",), methods=("CIP",))
    comparison = run_inbox_comparison(config, backend=InProcess(program=run_inbox_program),
                                      out=tmp_path)
    by_method = {p.method: p for p in comparison.programs}
    assert sorted(by_method) == sorted(COMPARED)
    kept = by_method[METHOD]
    assert kept.error == "" and kept.demonstrations >= 1
    assert kept.interactions == kept.details["answers"]
    assert kept.details["asked"] >= kept.details["answers"]  # one answer closes a group
    assert sum(kept.details["inbox"].values()) >= kept.details["asked"]  # every one kept
    saved = json.loads((tmp_path / "inbox_variant.json").read_text())
    assert saved["figures"] == json.loads(json.dumps(comparison.figures()))
