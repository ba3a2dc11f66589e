"""The study's configuration, determinism, and a small study end to end."""

from __future__ import annotations

import json
from dataclasses import asdict

import pytest

from cip_bt.study import Job, StudyConfig, StudyResult, report, run_program, run_study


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


@pytest.mark.slow
def test_the_same_job_gives_the_same_result():
    job = Job(user=1, task="reorientation", method="UIP", executions=1, study_seed=3)
    first, second = run_program(job), run_program(job)
    a, b = asdict(first), asdict(second)
    a.pop("seconds"), b.pop("seconds")
    assert a == b


@pytest.mark.slow
def test_a_small_study_runs_and_writes_its_results(tmp_path):
    config = StudyConfig(users=3, executions=1, seed=0, workers=2)
    lines = []
    result = run_study(config, out=tmp_path, progress=lines.append)
    assert len(result.programs) == 3 * 2 * 3 and len(lines) == 18
    data = json.loads((tmp_path / "results.json").read_text())
    for task in config.tasks:
        for method in config.methods:
            mine = [p for p in result.programs if (p.task, p.method) == (task, method)]
            assert len(mine) == config.users
            # a program succeeds when all its executions do; the rate counts programs
            assert all(p.success == all(e["success"] for e in p.executions) for p in mine)
            succeeded = sum(p.success for p in mine)
            assert data["success_rates"][task][method] == succeeded / config.users
        assert data["success_rates"][task]["CIP"] == 1.0  # the paper's claim holds here too
        assert set(data["tests"][task]) == {"cochran_q", "p", "mcnemar"}
        assert len(data["tests"][task]["mcnemar"]) == 3
    for program in result.programs:
        method = program.method
        if method == "SBP":
            assert program.demonstrations == 2 and not program.decision_states
        elif method == "UIP":
            assert program.interactions == 1 and len(program.decision_states) == 1
            assert program.decision_states[0]["split_step"] == program.details["press"]
        else:
            assert program.demonstrations >= 2
        assert len(program.executions) == 2  # one per condition
    # CIP's decision states sit where an anomaly was sensed: near their ground truth
    errors = data["decision_state_errors"]
    for task in config.tasks:
        cip = errors[task]["methods"]["CIP"]["distances_m"]
        assert cip and max(cip) < 0.05
    for name in ("report.md", "success_rates.png", "decision_states.png"):
        assert (tmp_path / name).stat().st_size > 0
    text = (tmp_path / "report.md").read_text()
    assert "Cochran's Q" in text and "Against the paper" in text
    # results.json holds everything: read back, it gives the same results and report
    again = StudyResult.from_dict(data)
    assert again.to_dict() == data and report(data) == text
    assert (tmp_path / "graphs" / "reorientation" / "user00" / "graph.yaml").exists()
    assert "success rate" in result.table()
