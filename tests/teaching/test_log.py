"""The session log."""

from __future__ import annotations

import pytest

from cip_bt.teaching import SessionLog


def test_log_records_and_echoes():
    lines = []
    log = SessionLog(echo=lines.append)
    log.add("demonstration", "the user demonstrates", n_steps=500)
    log.add("anomaly", "gripper at step 160", modality="gripper", t_anomaly=160)
    assert lines == ["the user demonstrates", "gripper at step 160"]
    assert log.count("anomaly") == 1
    assert log.to_dicts()[1] == {
        "kind": "anomaly", "text": "gripper at step 160", "modality": "gripper", "t_anomaly": 160,
    }
    with pytest.raises(ValueError, match="kind must be one of"):
        log.add("gossip", "nothing")
