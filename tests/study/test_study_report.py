"""The study's report, from a result or from its results.json, on hand-made programs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cip_bt.behaviours import Transition
from cip_bt.study import ProgramResult, StudyConfig, StudyResult, Switch, report

DOCS = Path(__file__).resolve().parents[2] / "docs" / "study"


def _switch() -> dict:
    transition = Transition(0, 408, "wrench", 1, 96, 82.8, measured=(0.42, 0.2, 0.03))
    return Switch(
        transition=transition,
        entry_phase="before grasp",
        turn_done_deg=0.4,
        turn_total_deg=1.4,
        entry_distance_m=0.429,
        entry_mahalanobis=82.8,
        nearest_holding_m=0.139,
        nearest_holding_mahalanobis=137.5,
    ).to_dict()


def _state(x: float) -> dict:
    return {"id": "ds1", "modality": "wrench", "split_step": 200, "position": [x, 0.1, 0.2]}


def _run(success: bool, **more) -> dict:
    return {"condition": "occupied", "success": success, "anomaly": None, "path": [], **more}


@pytest.fixture()
def result() -> StudyResult:
    """Two users on contact-sorting: SBP and UIP each fail once, CIP never."""
    task = "contact-sorting"
    programs = [
        ProgramResult(0, task, "CIP", True, [_run(True)], 2, 1, 4, [_state(0.50)]),
        ProgramResult(1, task, "CIP", True, [_run(True)], 2, 1, 6, [_state(0.52)]),
        ProgramResult(0, task, "SBP", True, [_run(True, transitions=[], reason="")], 2),
        ProgramResult(
            1,
            task,
            "SBP",
            False,
            [_run(False, transitions=[_switch()], reason="gripper anomaly")],
            2,
        ),
        ProgramResult(
            0,
            task,
            "UIP",
            False,
            [_run(False, anomaly="wrench", path=["s1B"])],
            2,
            1,
            1,
            [_state(0.60)],
            {"early": True, "press": 150},
        ),
        ProgramResult(
            1, task, "UIP", True, [_run(True)], 2, 1, 1, [_state(0.51)], {"early": False}
        ),
    ]
    config = StudyConfig(users=2, executions=1, tasks=(task,))
    return StudyResult(config=config, programs=programs, seconds=90.0)


def test_the_report_tells_rates_distances_reasons_and_presses(result):
    lines = report(result).splitlines()
    assert "| contact-sorting | 100 % | 50 % | 50 % |" in lines
    # ground truth: the mean of the successful CIP and UIP states, x = 0.51
    assert "| contact-sorting | CIP | 2 | 1.0 cm | 1.0 cm |" in lines
    assert "| contact-sorting | UIP | 2 | 4.5 cm | 4.5 cm |" in lines
    assert "| contact-sorting | CIP | 2.0 | 1.0 | 5.0 |" in lines  # effort
    reasons = lines.index("- **contact-sorting, SBP** (1 failed):")
    assert lines[reasons + 1] == (
        "  - 1 x occupied: entered the alternative in its phase 'before grasp', "
        "then gripper anomaly"
    )
    assert (
        "  - 1 x occupied: pressed before the robot could sense it; chose s1B, "
        "wrench anomaly" in lines
    )
    assert (
        "- **contact-sorting**: 1 of 2 pressed before the robot could sense the new "
        "condition (0 of them succeeded); 1 after (1 succeeded)."
    ) in lines
    assert "Wall time 1.5 min for 18 task executions." in lines


def test_a_departure_from_the_paper_is_told_from_the_switches(result):
    (line,) = [x for x in report(result).splitlines() if x.startswith("- contact-sorting, SBP")]
    assert line.startswith("- contact-sorting, SBP: 50 %: a departure (the paper: high).")
    assert "1 times in its phase 'before grasp'" in line
    assert "to the entry state 42.9 cm (Mahalanobis 83)" in line
    assert "while holding the object 13.9 cm (Mahalanobis 138)" in line
    assert "the Mahalanobis distance favours uncertain states" in line
    assert "degrees it turns while holding" not in line  # the alternative hardly turns


def test_the_report_of_the_results_json_is_the_report_of_the_result(result):
    data = json.loads(json.dumps(result.to_dict()))
    assert report(data) == report(result)
    assert StudyResult.from_dict(data).to_dict() == data
    del data["programs"]
    with pytest.raises(ValueError, match="study results need 'programs'"):
        report(data)


def test_the_shipped_report_is_the_report_of_the_shipped_results():
    data = json.loads((DOCS / "results.json").read_text())
    assert report(data) == (DOCS / "report.md").read_text()
