"""The command line's parts for the demos beyond the paper and for tasks with loops."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from cip_bt.cli import build_parser, run_record
from cip_bt.demo import PLANS
from cip_bt.records import RetryRecord
from cip_bt.teaching import Execution


def test_demo_takes_the_scene_of_a_demo(capsys):
    parser = build_parser()
    assert parser.parse_args(["demo"]).scene == "box-sorting"
    for scene in PLANS:
        assert parser.parse_args(["demo", "--scene", scene]).scene == scene
    with pytest.raises(SystemExit) as done:
        parser.parse_args(["demo", "--scene", "kitchen"])
    assert done.value.code == 2
    assert "invalid choice: 'kitchen'" in capsys.readouterr().err


def test_run_json_reports_a_loops_retries(loop_graph, extended_graph):
    retry = RetryRecord(loop="m1", action="s3", retry=1, retries=3)
    execution = Execution(
        condition="late", seed=0, status=Status.SUCCESS, success=True, ticks=10, retries=[retry]
    )
    record = run_record(execution, graph=loop_graph, scene="late-part", wall_s=0.1, code=0)
    assert record["retries"] == [retry.to_dict()] and record["retry_limit"] is None
    plain = run_record(execution, graph=extended_graph, scene="x", wall_s=0.1, code=0)
    assert "retries" not in plain and "retry_limit" not in plain
