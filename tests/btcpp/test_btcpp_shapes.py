"""The exporter on the graphs beyond the paper's: a shared rest is written once per way
in and runs as in py_trees; a decision on several modalities names them all; a loop is
refused with the reason."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest
from shapes import SmallObjectRobot

from cip_bt.btcpp import from_xml, to_xml
from cip_bt.btcpp.compare import run_from_xml, run_py_trees
from cip_bt.graph import GraphError
from cip_bt.testing import FakeRobot


def test_a_graph_with_a_loop_is_refused_with_the_reason(loop_graph):
    with pytest.raises(GraphError, match=r"has loops \(s3 -> m1 \(retries 3\)\).*py_trees"):
        to_xml(loop_graph)


def test_a_shared_rest_is_written_once_for_each_way_in(merge_graph):
    root = ET.fromstring(to_xml(merge_graph))
    task = root.find("BehaviorTree")
    tracked = [e.tag[9:] for e in task.iter() if e.tag.startswith("CipTrack.")]
    assert sorted(tracked) == ["s1A", "s1BA", "s1BB", "s1BB", "s4"]


@pytest.mark.parametrize(("until", "branch"), [(240, "s4"), (0, "s1BA")])
def test_a_shared_rest_runs_from_the_xml_as_in_py_trees(merge_graph, until, branch):
    outcomes = []
    for run in (run_py_trees, run_from_xml):
        robot = SmallObjectRobot(merge_graph.action("s1A").model.mean[0], until=until)
        outcomes.append(run(merge_graph, robot, step=robot.step))
    assert outcomes[0] == outcomes[1]
    assert outcomes[0].status == "SUCCESS" and outcomes[0].path == (branch,)


def test_several_modalities_are_one_port(extended_graph, s2_model):
    anomaly = {"action": "s1B", "t_thresh": 2, "t_anomaly": 31, "modality": "wrench"}
    extended_graph.add_branch("ds1", s2_model, anomaly=anomaly)
    text = to_xml(extended_graph)
    task = ET.fromstring(text).find("BehaviorTree")
    (decide,) = [e for e in task.iter("SubTree") if e.get("ID") == "CipDecide.ds1"]
    assert decide.get("modality") == "gripper+wrench"
    robot = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    assert from_xml(text, extended_graph, robot) is not None
    with pytest.raises(
        ValueError, match="modality 'gripper', but ds1 decides on 'gripper\\+wrench'"
    ):
        from_xml(text.replace("gripper+wrench", "gripper"), extended_graph, robot)


def test_a_shared_rest_runs_in_btcpp_as_in_py_trees(merge_graph):
    pytest.importorskip("behaviortreepy")
    from cip_bt.btcpp.compare import run_btcpp

    for until in (240, 0):
        outcomes = []
        for run in (run_py_trees, run_btcpp):
            robot = SmallObjectRobot(merge_graph.action("s1A").model.mean[0], until=until)
            outcomes.append(run(merge_graph, robot, step=robot.step))
        assert outcomes[0] == outcomes[1]
