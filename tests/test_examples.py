"""The examples run as users would run them."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_embed_in_host_tree(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["embed_in_host_tree.py"])
    module = runpy.run_path(str(EXAMPLES / "embed_in_host_tree.py"), run_name="example")
    assert module["main"]([]) == 0
    out = capsys.readouterr().out
    assert "wide: host SUCCESS" in out and "ds1 -> s1B" in out
    assert "small: host SUCCESS" in out and "ds1 -> s2" in out


def test_readme_fake_robot_snippet():
    import py_trees

    from cip_bt import TaskGraph, TaskTree
    from cip_bt.data import shipped_tree
    from cip_bt.testing import FakeRobot, tick_until_done

    graph = TaskGraph.load(shipped_tree("box-sorting"))
    robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
    robot.deviate("fz", -20.0, start=60)
    task = TaskTree(graph, robot)
    result = tick_until_done(task, step=robot.step)
    assert result.status == py_trees.common.Status.FAILURE
    assert task.anomaly.modality == "wrench" and task.anomaly.t_thresh == 60
