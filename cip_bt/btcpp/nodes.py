"""The CIP node types of BehaviorTree.CPP, run by cip_bt's own py_trees behaviours.

Each BT.CPP node delegates to the behaviour :func:`cip_bt.compiler.compile_tree` would
put in its place, so tracking, monitoring, the decision rule (Eq. 6) and the handling
of robot faults are the py_trees ones, not copies:

* ``CipTrack`` (a stateful action) ticks the action's ``AnomalyGuard(TrackAction)``
  from :func:`~cip_bt.compiler.compile_action` once per BT.CPP tick; a halt (``haltTree``
  or a reactive parent preempting it) stops the guard, which holds the robot once.
* ``CipChoose`` ticks the decision state's ``DecisionSelector`` (its children are
  placeholders; the switch of the XML runs the chosen branch) and writes the choice to
  the ``chosen`` port.
* ``CipNoBranch`` holds the robot and fails: the choice matched no case.
"""

from __future__ import annotations

from collections.abc import Callable

import behaviortreepy as bt
import py_trees
from py_trees.common import Status

from cip_bt.behaviours import (
    AnomalyGuard,
    BoardRecords,
    DecisionSelector,
    TaskBoard,
    unique_namespace,
)
from cip_bt.behaviours.robot_io import RobotIO
from cip_bt.btcpp.export import CHOOSE, NO_BRANCH, NODE_TYPES, TRACK
from cip_bt.btcpp.load import decision_selector
from cip_bt.compiler import compile_action
from cip_bt.errors import CipBtError, XmlMismatch
from cip_bt.graph import Node, TaskGraph
from cip_bt.records import FaultRecord
from cip_bt.robot import Robot

_STATUS = {
    Status.SUCCESS: bt.NodeStatus.SUCCESS,
    Status.FAILURE: bt.NodeStatus.FAILURE,
    Status.RUNNING: bt.NodeStatus.RUNNING,
}


class CipNodes(BoardRecords):
    """The CIP node types registered in one factory, with the task's records.

    Made by :func:`register`. Records are read as from a
    :class:`~cip_bt.task_tree.TaskTree`: :attr:`anomaly`, :attr:`fault`, :attr:`trace`;
    they are cleared when the task's first action starts. One handle runs one tree at a
    time, as one ``TaskTree`` is one behaviour.

    Args:
        graph: the task graph whose actions and decision states the nodes run.
        robot: what the behaviours command and measure.
        namespace: py_trees blackboard namespace of the records; fresh by default.
        monitoring: False runs every action without anomaly detection.
    """

    def __init__(
        self,
        graph: TaskGraph,
        robot: Robot,
        *,
        namespace: str | None = None,
        monitoring: bool = True,
    ) -> None:
        if not isinstance(graph, TaskGraph):
            raise TypeError(f"graph must be a TaskGraph, got {type(graph).__name__}")
        graph.validate()
        self.graph = graph
        self.robot = robot
        self.board = TaskBoard(namespace or unique_namespace())
        self.guards: dict[str, AnomalyGuard] = {
            name: compile_action(
                action,
                robot,
                board=self.board,
                alpha=graph.alpha,
                consecutive=graph.consecutive,
                monitoring=bool(monitoring),
            )
            for name, action in graph.actions.items()
        }
        self.selectors: dict[str, DecisionSelector] = {
            node.id: _selector(graph, node, robot, self.board) for node in graph.decisions
        }
        self.first_action = graph.outgoing(graph.start.id)[0].name

    # -- CipTrack ---------------------------------------------------------------------

    def track_start(self, node: bt.TreeNode) -> bt.NodeStatus:
        """The action starts: reset its guard (and the records, for the first action)."""
        guard = self._guard(node)
        if guard.tracker.action == self.first_action:
            self.board.reset()
        if guard.status == Status.RUNNING:
            raise XmlMismatch(f"action {guard.tracker.action!r} is already running in this tree")
        return self._tick(guard)

    def track_running(self, node: bt.TreeNode) -> bt.NodeStatus:
        """One step of the running action."""
        return self._tick(self._guard(node))

    def track_halted(self, node: bt.TreeNode) -> None:
        """BT.CPP halted the running action: stopping the guard holds the robot."""
        guard = self._guard(node)
        if guard.status == Status.RUNNING:
            guard.stop(Status.INVALID)

    def _guard(self, node: bt.TreeNode) -> AnomalyGuard:
        action = _port(node, "action")
        if action not in self.guards:
            raise XmlMismatch(
                f"the XML names action {action!r}; the task graph has {sorted(self.guards)}"
            )
        return self.guards[action]

    def _tick(self, guard: AnomalyGuard) -> bt.NodeStatus:
        try:
            guard.tick_once()
        except BaseException as exc:
            # the guard catches the robot's faults; anything else leaves it mid-step
            held = guard.tracker.status == Status.RUNNING
            if held:
                guard.stop(Status.INVALID)  # holds the robot
            raise _Failure(exc, step=guard.tracker.step, held=held) from exc
        return _STATUS[guard.status]

    # -- CipChoose, CipNoBranch -----------------------------------------------------

    def choose(self, node: bt.TreeNode) -> bt.NodeStatus:
        """Measure, choose (Eq. 6) and write the chosen action to the ``chosen`` port."""
        decision = _port(node, "decision")
        if decision not in self.selectors:
            raise XmlMismatch(
                f"the XML names decision state {decision!r}; the task graph has "
                f"{sorted(self.selectors)}"
            )
        selector = self.selectors[decision]
        modality = _port(node, "modality")
        if modality != selector.modality:
            raise XmlMismatch(
                f"the XML says {decision} decides on {modality!r}; the task graph says "
                f"{selector.modality!r}"
            )
        selector.tick_once()
        if selector.status != Status.SUCCESS or selector.decision is None:
            return bt.NodeStatus.FAILURE  # the selector held the robot, published a fault
        node.config().blackboard.set_string("chosen", selector.decision.chosen)
        return bt.NodeStatus.SUCCESS

    def no_branch(self, node: bt.TreeNode) -> bt.NodeStatus:
        """The switch found no case for the choice: hold the robot and fail."""
        raise XmlMismatch("the decision's choice matches no case of its switch")

    # -- faults ---------------------------------------------------------------------

    def guarded(self, callback: Callable[[bt.TreeNode], object]) -> Callable:
        """``callback`` with every exception turned into a held robot and a fault.

        The bindings would print an exception and return FAILURE, with the robot still
        following its last command and no record of why. An interrupt (Ctrl-C) is
        recorded the same way and raised on; the bindings then print it and fail.
        """

        def run(node: bt.TreeNode) -> object:
            try:
                return callback(node)
            except BaseException as exc:
                failure = exc if isinstance(exc, _Failure) else _Failure(exc, step=-1, held=False)
                if failure.held:
                    self.board.publish_fault(
                        FaultRecord(
                            node=_name(node), step=failure.step, reason=failure.reason, call="node"
                        )
                    )
                else:  # hold now; a hold that raises is added to the record
                    io = RobotIO(self.robot, node=_name(node), board=self.board)
                    io.fail(failure.step, "node", failure.reason)
                if not isinstance(failure.cause, Exception):
                    raise failure.cause from None
                return bt.NodeStatus.FAILURE

        return run


def register(
    factory: bt.BehaviorTreeFactory,
    graph: TaskGraph,
    robot: Robot,
    *,
    namespace: str | None = None,
    monitoring: bool = True,
) -> CipNodes:
    """Register the CIP node types of ``graph`` in a BehaviorTree.CPP factory.

    Afterwards ``factory.create_tree_from_text(to_xml(graph))`` builds the task; tick it
    once per control period, the robot advancing between ticks. The returned handle has
    the records of the run.

    Args:
        factory: a ``behaviortreepy.BehaviorTreeFactory`` without CIP node types yet.
        graph: the task graph.
        robot: what the behaviours command and measure.
        namespace: py_trees blackboard namespace of the records; fresh by default.
        monitoring: False runs every action without anomaly detection.

    Raises:
        TypeError: ``factory`` or ``graph`` has the wrong type.
        ValueError: the factory already has a node type of that name.
    """
    if not isinstance(factory, bt.BehaviorTreeFactory):
        raise TypeError(f"factory must be a behaviortreepy.BehaviorTreeFactory, got {factory!r}")
    nodes = CipNodes(graph, robot, namespace=namespace, monitoring=monitoring)
    try:
        factory.register_simple_stateful_action(
            TRACK,
            nodes.guarded(nodes.track_start),
            nodes.guarded(nodes.track_running),
            nodes.guarded(nodes.track_halted),
        )
        factory.register_simple_action(CHOOSE, nodes.guarded(nodes.choose))
        factory.register_simple_action(NO_BRANCH, nodes.guarded(nodes.no_branch))
    except RuntimeError as exc:
        raise ValueError(
            f"factory: {exc}; register {', '.join(NODE_TYPES)} once per factory "
            "(one factory per task)"
        ) from exc
    return nodes


class _Failure(CipBtError):
    """A behaviour raised ``cause`` at ``step``; ``held`` tells if the robot was held."""

    def __init__(self, cause: BaseException, *, step: int, held: bool) -> None:
        super().__init__(str(cause))
        self.cause = cause
        self.step = int(step)
        self.held = held

    @property
    def reason(self) -> str:
        """One line: the cause's message, with its type unless the XML is to blame."""
        if isinstance(self.cause, XmlMismatch):
            return str(self.cause)
        return f"{type(self.cause).__name__}: {self.cause}".rstrip(": ")


def _selector(graph: TaskGraph, node: Node, robot: Robot, board: TaskBoard) -> DecisionSelector:
    # its children only stand for the branches: the XML's switch runs the chosen one
    labels = [a.name for a in graph.outgoing(node.id)]
    children = [py_trees.behaviours.Success(name=label) for label in labels]
    return decision_selector(graph, node.id, robot, board, labels=labels, children=children)


def _port(node: bt.TreeNode, name: str) -> str:
    try:
        return node.config().blackboard.get_string(name)
    except RuntimeError:
        raise XmlMismatch(f"port {name!r} is not set in the XML") from None


def _name(node: bt.TreeNode) -> str:
    try:
        return node.full_path() or node.name()
    except Exception:
        return "?"
