"""Behaviours of compiled task trees: action tracking, anomaly guards, decision states,
loops."""

from cip_bt.behaviours.anomaly_guard import AnomalyGuard
from cip_bt.behaviours.board import BoardRecords, TaskBoard, unique_namespace
from cip_bt.behaviours.decision_selector import DecisionSelector
from cip_bt.behaviours.loop import LoopBack, RetryLoop
from cip_bt.behaviours.robot_io import RobotFault, RobotIO
from cip_bt.behaviours.stopping import ActionSequence, StopOnShutdown
from cip_bt.behaviours.track_action import TrackAction
from cip_bt.behaviours.walk import FlatIterate, post_order

__all__ = [
    "ActionSequence",
    "AnomalyGuard",
    "BoardRecords",
    "DecisionSelector",
    "FlatIterate",
    "LoopBack",
    "RobotFault",
    "RetryLoop",
    "RobotIO",
    "StopOnShutdown",
    "TaskBoard",
    "TrackAction",
    "post_order",
    "unique_namespace",
]
