"""The CIP node types of BehaviorTree.CPP, run by cip_bt's own py_trees behaviours.

Each BT.CPP node delegates to the behaviour :func:`cip_bt.compiler.compile_tree` would
put in its place, so tracking, monitoring, the decision rule (Eq. 6) and the handling
of robot faults are the py_trees ones, not copies:

* ``CipTrack.<action>`` (a stateful action, one per action of the graph) ticks the
  action's ``AnomalyGuard(TrackAction)`` from :func:`~cip_bt.compiler.compile_action`
  once per BT.CPP tick; a halt (``haltTree`` or a reactive parent preempting it) stops
  the guard, which holds the robot once.
* ``CipChoose.<decision>`` (one per decision state) ticks the decision state's
  ``DecisionSelector`` (its children are placeholders; the switch of the XML runs the
  chosen branch) and writes the choice to the ``chosen`` entry of its subtree.
* ``CipNoBranch`` holds the robot and fails: the choice matched no case.

Node types are registered per action and per decision state because the bindings
cannot register ports for Python nodes (``register_simple_action(name, tick)`` only):
a node type that is the action is the one way BT.CPP itself can refuse, when the
factory builds the tree, an XML that names an action or decision state the graph does
not have. The one parameter left, a decision's ``modality``, and its output ``chosen``
pass through the blackboard of the ``CipDecide.<decision>`` subtree, whose ports the
XML's ``<TreeNodesModel>`` declares.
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
from cip_bt.btcpp.export import NO_BRANCH, choose_type, node_types, track_type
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

    # -- CipTrack.<action> ---------------------------------------------------------------

    def tracker(self, action: str) -> tuple[Callable, Callable, Callable]:
        """The start, running and halted callbacks of ``CipTrack.<action>``."""
        guard = self.guards[action]
        return (
            lambda node: self._start(guard),
            lambda node: self._tick(guard),
            lambda node: self._halt(guard),
        )

    def _start(self, guard: AnomalyGuard) -> bt.NodeStatus:
        """The action starts: reset its guard (and the records, for the first action)."""
        if guard.tracker.action == self.first_action:
            self.board.reset()
        if guard.status == Status.RUNNING:
            raise XmlMismatch(f"action {guard.tracker.action!r} is already running in this tree")
        return self._tick(guard)

    def _halt(self, guard: AnomalyGuard) -> None:
        """BT.CPP halted the running action: stopping the guard holds the robot."""
        if guard.status == Status.RUNNING:
            guard.stop(Status.INVALID)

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

    def chooser(self, decision: str) -> Callable[[bt.TreeNode], bt.NodeStatus]:
        """The callback of ``CipChoose.<decision>``."""
        selector = self.selectors[decision]

        def choose(node: bt.TreeNode) -> bt.NodeStatus:
            """Measure, choose (Eq. 6) and write the chosen action to ``chosen``."""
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

        return choose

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
    the records of the run. The node types are :func:`~cip_bt.btcpp.export.node_types`:
    one per action and per decision state, without ports (the bindings register none
    for Python nodes; a decision's ports are its subtree's, see the module
    documentation), so the factory refuses an XML naming any other action or decision.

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
        for action in graph.actions:
            start, running, halted = nodes.tracker(action)
            factory.register_simple_stateful_action(
                track_type(action),
                nodes.guarded(start),
                nodes.guarded(running),
                nodes.guarded(halted),
            )
        for node in graph.decisions:
            choose = nodes.guarded(nodes.chooser(node.id))
            factory.register_simple_action(choose_type(node.id), choose)
        factory.register_simple_action(NO_BRANCH, nodes.guarded(nodes.no_branch))
    except RuntimeError as exc:
        raise ValueError(
            f"factory: {exc}; register the node types of one task graph once per factory "
            f"({', '.join(node_types(graph))})"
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
