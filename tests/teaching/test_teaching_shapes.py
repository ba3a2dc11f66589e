"""Teaching with new branches, merges and loops, without a simulation: the teachers'
rules and dialog, executions of loops (records, descriptions, bringing the robot back
to a later pass)."""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
import pytest
from py_trees.common import Status
from shapes import SmallObjectRobot

from cip_bt.graph import MergeMatch
from cip_bt.records import RetryLimitRecord, RetryRecord
from cip_bt.state import POSITION, STATE_DIM
from cip_bt.task_tree import TaskTree
from cip_bt.teaching import Execution, RecordedTeacher, ScriptedTeacher, TerminalTeacher, execute
from cip_bt.teaching.teacher import hover_state


def match(*, loop: bool, worst: float = 0.4) -> MergeMatch:
    ratios = {"pose": worst, "wrench": 0.1, "gripper": 0.2}
    return MergeMatch(action="s2", into="s1A", step=61, ratios=ratios, node=None, loop=loop)


@pytest.mark.parametrize(
    ("backed_off", "loop", "accepted"),
    [(True, True, True), (True, False, False), (False, True, False), (False, False, False)],
)
def test_the_scripted_user_merges_only_the_loop_its_back_off_meant(backed_off, loop, accepted):
    teacher = ScriptedTeacher(seed=0)
    teacher._backed_off = backed_off
    assert teacher.merge(match(loop=loop), world=None, graph=None) is accepted


def test_a_recorded_teacher_leaves_the_merge_to_its_person():
    teacher = ScriptedTeacher(seed=0)
    teacher._backed_off = True
    recorded = RecordedTeacher(teacher, np.tile(_still(0.3), (60, 1)))
    assert recorded.merge(match(loop=True), world=None, graph=None) is True


def _still(z: float, x: float = 0.5) -> np.ndarray:
    state = np.zeros(STATE_DIM)
    state[POSITION] = (x, -0.25, z)
    state[3] = 1.0
    return state


def test_the_hover_state_is_where_the_hand_rested_above_the_spot_before_it_came_down():
    # home (0.45, 0.0, 0.30) -> above the spot (0.5, -0.25, 0.185), at rest there,
    # then straight down to 0.085, with a slowly ending move and a slowly starting one
    s = np.linspace(0.0, 1.0, 60)[:, None]
    ease = s * s * (3 - 2 * s)
    home, above, grasp = _still(0.30, 0.45), _still(0.185), _still(0.085)
    home[1] = 0.0
    moving = home + ease * (above - home)
    down = above + ease * (grasp - above)
    measured = np.concatenate([moving, down[1:]])
    hover = hover_state(measured)
    assert hover is not None
    assert np.allclose(hover[POSITION], above[POSITION], atol=1e-3)
    assert hover_state(np.tile(grasp, (20, 1))) is None  # never above where it stopped


def test_the_terminal_asks_whether_to_merge_with_the_match_distance():
    answers = io.StringIO("maybe\ny\n")
    out = io.StringIO()
    teacher = TerminalTeacher(input=answers, output=out)
    assert teacher.merge(match(loop=True, worst=0.41), world=None, graph=None) is True
    text = out.getvalue()
    assert "The new action s2 ends where s1A at step 61 is" in text
    assert "D/epsilon pose        0.41" in text and "Largest D/epsilon 0.41 (at most 1)" in text
    assert "a loop back to it" in text and "at most 3 times per run" in text
    assert "please answer y or n (got 'maybe')" in text
    no = TerminalTeacher(input=io.StringIO("n\n"), output=io.StringIO())
    assert no.merge(match(loop=False), world=None, graph=None) is False
    with pytest.raises(EOFError):
        TerminalTeacher(input=io.StringIO(""), output=io.StringIO()).merge(
            match(loop=False), world=None, graph=None
        )


def test_an_execution_tells_its_retries_and_its_limit():
    plain = Execution(condition="late", seed=1, status=Status.SUCCESS, success=True, ticks=500)
    assert "retr" not in plain.describe() and "retries" not in plain.to_dict()
    retry = RetryRecord(loop="m1", action="s2", retry=1, retries=3)
    once = Execution(
        condition="late", seed=1, status=Status.SUCCESS, success=True, ticks=800,
        retries=[retry],
    )  # fmt: skip
    assert once.describe() == "late: task success (1 retry: s2 -> m1) after 16.0 s; goal reached"
    assert once.to_dict()["retries"] == [retry.to_dict()]
    limit = RetryLimitRecord(loop="m1", action="s2", retries=3)
    failed = Execution(
        condition="late", seed=1, status=Status.FAILURE, success=False, ticks=900,
        retries=[retry] * 3, retry_limit=limit,
    )  # fmt: skip
    assert failed.describe().startswith(
        "late: retry limit reached: s2 led back to m1 once more after 3 retries (3 retries"
    )
    assert failed.to_dict()["retry_limit"] == {"loop": "m1", "action": "s2", "retries": 3}


@dataclass
class _World:
    """Enough of a World for :func:`execute`: a FakeRobot stepped once per tick."""

    robot: SmallObjectRobot
    condition: str = "small"
    seed: int = 0

    def step(self) -> None:
        self.robot.step()

    def success(self) -> bool:
        return True


def test_execute_brings_the_robot_back_to_a_later_pass_of_a_loop(loop_graph):
    robot = SmallObjectRobot(loop_graph.action("s1AA").model.mean[0], until=None)
    task = TaskTree(loop_graph, robot)
    first = execute(task, _World(robot))
    assert first.retry_limit is not None and len(first.retries) == 3
    assert first.anomaly is None and first.anomaly_pass == 1
    robot.t = 0
    back = execute(task, _World(robot), stop_at=("s1AB", 5, 2))
    assert back.status == Status.RUNNING and len(back.retries) == 1
    trackers = [n for n in task.iterate() if getattr(n, "action", None) == "s1AB"]
    assert trackers[0].last_step == 5
    n = {name: a.n_steps for name, a in loop_graph.actions.items()}
    assert back.ticks == n["s1AA"] + n["s1AB"] + n["s3"] - 2 + 6  # the pass began a tick on
    assert robot.holds[-1] == back.ticks - 1  # held there, once


def test_the_pass_an_anomaly_came_in_is_counted(loop_graph):
    robot = SmallObjectRobot(loop_graph.action("s1AA").model.mean[0], until=None)
    n = {name: a.n_steps for name, a in loop_graph.actions.items()}
    second_pass = n["s1AA"] + n["s1AB"] + n["s3"] - 2
    robot.deviate("fz", -20.0, start=second_pass + 10)
    execution = execute(TaskTree(loop_graph, robot), _World(robot))
    assert execution.anomaly.action == "s1AB" and execution.anomaly_pass == 2
    assert execution.to_dict()["anomaly_pass"] == 2
