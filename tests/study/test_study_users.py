"""The simulated users: their parameters from named distributions, their seeds."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.sim.manner import PATHS, TURNS, Manner
from cip_bt.study import POPULATION, Job, SimulatedUser, StudyConfig, UserProfile
from cip_bt.study.distributions import Choice, LogNormal, Uniform, Weighted
from cip_bt.study.perception import BELIEFS


def test_every_parameter_comes_from_its_named_distribution():
    profiles = [SimulatedUser(u, 0).profile for u in range(400)]
    for name, distribution in POPULATION.items():
        values = [getattr(p, name) for p in profiles]
        if isinstance(distribution, Uniform):
            assert distribution.low <= min(values) and max(values) <= distribution.high
            # uniform: about a quarter in each quarter of the range
            quarter = distribution.low + 0.25 * (distribution.high - distribution.low)
            assert 0.17 < np.mean(np.array(values) < quarter) < 0.33, name
        elif isinstance(distribution, LogNormal):
            assert distribution.low <= min(values) and max(values) <= distribution.high
            assert np.median(values) == pytest.approx(distribution.median, rel=0.08), name
        else:
            assert isinstance(distribution, (Choice, Weighted))
            counts = {o: values.count(o) for o in distribution.options}
            assert min(counts.values()) > 400 / len(counts) * 0.6, (name, counts)
    assert POPULATION["turn"].options == TURNS and POPULATION["path"].options == PATHS
    assert POPULATION["belief"] == Weighted(BELIEFS, (0.25,) * 4)


def test_the_share_of_sight_believers_moves_only_who_believes_in_sight():
    def beliefs(share):
        config = StudyConfig(sight_share=share)
        return [config.user(u).profile.belief for u in range(200)]

    default, none, half, every = beliefs(None), beliefs(0.0), beliefs(0.5), beliefs(1.0)
    assert default == [SimulatedUser(u, 0).profile.belief for u in range(200)]
    assert "sight" not in none and set(every) == {"sight"}
    assert 0.4 < half.count("sight") / 200 < 0.6
    # a user who does not believe in sight holds the same belief at every share
    for a, b in zip(none, half, strict=True):
        assert b in ("sight", a)
    config = StudyConfig(sight_share=0.5)
    drawn, default = config.user(3).profile.to_dict(), SimulatedUser(3, 0).profile.to_dict()
    del drawn["belief"], default["belief"]
    assert drawn == default
    with pytest.raises(ValueError, match=r"sight_share must be in \[0, 1\]"):
        StudyConfig(sight_share=1.5)
    with pytest.raises(ValueError, match="sum to 1"):
        Weighted(("a", "b"), (0.5, 0.6))


def test_a_profile_is_the_users_own_and_fixed_parameters_apply_to_all():
    a, b = SimulatedUser(1, 3).profile, SimulatedUser(2, 3).profile
    assert a == SimulatedUser(1, 3).profile and a != b
    fixed = SimulatedUser(1, 3, fixed=(("turn", "lift"),)).profile
    assert fixed.turn == "lift"
    # each parameter has a stream of its own: fixing one changes no other
    assert {k: v for k, v in fixed.to_dict().items() if k != "turn"} == {
        k: v for k, v in a.to_dict().items() if k != "turn"
    }
    assert UserProfile.from_dict(a.to_dict()) == a
    with pytest.raises(ValueError, match=r"unknown user parameters \['colour'\]"):
        UserProfile.draw(0, fixed={"colour": "red"})
    with pytest.raises(ValueError, match="a user profile needs"):
        UserProfile.from_dict({"speed": 1.0})


def test_the_manner_carries_the_profile_to_the_demonstrator():
    profile = SimulatedUser(4, 0).profile
    manner = profile.manner()
    assert isinstance(manner, Manner) and not manner.is_default
    assert manner.turn == profile.turn and manner.tremor == profile.tremor
    assert manner.pauses == (0.05, profile.pause_max)
    with pytest.raises(ValueError, match="Manner.turn must be one of"):
        Manner(turn="spin")


def test_seeds_differ_per_user_and_task_and_a_job_uses_its_users():
    a, b = SimulatedUser(1, 3), SimulatedUser(2, 3)
    assert a.seed != b.seed and a.seed == SimulatedUser(1, 3).seed
    assert a.session_seed("reorientation") != a.session_seed("contact-sorting")
    config = StudyConfig(seed=3)
    job = Job(user=1, task="reorientation", method="UIP", config=config)
    assert job.simulated_user == a
    assert (job.user_seed, job.session_seed) == (a.seed, a.session_seed("reorientation"))
    same = Job(user=1, task="reorientation", method="CIP", config=config)
    assert same.session_seed == job.session_seed  # every method sees the same placements
    first = a.press_rng("reorientation", 0).random()
    assert first == a.press_rng("reorientation", 0).random()
    assert first != a.press_rng("reorientation", 1).random()
