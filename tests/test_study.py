"""The simulated user study: its statistics, determinism, and a small study end to end."""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np
import pytest

from cip_bt.study import (
    EARLY_FRACTION,
    Job,
    StudyConfig,
    cochrans_q,
    mcnemar,
    press_step,
    run_program,
    run_study,
)


def test_cochrans_q_matches_the_formula():
    outcomes = np.array([[1, 1, 0], [1, 0, 0], [1, 1, 1], [0, 0, 0], [1, 0, 0]])
    q, p = cochrans_q(outcomes)
    assert q == pytest.approx(14 / 3)  # 2 (3 * 21 - 49) / (21 - 15)
    assert p == pytest.approx(np.exp(-q / 2))  # chi-square with 2 degrees of freedom
    assert cochrans_q(np.ones((4, 3))) == (0.0, 1.0)


def test_mcnemar_is_the_exact_binomial_test_on_discordant_pairs():
    a = np.array([1] * 8 + [0] + [1] * 3 + [0] * 2)
    b = np.array([0] * 8 + [1] + [1] * 3 + [0] * 2)
    assert mcnemar(a, b) == (8, 1, pytest.approx(2 * 10 / 512))
    assert mcnemar(a, a)[2] == 1.0


def test_press_steps_follow_the_papers_shares():
    early = {}
    for task in EARLY_FRACTION:
        presses = [press_step(Job(u, task, "UIP", 1, 0), 200, 600) for u in range(2000)]
        early[task] = np.mean([e for _, e in presses])
        steps = np.array([s for s, _ in presses])
        flags = np.array([e for _, e in presses])
        assert (steps[flags] < 200).all() and (steps[~flags] > 200).all()
        assert steps[flags].min() >= 200 - 75 and steps[~flags].max() <= 200 + 20
    assert early["reorientation"] == pytest.approx(13 / 21, abs=0.03)
    assert early["contact-sorting"] == pytest.approx(16 / 21, abs=0.03)


def test_bad_configurations_are_named():
    with pytest.raises(ValueError, match="users must be at least 1"):
        StudyConfig(users=0)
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
            assert 0.0 <= data["success_rates"][task][method] <= 1.0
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
    report = (tmp_path / "report.md").read_text()
    assert "Cochran's Q" in report and "Against the paper" in report
    assert (tmp_path / "graphs" / "reorientation" / "user00" / "graph.yaml").exists()
    assert "success rate" in result.table()
