"""Status tables: the status of every node of a tree after each tick, py_trees style.

A table is one row per tick, a row the statuses of the nodes named, in that order.
``runs`` folds equal consecutive rows into ``(row, count)``, so that a test states the
status of every node after every tick of a few hundred ticks in a few lines.
"""

from __future__ import annotations

from collections.abc import Sequence

import py_trees
from py_trees.common import Status

from cip_bt.testing import FakeRobot

R, S, F, N = Status.RUNNING, Status.SUCCESS, Status.FAILURE, Status.INVALID
"""Running, success, failure, and N for not running (INVALID)."""

Row = tuple[Status, ...]

ANOMALY_AT = 79
"""Where :func:`push_down` makes s1 stop: e = 30 samples over threshold end at step 79."""


def push_down(robot: FakeRobot) -> FakeRobot:
    """f_z 30 N lower than learned from step 50 on: a wrench anomaly at :data:`ANOMALY_AT`."""
    return robot.deviate("fz", -30.0, start=50)


def nodes(root: py_trees.behaviour.Behaviour, names: Sequence[str]) -> list:
    """The nodes of ``root`` (itself included) called ``names``, in that order."""
    by_name = {node.name: node for node in root.iterate()}
    return [by_name[name] for name in names]


def row(watched: Sequence[py_trees.behaviour.Behaviour]) -> Row:
    """The statuses of ``watched`` now."""
    return tuple(node.status for node in watched)


def tick(
    root: py_trees.behaviour.Behaviour,
    robot: FakeRobot,
    watched: Sequence[py_trees.behaviour.Behaviour],
    ticks: int,
    *,
    until_done: bool = False,
) -> list[Row]:
    """Tick ``root`` ``ticks`` times (or until it is no longer RUNNING), the robot
    advancing one step after each; the table."""
    table = []
    for _ in range(ticks):
        root.tick_once()
        table.append(row(watched))
        robot.step()
        if until_done and root.status != Status.RUNNING:
            break
    return table


def run(
    root: py_trees.behaviour.Behaviour,
    robot: FakeRobot,
    watched: Sequence[py_trees.behaviour.Behaviour],
) -> list[Row]:
    """Tick ``root`` as :func:`tick` does until it ends (at most 2000 ticks); the table."""
    return tick(root, robot, watched, 2000, until_done=True)


def runs(table: Sequence[Row]) -> list[tuple[Row, int]]:
    """``table`` with equal consecutive rows folded into ``(row, count)``."""
    out: list[tuple[Row, int]] = []
    for current in table:
        if out and out[-1][0] == current:
            out[-1] = (current, out[-1][1] + 1)
        else:
            out.append((current, 1))
    return out
