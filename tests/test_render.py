"""Tests of the graphviz pictures."""

from __future__ import annotations

import pytest

from cip_bt import render
from cip_bt.task_tree import TaskTree
from cip_bt.testing import grasp_robot


def test_task_graph_picture_files(extended_graph, tmp_path):
    files = render.render_task_graph(extended_graph, tmp_path / "graph")
    assert [f.name for f in files] == ["graph.dot", "graph.svg", "graph.png"]
    source = files[0].read_text()
    assert "diamond" in source and "doublecircle" in source
    step = extended_graph.nodes["ds1"].split_step
    assert f"ds1\ngripper\ns1 @ {step}" in source
    duration = extended_graph.action("s2").duration
    assert f"s2\n{duration:.2f} s" in source
    assert files[1].read_text().lstrip().startswith(("<?xml", "<svg"))
    assert files[2].read_bytes()[:4] == b"\x89PNG"


def test_tree_picture_shows_selector_and_actions(extended_graph, tmp_path):
    task = TaskTree(extended_graph, grasp_robot(extended_graph.action("s1A").model, "wide"))
    files = render.render_tree(task, tmp_path / "tree.svg")
    source = files[0].read_text()
    assert files[0].name == "tree.dot"
    for name in ("ds1", "guard s1B", "guard s2", "s1A"):
        assert f'"{name}"' in source or name in source
    assert "octagon" in source  # the DecisionSelector keeps py_trees' selector look


def test_without_dot_writes_source_and_warns(extended_graph, tmp_path, monkeypatch):
    monkeypatch.setattr(render, "have_dot", lambda: False)
    with pytest.warns(UserWarning, match="'dot' binary not found"):
        files = render.render_task_graph(extended_graph, tmp_path / "graph")
    assert [f.name for f in files] == ["graph.dot"]


def test_a_task_graph_is_drawn_without_a_robot(extended_graph, tmp_path):
    from cip_bt.testing import FakeRobot

    drawn = render.render_tree(extended_graph, tmp_path / "graph_tree")[0].read_text()
    robot = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    task = TaskTree(extended_graph, robot, namespace="/with_robot")
    assert drawn == render.render_tree(task, tmp_path / "task_tree")[0].read_text()
    assert robot.commands == [] and robot.holds == []  # drawing ticks nothing


def test_the_drawing_stand_in_refuses_to_be_used(extended_graph):
    from py_trees.common import Status

    stand_in = render.DrawingOnly()
    for call in (stand_in.measure, stand_in.hold, lambda: stand_in.command(None)):
        with pytest.raises(RuntimeError, match="only to be drawn"):
            call()
    tree = render.drawing_tree(extended_graph)
    tree.tick_once()  # a tree built for a picture fails safely when ticked anyway
    assert tree.status == Status.FAILURE
    assert "only to be drawn" in tree.fault.reason
