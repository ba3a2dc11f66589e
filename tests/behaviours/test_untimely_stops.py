"""Stops that come at the wrong moment: from a signal handler in the middle of a robot
call, from another thread while a tick runs, a robot call that raises KeyboardInterrupt
or SystemExit, a robot call that does not return; and two tasks under one namespace.

After ``close()``, ``shutdown()`` or ``interrupt()`` returns, no robot call of the stopped
run is made any more and the task is not RUNNING; the robot is held after the last
command that reached it. The robots record every call in order (``events``).
"""

from __future__ import annotations

import gc
import os
import signal
import threading

import numpy as np
import pytest
from py_trees.common import Status

from cip_bt.errors import NamespaceError, RobotCheckError
from cip_bt.graph import TaskGraph
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, check_robot, tick_until_done

AT = 20
"""The step at which the untimely thing happens."""

posix_signals = pytest.mark.skipif(not hasattr(signal, "SIGALRM"), reason="POSIX signals")


class Recording(FakeRobot):
    """A fake robot that logs each command and hold, in order, with its step."""

    def __init__(self, initial: np.ndarray) -> None:
        super().__init__(initial)
        self.events: list[tuple[str, int]] = []

    def command(self, target: np.ndarray) -> None:
        super().command(target)
        self.events.append(("command", self.t))

    def hold(self) -> None:
        super().hold()
        self.events.append(("hold", self.t))

    def after(self, kind: str, index: int) -> list[tuple[str, int]]:
        """The events of ``kind`` after the ``index``-th event."""
        return [e for e in self.events[index + 1 :] if e[0] == kind]


class HookedCommand(Recording):
    """Calls ``hook()`` inside ``command()`` at step AT, before the command takes effect."""

    hook = staticmethod(lambda: None)

    def command(self, target: np.ndarray) -> None:
        if self.t == AT:
            self.hook()
        super().command(target)


def ticks(task: TaskTree, robot: FakeRobot, n: int) -> None:
    for _ in range(n):
        task.tick_once()
        robot.step()


@pytest.fixture()
def graph(s1_model) -> TaskGraph:
    return TaskGraph.from_action(s1_model, task_name="grasp")


@posix_signals
@pytest.mark.parametrize("how", ["close", "shutdown", "interrupt"])
def test_a_stop_from_a_signal_handler_inside_command_holds_after_it_and_ends_the_run(
    graph, s1_model, how
):
    robot = HookedCommand(initial=s1_model.mean[0])
    robot.hook = lambda: os.kill(os.getpid(), signal.SIGTERM)  # the handler runs here
    task = TaskTree(graph, robot)
    seen = {}

    def handler(signum, frame):
        getattr(task, how)()
        seen.update(status=task.status, events=list(robot.events))

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        ticks(task, robot, AT + 1)
    finally:
        signal.signal(signal.SIGTERM, previous)
    # when the handler's stop returned: not RUNNING, and held by the stopper
    assert seen["status"] == Status.INVALID
    assert seen["events"][-1] == ("hold", AT)
    # the command the signal cut into still reached the robot (Python cannot abort it),
    # and is followed by a hold; nothing was commanded after that
    stopped = len(seen["events"]) - 1
    assert robot.after("command", stopped) == [("command", AT)]
    assert robot.events[-1] == ("hold", AT)
    assert task.status == Status.INVALID
    assert all(node.status == Status.INVALID for node in task.iterate())
    fault = task.fault
    assert (fault.node, fault.call, fault.step) == ("track s1", "command", AT)
    assert "returned after the task was stopped; held again" in fault.reason
    assert task.board.is_open == (how == "interrupt")  # released when the tick ended
    ticks(task, robot, 1)  # a tick after the stop begins a new run, at step 0
    assert task.status == Status.RUNNING and robot.events[-1] == ("command", AT + 1)
    assert task.fault is None
    task.close()


@pytest.mark.parametrize("how", ["close", "shutdown", "interrupt"])
def test_a_stop_from_another_thread_waits_for_the_tick_and_no_command_follows(
    graph, s1_model, how
):
    entered, release = threading.Event(), threading.Event()

    def block() -> None:
        entered.set()
        assert release.wait(30)

    robot = HookedCommand(initial=s1_model.mean[0])
    robot.hook = block
    task = TaskTree(graph, robot)
    returned = []
    stopper = threading.Thread(target=lambda: (getattr(task, how)(), returned.append(task.status)))

    def stop_while_blocked() -> None:
        assert entered.wait(30)
        stopper.start()
        stopper.join(0.2)
        # the stop waits for the tick inside command(); then the tick is let go
        returned.append("waited" if stopper.is_alive() else "did not wait")
        release.set()

    helper = threading.Thread(target=stop_while_blocked)
    helper.start()
    ticks(task, robot, AT + 1)  # the last of them blocks in command() until released
    helper.join(30)
    stopper.join(30)
    assert returned == ["waited", Status.INVALID]
    assert robot.events[-2:] == [("command", AT), ("hold", AT)]  # held after it, once
    assert robot.holds == [AT]
    assert task.status == Status.INVALID
    assert all(node.status == Status.INVALID for node in task.iterate())
    assert "returned after the task was stopped" in task.fault.reason
    task.close()


def test_a_stop_from_another_thread_between_ticks_holds_once(graph, s1_model):
    robot = Recording(initial=s1_model.mean[0])
    task = TaskTree(graph, robot)
    ticks(task, robot, AT)
    stopper = threading.Thread(target=task.close)
    stopper.start()
    stopper.join(30)
    assert task.status == Status.INVALID and robot.holds == [AT]
    assert robot.events[-1] == ("hold", AT) and task.fault is None
    assert not task.board.is_open


@pytest.mark.parametrize("raised", [KeyboardInterrupt, SystemExit])
@pytest.mark.parametrize("call", ["measure", "command"])
def test_a_robot_call_raising_a_base_exception_is_answered_with_a_hold(
    graph, s1_model, raised, call
):
    class Raises(Recording):
        def measure(self):
            if call == "measure" and self.t == AT:
                raise raised()
            return super().measure()

        def command(self, target):
            if call == "command" and self.t == AT:
                raise raised()
            super().command(target)

    robot = Raises(initial=s1_model.mean[0])
    task = TaskTree(graph, robot)
    ticks(task, robot, AT)
    with pytest.raises(raised):
        task.tick_once()
    assert robot.events[-1] == ("hold", AT)  # before it propagated
    task.stop(Status.INVALID)  # what a host's finally does: no second hold
    assert robot.holds == [AT] and task.status == Status.INVALID
    robot2 = Raises(initial=s1_model.mean[0])
    with TaskTree(graph, robot2) as again, pytest.raises(raised):
        tick_until_done(again, step=robot2.step)
    assert robot2.holds == [AT]


class Stuck(Recording):
    """A robot whose command() at step AT blocks until released; declares a deadline."""

    call_deadline_s = 0.05

    def __init__(self, initial: np.ndarray) -> None:
        super().__init__(initial)
        self.release = threading.Event()
        self.stuck = False

    def command(self, target: np.ndarray) -> None:
        if self.t == AT:
            self.stuck = True
            self.release.wait(30)
            self.stuck = False
        super().command(target)


def test_a_call_past_its_deadline_fails_the_branch_and_holds_the_robot(graph, s1_model):
    robot = Stuck(initial=s1_model.mean[0])
    task = TaskTree(graph, robot)
    try:
        ticks(task, robot, AT + 1)
        # the tick has returned while command() is still blocked on its thread
        assert robot.stuck and task.status == Status.FAILURE
        fault = task.fault
        assert (fault.node, fault.call, fault.step) == ("track s1", "command", AT)
        assert "did not return within 0.05 s (call_deadline_s)" in fault.reason
        assert robot.holds == [AT]
        commands = len(robot.commands)
    finally:
        robot.release.set()
    for thread in threading.enumerate():
        if thread.name == "cip_bt robot call" and thread is not threading.current_thread():
            thread.join(5)
    # the abandoned command returned on its own thread after the hold, as the module
    # says it may; nothing else was commanded
    assert len(robot.commands) == commands + 1 and robot.events[-1][0] == "command"
    task.close()


@posix_signals
def test_a_signal_while_waiting_for_a_call_with_a_deadline_holds_on_another_worker(
    graph, s1_model
):
    robot = Stuck(initial=s1_model.mean[0])
    robot.call_deadline_s = 30.0
    task = TaskTree(graph, robot)

    def handler(signum, frame):
        task.close()  # the tick waits for command() on the line's worker
        robot.release.set()

    previous = signal.signal(signal.SIGALRM, handler)
    try:
        ticks(task, robot, AT)
        signal.setitimer(signal.ITIMER_REAL, 0.1)
        ticks(task, robot, 1)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    # the stopper's hold, on a worker of its own while the line's waits for command();
    # then the hold after the command the signal cut into
    assert robot.holds == [AT, AT] and robot.events[-1] == ("hold", AT)
    assert task.status == Status.INVALID


def test_a_bad_call_deadline_is_refused_by_name(graph, s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    robot.call_deadline_s = -1  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match=r"robot\.call_deadline_s must be None or a positive"):
        TaskTree(graph, robot)
    with pytest.raises(RobotCheckError, match=r"call_deadline_s"):
        check_robot(robot)


def test_two_open_tasks_cannot_share_a_namespace(graph, s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    first = TaskTree(graph, robot, namespace="/shared/task")
    with pytest.raises(NamespaceError, match=r"'/shared/task' is held by the open task 'grasp'"):
        TaskTree(graph, robot, namespace="shared/task/")
    first.shutdown()  # the keys go, the namespace stays the first's until close()
    with pytest.raises(NamespaceError):
        TaskTree(graph, robot, namespace="/shared/task")
    first.close()
    second = TaskTree(graph, robot, namespace="/shared/task")
    # the closed first task's next run would take the namespace back: refused, before
    # anything is commanded
    commands = len(robot.commands)
    with pytest.raises(NamespaceError):
        first.tick_once()
    assert len(robot.commands) == commands and first.status == Status.INVALID
    second.close()
    first.tick_once()  # free again
    assert first.status == Status.RUNNING
    first.close()


def test_a_task_dropped_unclosed_lets_its_namespace_go(graph, s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    TaskTree(graph, robot, namespace="/dropped")  # kept alive by its own cycles only
    gc.disable()
    try:
        with TaskTree(graph, robot, namespace="/dropped") as task:
            assert task.namespace == "/dropped"
    finally:
        gc.enable()
