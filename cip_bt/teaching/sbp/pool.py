"""``SolutionPool``: sequential batch programming's execution (SBP, Sect. 2.3, 6.2).

The robot tracks the nominal solution while monitoring it. On an anomaly it switches to
the entry point (Sect. 2.3, :func:`~cip_bt.teaching.sbp.entry.entry_point`): the state,
among all steps of all alternative solutions (every solution but the one running),
nearest to the current measurement in Mahalanobis distance under the step's full
covariance (the confidence bound of each solution; the Cholesky factors are computed
once per solution when the pool is made). It moves the hand there, the gripper keeping
its state until the entry is reached, and continues that solution from that step. There
are no decision states: any step of any solution can be an entry point, which is what
makes the method prone to perceptual aliasing. Each switch is recorded as a
:class:`~cip_bt.teaching.sbp.switches.Transition`.

A transition that does not arrive fails. How long it may take is, by default, the
duration of the solution it enters: in that time the robot could have executed that
whole solution, so a state of it still not reached is out of the robot's reach (the
hand blocked by the table or an object). ``arrival_ticks`` sets a fixed limit instead.

A solution already executed stays a candidate: the paper's pool has no memory.
``exclude_visited=True`` leaves out every solution already executed in this run (a
departure from Sect. 2.3, kept as an option to measure its effect).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours import RobotFault, RobotIO, StopOnShutdown, TaskBoard, unique_namespace
from cip_bt.learning import DEFAULT_CONSECUTIVE, ActionModel, Anomaly, AnomalyMonitor
from cip_bt.records import FaultRecord
from cip_bt.robot import Robot
from cip_bt.state import MODALITIES, ORIENTATION, POSITION, quat_angle
from cip_bt.teaching.sbp.entry import entry_point, full_whitening
from cip_bt.teaching.sbp.switches import Transition
from cip_bt.validation import check_scalar

_GRIPPER = MODALITIES["gripper"]

ARRIVAL_POSITION = 0.005
"""The robot has reached an entry state when it is this close [m] ..."""
ARRIVAL_ANGLE = math.radians(3.0)
"""... and turned to within this angle of it."""


class SolutionPool(StopOnShutdown, py_trees.behaviour.Behaviour):
    """Execute a solution pool: track, monitor, switch at anomalies (SBP).

    RUNNING while a solution is tracked or an entry state approached; SUCCESS when a
    solution reaches its last step; FAILURE when an anomaly leaves no solution to
    switch to, after ``max_switches`` switches, when a transition does not arrive, or
    on a fault. The robot is held in every failure and when stopped while RUNNING;
    :attr:`reason` says why, :attr:`fault` holds faults (robot calls through
    :class:`~cip_bt.behaviours.robot_io.RobotIO`, a corrupted solution refused before
    anything is commanded, a hold that raised), :attr:`transitions` every switch made,
    :attr:`arrivals` the ticks each took to reach its entry state (None while it
    approaches, or when it never did).
    Faults are published on :attr:`board` like those of a compiled task.

    Args:
        name: the behaviour's name.
        solutions: the encoded solutions; the first is the nominal one.
        robot: what is commanded and measured.
        consecutive: e, the anomaly run length.
        max_switches: how many switches one execution may make.
        exclude_visited: leave solutions already executed in this run out of the
            entry-point search (not the paper's pool; off by default).
        arrival_ticks: ticks a transition may take to arrive; None (the default): the
            number of steps of the solution it enters.
        board: where faults are published; by default a board of its own at a fresh
            namespace, released by ``shutdown()`` (or when the pool is collected).

    Attributes:
        reason: why the latest execution failed; empty while it has not.
        fault: the :class:`~cip_bt.records.FaultRecord` of the latest execution, or None.
        transitions: every switch of the latest execution, in order.
        arrivals: per switch of the latest execution, the ticks it took to reach its
            entry state (None while it approaches, or when it never did).
        board: the :class:`~cip_bt.behaviours.board.TaskBoard` faults are published on.
    """

    def __init__(
        self,
        name: str,
        *,
        solutions: Sequence[ActionModel],
        robot: Robot,
        consecutive: int = DEFAULT_CONSECUTIVE,
        max_switches: int = 2,
        exclude_visited: bool = False,
        arrival_ticks: int | None = None,
        board: TaskBoard | None = None,
    ) -> None:
        super().__init__(name=name)
        if not solutions:
            raise ValueError("solutions must hold at least one solution")
        self.solutions = list(solutions)
        self.robot = robot
        self._owns_board = board is None
        if board is None:
            board = TaskBoard(unique_namespace("cip_bt/pool"))
            weakref.finalize(self, board.close)  # released if dropped without shutdown()
        self.board = board
        self.io = RobotIO(robot, node=name, board=self.board)
        self.max_switches = int(check_scalar(max_switches, "max_switches", int, min_val=0))
        self.exclude_visited = bool(check_scalar(exclude_visited, "exclude_visited", bool))
        if arrival_ticks is not None:
            check_scalar(arrival_ticks, "arrival_ticks", int, min_val=1)
        self.arrival_ticks = arrival_ticks
        self.factors = [full_whitening(m) for m in self.solutions]
        self.monitors = [AnomalyMonitor(m, consecutive=consecutive) for m in self.solutions]
        self.current = 0
        self.step = 0
        self.transitions: list[Transition] = []
        self.arrivals: list[int | None] = []
        self.fault: FaultRecord | None = None
        self.anomaly: Anomaly | None = None
        self.reason = ""
        self._approach: np.ndarray | None = None
        self._approach_ticks = 0
        self._visited: set[int] = set()
        self._commanded: np.ndarray | None = None

    def initialise(self) -> None:
        """Start the nominal solution from its first step; refuse corrupted solutions."""
        self.current = 0
        self.step = 0
        self.transitions = []
        self.arrivals = []
        self.fault = None
        self.anomaly = None
        self.reason = ""
        self._approach = None
        self._visited = {0}
        self._commanded = None
        self.io.held = False
        if self._owns_board:
            self.board.reset()
        for monitor in self.monitors:
            monitor.reset()
        self.feedback_message = "tracking solution 0"
        try:
            for index, model in enumerate(self.solutions):
                self.io.check_targets(model.mean, 0, what=f"the mean of solution {index}")
        except RobotFault as fault:
            self.fault = fault.record
            self.reason = fault.record.reason

    def update(self) -> Status:
        """One control period: approach an entry state, or track and monitor."""
        if self.fault is not None:
            return self._faulted(self.fault)
        try:
            x = self.io.measure(self.step)
            if self._approach is not None:
                return self._approach_entry(x)
            model = self.solutions[self.current]
            found = self.monitors[self.current].update(self.step, x)
            if found is not None:
                return self._switch(found, x)
            last = self.step >= model.n_steps - 1
            self._commanded = model.mean[self.step if last else self.step + 1]
            self.io.command(self._commanded, self.step)
        except RobotFault as fault:
            return self._faulted(fault.record)
        if last:
            self.feedback_message = f"solution {self.current} done"
            return Status.SUCCESS
        self.step += 1
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Hold the robot when stopped while RUNNING (preemption, shutdown)."""
        if new_status == Status.INVALID and self.status == Status.RUNNING and not self.io.held:
            problem = self.io.hold(self.step, why="while stopping the solution pool")
            if problem is not None:
                self.fault = problem
                self.reason = problem.reason

    def shutdown(self) -> None:
        """Stop if running (holding the robot); release a board of its own."""
        super().shutdown()
        if self._owns_board:
            self.board.close()

    def _switch(self, found: Anomaly, x: np.ndarray) -> Status:
        self.anomaly = found
        if len(self.transitions) >= self.max_switches:
            return self._fail(f"anomaly ({found.modality}) after {len(self.transitions)} switches")
        exclude = self._visited if self.exclude_visited else {self.current}
        try:
            entry = entry_point(self.solutions, x, exclude=sorted(exclude), factors=self.factors)
        except ValueError:
            return self._fail(f"{found.modality} anomaly and no other solution to switch to")
        self.transitions.append(
            Transition(
                self.current,
                self.step,
                found.modality,
                entry.solution,
                entry.step,
                entry.distance,
                tuple(float(v) for v in x),
                entry.distances,
            )
        )
        solution, step = entry.solution, entry.step
        self._visited.add(solution)
        self.current, self.step = solution, step
        self.monitors[solution].reset()
        # The hand goes to the entry's pose; the gripper keeps doing what it was told.
        approach = self.solutions[solution].mean[step].copy()
        if self._commanded is not None:
            approach[_GRIPPER] = self._commanded[_GRIPPER]
        self._approach = approach
        self._approach_ticks = 0
        self.arrivals.append(None)
        self.io.command(self._approach, self.step)
        self.feedback_message = (
            f"{found.modality} anomaly: switching to solution {solution} at step {step}"
        )
        return Status.RUNNING

    def _approach_entry(self, x: np.ndarray) -> Status:
        target = self._approach
        assert target is not None
        self._approach_ticks += 1
        near = np.linalg.norm(x[POSITION] - target[POSITION]) <= ARRIVAL_POSITION
        turned = quat_angle(x[ORIENTATION], target[ORIENTATION]) <= ARRIVAL_ANGLE
        if near and turned:
            self.arrivals[-1] = self._approach_ticks
            self._approach = None
            self.feedback_message = f"tracking solution {self.current} from step {self.step}"
            return Status.RUNNING
        limit = self.arrival_ticks or self.solutions[self.current].n_steps
        if self._approach_ticks >= limit:
            return self._fail("the entry state of the alternative solution was not reached")
        self.io.command(target, self.step)
        return Status.RUNNING

    def _fail(self, reason: str) -> Status:
        problem = self.io.hold(self.step, why=f"after: {reason}")
        if problem is not None:
            self.fault = problem
        self.reason = reason if problem is None else problem.reason
        self.feedback_message = self.reason
        return Status.FAILURE

    def _faulted(self, record: FaultRecord) -> Status:
        self.fault = record
        self.reason = record.reason
        self.feedback_message = record.reason
        return Status.FAILURE
