"""The spread of demonstrations: between users, between one user's, against a repetition;
and the environments results.json keeps once each."""

from __future__ import annotations

import json

import numpy as np

from cip_bt.study import ProgramResult, StudyConfig, StudyResult
from cip_bt.study.population import demonstration_spread


def _series(rng: np.random.Generator, offset: float) -> np.ndarray:
    t = np.linspace(0.0, 1.0, 80)[:, None]
    out = np.zeros((80, 15))
    out[:, :3] = t * [0.3, 0.1, 0.2] + offset + rng.normal(0.0, 1e-4, (80, 3))
    out[:, 3] = 1.0
    return out


def test_one_users_demonstrations_lie_between_a_repetition_and_another_user():
    rng = np.random.default_rng(0)
    programs = []
    for user, where in enumerate((0.0, 0.05)):  # two users 5 cm apart
        first = _series(rng, where)
        repetition = first + 1e-4
        more = [_series(rng, where + 0.005 * k) for k in (1, 2)]  # 5 and 10 mm off
        program = ProgramResult(user, "reorientation", "SBP", True)
        program.series = {"aligned": (first, repetition, *more)}
        programs.append(program)
    entry = demonstration_spread(programs)["reorientation"]["aligned"]
    between = entry["between_users"]["position_mm"]
    own = entry["between_demonstrations"]["position_mm"]
    repeat = entry["within_user"]["position_mm"]
    assert between["n"] == 1 and own["n"] == 6 and repeat["n"] == 2  # 3 pairs a user
    assert repeat["max"] < own["min"] and own["max"] < between["min"]
    assert 40 < between["median"] < 60  # about the 50 mm between the users
    assert entry["demonstrations"]["median"] == 3


def test_results_json_keeps_each_environment_once():
    config = StudyConfig(users=2, executions=1, tasks=("reorientation",), methods=("CIP",))
    here = {"python": "3.11.7", "packages": {"numpy": "2.4.6"}}
    programs = [
        ProgramResult(u, "reorientation", "CIP", True, environment=dict(here)) for u in range(2)
    ]
    result = StudyResult(config=config, programs=programs, seconds=1.0)
    data = json.loads(json.dumps(result.to_dict()))
    assert data["environments"] == [here]
    assert [p["environment"] for p in data["programs"]] == [0, 0]
    again = StudyResult.from_dict(data)
    assert [p.environment for p in again.programs] == [here, here]
    assert again.to_dict() == data
