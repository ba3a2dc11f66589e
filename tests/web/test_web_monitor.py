"""serve(): the live page of a task tree a host application ticks."""

from __future__ import annotations

import py_trees
import pytest
from web_client import request

from cip_bt.task_tree import TaskTree
from cip_bt.testing import grasp_robot
from cip_bt.web import serve


def test_a_host_tree_is_watched_through_its_post_tick_handler(taught):
    graph = taught.graph
    robot = grasp_robot(graph.action("s1A").model, "wide")
    with TaskTree(graph, robot) as task, serve(task) as monitor:
        tree = py_trees.trees.BehaviourTree(task)
        tree.add_post_tick_handler(monitor.post_tick)
        base = monitor.url.rstrip("/")
        seen = []
        for _ in range(60):
            tree.tick()
            robot.step()
        monitor.watch.publish()
        seen.append(request("GET", f"{base}/api/state").json)
        while task.status == py_trees.common.Status.RUNNING:
            tree.tick()
            robot.step()
        monitor.watch.publish()
        seen.append(request("GET", f"{base}/api/state").json)
        answer = request("POST", f"{base}/api/questions/q1/answer", body={"choice": "x"})
    running, done = seen
    assert running["mode"] == "monitor" and running["running"] == "s1A"
    assert running["step"] == 59 and running["question"] is None and running["teleop"] is None
    assert set(running["ratios"]) == {"pose", "wrench", "gripper"}
    assert done["status"] == "SUCCESS" and done["visited"] == ["s1A", "s1B"]
    assert done["revision"] == graph.revision and done["frame"] is None
    assert answer.status == 409 and monitor.errors == 0


def test_a_failing_watch_never_raises_into_the_host(taught, monkeypatch):
    graph = taught.graph
    robot = grasp_robot(graph.action("s1A").model, "wide")
    with TaskTree(graph, robot) as task, serve(task) as monitor:
        monkeypatch.setattr(monitor.watch, "after_tick", lambda: 1 / 0)
        tree = py_trees.trees.BehaviourTree(task)
        tree.add_post_tick_handler(monitor.post_tick)
        tree.tick()
        assert monitor.errors == 1 and task.status == py_trees.common.Status.RUNNING


@pytest.mark.slow
def test_the_camera_mirror_shows_the_world_as_it_moves():
    from cip_bt.sim import make_world
    from cip_bt.web.frames import MirrorCamera

    with make_world("box-sorting", seed=0) as world:
        camera = MirrorCamera(world, interval=0.0)
        try:
            assert camera.wait_first()
            first, number = camera.latest()
            assert first[:2] == b"\xff\xd8"  # a JPEG
            target = world.robot.measure()
            target[2] += 0.15
            for _ in range(200):
                world.robot.command(target)
                world.step()
                camera.after_tick(world)
                if camera.latest()[1] >= number + 3:
                    break
            frame, later = camera.latest()
            assert later >= number + 3 and frame != first
            world.reset("small-light")  # another condition: the mirror rebuilds too
            for _ in range(100):
                world.step()
                camera.after_tick(world)
            assert camera.latest()[1] > later
        finally:
            camera.close()
        assert not camera._process.is_alive()
