"""The simulated users: their seeds and when they press UIP's button."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.study import EARLY_FRACTION, Job, SimulatedUser


def test_press_steps_follow_the_papers_shares():
    early = {}
    for task in EARLY_FRACTION:
        presses = [SimulatedUser(u, 0).press_step(task, 200, 600) for u in range(2000)]
        early[task] = np.mean([e for _, e in presses])
        steps = np.array([s for s, _ in presses])
        flags = np.array([e for _, e in presses])
        assert (steps[flags] < 200).all() and (steps[~flags] > 200).all()
        assert steps[flags].min() >= 200 - 75 and steps[~flags].max() <= 200 + 20
    assert early["reorientation"] == pytest.approx(13 / 21, abs=0.03)
    assert early["contact-sorting"] == pytest.approx(16 / 21, abs=0.03)


def test_a_press_stays_inside_the_action():
    user = SimulatedUser(4, 0)
    assert 10 <= user.press_step("reorientation", 3, 400)[0] <= 390
    assert 10 <= user.press_step("reorientation", 398, 400)[0] <= 390


def test_seeds_differ_per_user_and_task_and_a_job_uses_its_users():
    a, b = SimulatedUser(1, 3), SimulatedUser(2, 3)
    assert a.seed != b.seed and a.seed == SimulatedUser(1, 3).seed
    assert a.session_seed("reorientation") != a.session_seed("contact-sorting")
    job = Job(user=1, task="reorientation", method="UIP", executions=1, study_seed=3)
    assert job.simulated_user == a
    assert (job.user_seed, job.session_seed) == (a.seed, a.session_seed("reorientation"))
    same = Job(user=1, task="reorientation", method="CIP", executions=1, study_seed=3)
    assert same.session_seed == job.session_seed  # every method sees the same placements
