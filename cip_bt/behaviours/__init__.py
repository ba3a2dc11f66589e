"""Behaviours of compiled task trees: action tracking, anomaly guards, decision states."""

from cip_bt.behaviours.anomaly_guard import AnomalyGuard
from cip_bt.behaviours.board import BoardRecords, TaskBoard, unique_namespace
from cip_bt.behaviours.decision_selector import DecisionSelector
from cip_bt.behaviours.robot_io import RobotFault, RobotIO
from cip_bt.behaviours.solution_pool import SolutionPool, Transition, entry_point
from cip_bt.behaviours.stopping import ActionSequence, StopOnShutdown
from cip_bt.behaviours.track_action import TrackAction

__all__ = [
    "ActionSequence",
    "AnomalyGuard",
    "BoardRecords",
    "DecisionSelector",
    "RobotFault",
    "RobotIO",
    "SolutionPool",
    "StopOnShutdown",
    "TaskBoard",
    "TrackAction",
    "Transition",
    "entry_point",
    "unique_namespace",
]
