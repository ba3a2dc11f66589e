"""The line from one task to its robot: ticks and stops in order, calls within a deadline.

Every robot call of a task's behaviours goes through its :class:`RobotLine` (each
:class:`~cip_bt.behaviours.robot_io.RobotIO` finds it on the task's
:class:`~cip_bt.behaviours.board.TaskBoard`). It does two things:

**Stopping is atomic with respect to ticking.** A :class:`~cip_bt.task_tree.TaskTree`
marks each of its ticks on the line (:meth:`RobotLine.begin_tick`,
:meth:`RobotLine.end_tick`: no lock is taken unless a stop is waiting). A stop
(``close()``, ``shutdown()``, ``interrupt()``) first sets :attr:`RobotLine.stopping`,
from which moment every robot call is refused before it is made, and a call that was
under way when it was set is followed by a hold; then

* from another thread, it waits for a tick in progress to end (the tick's remaining
  calls are refused, and the tick ends with the task stopped: INVALID) and stops the task
  while no tick runs; a tick that wants to begin while a stop waits lets it go first;
* from a signal handler that interrupted this very tick (Python runs it on the ticking
  thread, between two bytecodes of the tick), waiting would never end: it holds the
  robot at once (the stopper's hold) and the tick, when it resumes, refuses every further
  call, holds again after the call it was in, and ends with the task INVALID;
* between ticks, or from the ticking thread itself, it stops the task at once.

A tick that begins after a stop has completed begins a new run, as after any stop.

**Calls within a deadline.** A robot that declares ``call_deadline_s`` (seconds, see
:mod:`cip_bt.robot`) has each call run on a worker thread of its line; a call that has
not returned by then is abandoned (the worker is left to finish it, and a new worker
takes the next call) and :class:`CallTimedOut` is raised for RobotIO to fail the branch
and hold the robot. A call made while the worker is busy (the stopper's hold, from a
signal handler that cut into a call) gets a worker of its own. Without a deadline calls
run on the ticking thread.
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["CallTimedOut", "RobotLine", "call_deadline"]

T = TypeVar("T")
_ident = threading.get_ident


class CallTimedOut(TimeoutError):
    """A robot call did not return within the robot's ``call_deadline_s``."""


def call_deadline(robot: object) -> float | None:
    """The robot's ``call_deadline_s``: None (no deadline), or a positive finite number.

    Raises:
        ValueError: ``call_deadline_s`` is neither None nor a positive finite number.
    """
    value = getattr(robot, "call_deadline_s", None)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
        math.isfinite(value) and value > 0
    ):
        raise ValueError(
            f"robot.call_deadline_s must be None or a positive finite number of seconds, "
            f"got {value!r}"
        )
    return float(value)


class RobotLine:
    """One task's ordering of ticks, stops and robot calls; see the module.

    Attributes:
        stopping: True from the moment a stop is asked for until the next tick that
            begins after it; robot calls are refused meanwhile.
    """

    def __init__(self) -> None:
        self.stopping = False
        self._stops = 0
        # The thread in a tick, and the threads waiting to stop: each side sets its own
        # mark, then looks at the other's (the GIL orders the two), so a tick costs no
        # lock. The condition is for waiting only; re-entrant, so that a signal handler
        # on a thread that holds it gets in.
        self._ticker: int | None = None
        self._waiting: set[int] = set()
        self._cond = threading.Condition(threading.RLock())
        self._worker: _Worker | None = None

    def begin_tick(self) -> None:
        """Mark a tick as under way; a stop asked for during it sets :attr:`stopping`.

        A stop asked for from another thread goes first, and ends the run before it.
        """
        me = _ident()
        seen = self._stops
        self._ticker = me
        while self._waiting:
            self._ticker = None
            with self._cond:
                self._cond.notify_all()  # a stopper may wait for this thread's ticks
                while self._waiting:
                    self._cond.wait()
                seen = self._stops
            self._ticker = me
        self.stopping = self._stops != seen

    def end_tick(self) -> None:
        """Mark the tick as over (once per :meth:`begin_tick`); a waiting stop goes on."""
        self._ticker = None
        if self._waiting:
            with self._cond:
                self._cond.notify_all()

    def stop(self, halt: Callable[[bool], None]) -> None:
        """Refuse robot calls from now on, then ``halt(mid_tick)`` in order with ticks.

        ``halt(True)``: called in the middle of this thread's tick (a signal handler),
        which cannot be waited for: hold now, the tick's end stops the task.
        ``halt(False)``: no tick of this task runs meanwhile: stop the task.
        """
        me = threading.get_ident()
        self._stops += 1
        self.stopping = True
        if self._ticker == me:
            halt(True)
            return
        self._waiting.add(me)
        try:
            with self._cond:
                while self._ticker is not None:  # a tick on another thread: let it end
                    self._cond.wait()
                halt(False)
        finally:
            self._waiting.discard(me)
            with self._cond:
                self._cond.notify_all()

    def call(self, function: Callable[[], T], deadline: float | None) -> T:
        """``function()``, on a worker thread within ``deadline`` seconds if one is given.

        Raises:
            CallTimedOut: no answer within ``deadline``; the worker is abandoned.
            BaseException: whatever ``function`` raised.
        """
        if deadline is None:
            return function()
        worker = self._worker
        nested = worker is not None and worker.busy  # a signal handler's hold, mid-call
        if worker is None or nested:
            worker = _Worker()
            if not nested:
                self._worker = worker
        try:
            return worker.run(function, deadline)
        except CallTimedOut:
            if worker is self._worker:
                self._worker = None  # busy with the abandoned call: the next gets another
            worker.retire()
            raise
        finally:
            if nested:
                worker.retire()


class _Worker:
    """A daemon thread that makes one call at a time for its line."""

    def __init__(self) -> None:
        self._go = threading.Lock()
        self._go.acquire()
        self._done = threading.Lock()
        self._done.acquire()
        self._job: Callable[[], Any] | None = None
        self._result: tuple[bool, Any] = (True, None)
        self._retired = False
        self.busy = False
        threading.Thread(target=self._serve, name="cip_bt robot call", daemon=True).start()

    def run(self, function: Callable[[], T], deadline: float) -> T:
        self.busy = True
        try:
            self._job = function
            self._go.release()
            if not self._done.acquire(timeout=deadline):
                raise CallTimedOut(f"no answer within {deadline:g} s (call_deadline_s)")
        finally:
            self.busy = False
        ok, value = self._result
        if ok:
            return value
        raise value

    def retire(self) -> None:
        """End the thread: now if it waits for a call, else once its call returns."""
        self._retired = True
        self._job = None
        with contextlib.suppress(RuntimeError):  # not locked: the thread has not taken it
            self._go.release()

    def _serve(self) -> None:
        while True:
            self._go.acquire()
            job = self._job
            if job is None:
                return
            try:
                self._result = (True, job())
            except BaseException as exc:  # handed to the caller, who re-raises it
                self._result = (False, exc)
            if self._retired:
                return
            self._done.release()
