"""A shipped learned task inside your own py_trees tree, on the simulated robot.

The box-sorting task ships with cip_bt (``cip-bt trees`` lists the shipped tasks). Here
it is one behaviour of a host tree, between the host's own "wait for the box" and
"report", and runs in the simulated cell for a small heavy box and a wide light one:

    python examples/learned_task_in_your_tree.py
"""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from cip_bt import TaskGraph, TaskTree
from cip_bt.data import shipped_tree
from cip_bt.sim import make_world

graph = TaskGraph.load(shipped_tree("box-sorting"))


def run(condition: str) -> None:
    """Sort one box of ``condition`` with the host tree; print what happened."""
    with make_world("box-sorting", condition=condition, seed=0) as world:
        with TaskTree(graph, world.robot, namespace="/cell/sorting") as task:
            wait = py_trees.behaviours.TickCounter("wait for the box", 5, Status.SUCCESS)
            report = py_trees.behaviours.Success("report")
            root = py_trees.composites.Sequence("cell", memory=True, children=[wait, task, report])
            tree = py_trees.trees.BehaviourTree(root)
            ticks = 0
            try:
                while root.status in (Status.INVALID, Status.RUNNING) and ticks < 50 * 60:
                    tree.tick()  # one tick per 50 Hz control period
                    world.step()  # the robot moves for one period
                    ticks += 1
            finally:
                tree.shutdown()  # whatever ended the loop: a running task holds the robot
            for _ in range(25):  # let the box come to rest
                world.step()
            chosen = ", ".join(f"{d.decision} -> {d.chosen}" for d in task.trace)
            print(f"{condition}: {root.status.name} after {ticks} ticks; decisions: {chosen}; "
                  f"anomaly: {task.anomaly}; box at its spot: {world.success()}")


if __name__ == "__main__":
    print(graph.summary())
    for condition in ("small-heavy", "wide-light"):
        run(condition)
