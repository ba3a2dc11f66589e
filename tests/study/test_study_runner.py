"""The study's configuration, determinism, and a small study end to end."""

from __future__ import annotations

import json

import pytest

from cip_bt.study import (
    Job,
    SimulatedUser,
    StudyConfig,
    StudyResult,
    report,
    run_program,
    run_study,
)
from cip_bt.study.perception import BELIEF_CUES


def test_bad_configurations_are_named():
    with pytest.raises(ValueError, match="users must be >= 1, got 0"):
        StudyConfig(users=0)
    with pytest.raises(ValueError, match="workers must be >= 1, got 0"):
        StudyConfig(workers=0)
    with pytest.raises(TypeError, match="executions must be an int, got float 2.5"):
        StudyConfig(executions=2.5)
    with pytest.raises(TypeError, match="users must be an int, got str '3'"):
        StudyConfig(users="3")
    with pytest.raises(ValueError, match=r"unknown methods \['XYZ'\]"):
        StudyConfig(methods=("CIP", "XYZ"))
    with pytest.raises(ValueError, match=r"unknown tasks \['kitchen'\]"):
        StudyConfig(tasks=("kitchen",))
    with pytest.raises(ValueError, match="protocol must be one of"):
        StudyConfig(protocol="lenient")
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1\)"):
        StudyConfig(alpha=1.0)
    with pytest.raises(ValueError, match=r"unknown user parameters \['mood'\]"):
        StudyConfig(fixed=(("mood", "happy"),))


def test_a_configuration_reads_back_from_its_plain_form():
    config = StudyConfig(users=3, protocol="paper", fixed=(("turn", "lift"),), spacing=0.2)
    assert StudyConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    with pytest.raises(ValueError, match=r"unknown study settings \['colour'\]"):
        StudyConfig.from_dict({"colour": 1})


def _plain(program):
    data = program.to_dict()
    data.pop("seconds")
    return data


@pytest.mark.slow
def test_the_same_job_gives_the_same_result():
    job = Job(user=1, task="reorientation", method="UIP", config=StudyConfig(seed=3, executions=1))
    first, second = run_program(job), run_program(job)
    assert _plain(first) == _plain(second)
    presses = first.details["presses"]
    # the first press comes at the cue of the user's belief (sight: what they see, ...)
    assert presses and presses[0]["cue"] == BELIEF_CUES[job.simulated_user.profile.belief]
    for press in presses:  # every press is recorded against t_sense, never set from it
        if press["pressed"] and "t_sense_tick" in press:
            assert press["offset_s"] == pytest.approx((press["tick"] - press["t_sense_tick"]) / 50)


@pytest.mark.slow
def test_a_small_study_runs_and_writes_its_results(tmp_path):
    config = StudyConfig(users=2, executions=1, seed=0, workers=2, tasks=("reorientation",))
    lines = []
    result = run_study(config, out=tmp_path, progress=lines.append)
    assert len(result.programs) == 2 * 3 and len(lines) == 6
    data = json.loads((tmp_path / "results.json").read_text())
    for task in config.tasks:
        for method in config.methods:
            cell = data["successes"][task][method]
            assert cell["programs"] == 2 and cell["ci95"][0] <= cell["rate"] <= cell["ci95"][1]
            mine = [p for p in result.programs if (p.task, p.method) == (task, method)]
            assert len(mine) == config.users
            # a program succeeds when all its executions do; the rate counts programs
            assert all(p.success == all(e["success"] for e in p.executions) for p in mine)
            assert cell["successes"] == sum(p.success for p in mine)
        assert set(data["tests"][task]) == {"cochran_q", "p", "mcnemar"}
        assert all("p_holm" in v for v in data["tests"][task]["mcnemar"].values())
    budget = config.budget
    for program in result.programs:
        assert program.demonstrations <= budget.demonstrations
        assert program.programming_runs <= budget.executions
        assert program.rounds["stopped"] in ("clean", "patience", "executions", "demonstrations")
        assert program.thresholds and all(
            r["used"][m] >= r["raw"][m] for r in program.thresholds for m in r["raw"]
        )
        assert len(program.executions) == 2  # one per condition
    assert data["users"] == [SimulatedUser(u, 0).profile.to_dict() for u in range(2)]
    spread = data["population"]["reorientation"]["aligned"]
    assert spread["users"] == 2 and spread["between_users"]["position_mm"]["n"] == 1
    for name in ("report.md", "success_rates.png", "decision_states.png", "uip_presses.png"):
        assert (tmp_path / name).stat().st_size > 0
    text = (tmp_path / "report.md").read_text()
    assert "Cochran's Q" in text and "### Point by point" in text
    again = StudyResult.from_dict(data)
    assert again.to_dict() == data and report(data) == text
    assert (tmp_path / "graphs" / "reorientation" / "user00" / "graph.yaml").exists()
