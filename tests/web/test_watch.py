"""Watching a task tree: the trace of the running action, the anomaly's own tick, the
statuses and the graph published for the page."""

from __future__ import annotations

import pytest

from cip_bt.task_tree import TaskTree
from cip_bt.testing import grasp_robot
from cip_bt.web.hub import Hub
from cip_bt.web.svg import STATUS_LETTERS, graph_source, statuses, tree_source
from cip_bt.web.watch import TreeWatch


def _watched_run(graph, condition, *, push=False):
    hub = Hub(mode="monitor", title="t")
    robot = grasp_robot(graph.action("s1A").model, condition)
    if push:
        robot.deviate("fz", -20.0, start=60)  # something pulls down from step 60
    tree = TaskTree(graph, robot)
    watch = TreeWatch(hub, tree=lambda: tree, interval=0.0)
    while True:
        tree.tick_once()
        watch.after_tick()
        if tree.status.name != "RUNNING":
            break
        robot.step()
    watch.after_tick()  # the world steps on after the task ends (settling)
    return hub, tree


def test_the_trace_follows_each_action_and_ends_with_the_anomalys_own_tick(taught):
    hub, tree = _watched_run(taught.graph, "wide", push=True)
    trace = hub.trace_since(0, 0)
    anomaly = tree.anomaly
    assert anomaly is not None and trace["action"] == anomaly.action
    assert trace["anomaly"]["t_anomaly"] == anomaly.t_anomaly
    last = trace["rows"][-1]
    assert last[0] == anomaly.t_anomaly
    assert last[1:4] == pytest.approx([anomaly.ratios[m] for m in ("pose", "wrench", "gripper")])
    steps = [row[0] for row in trace["rows"]]
    assert steps == list(range(int(steps[0]), anomaly.t_anomaly + 1))
    values = hub.values()
    assert values["visited"][-1] == anomaly.action and values["running"] is None
    assert values["status"] == "FAILURE"


def test_a_successful_run_publishes_the_path_and_every_nodes_status(taught):
    hub, tree = _watched_run(taught.graph, "wide")
    values = hub.values()
    assert values["visited"] == ["s1A", "s1B"] and values["status"] == "SUCCESS"
    assert values["tree_revision"] == taught.graph.revision
    assert values["statuses"] == statuses(tree)
    assert set(values["statuses"].values()) <= set(STATUS_LETTERS.values())
    assert hub.graph()["revision"] == taught.graph.revision
    assert hub.tree()["layout"] == 1 and hub.tree()["source"] == tree_source(tree)
    assert hub.trace_since(0, 0)["anomaly"] is None


def test_the_sources_name_every_node_and_action(taught):
    graph = taught.graph
    source = graph_source(graph)
    for name in graph.actions:
        assert f'id="action-{name}"' in source
    for node in graph.nodes:
        assert f'id="node-{node}"' in source
    with TaskTree(graph, grasp_robot(graph.action("s1A").model, "wide")) as tree:
        text = tree_source(tree)
        assert all(f'id="bt-{n.id.hex}"' in text for n in tree.iterate())
