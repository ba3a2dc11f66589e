"""Behaviours of compiled task trees: action tracking, anomaly guards, decision states,
loops, and the policies at an anomaly (safe motions)."""

from cip_bt.behaviours.anomaly_guard import AnomalyGuard
from cip_bt.behaviours.at_anomaly import (
    POLICIES,
    AnomalyPolicy,
    PolicySelector,
    RejectAndContinue,
    Retreat,
)
from cip_bt.behaviours.board import BoardRecords, TaskBoard, unique_namespace
from cip_bt.behaviours.decision_selector import DecisionSelector
from cip_bt.behaviours.loop import LoopBack, RetryLoop
from cip_bt.behaviours.motion import OPEN_WIDTH, Leg, SafeMotion, SafeMove
from cip_bt.behaviours.robot_io import RobotFault, RobotIO
from cip_bt.behaviours.safe_path import PathLimits, safe_path
from cip_bt.behaviours.stopping import ActionSequence, StopOnShutdown
from cip_bt.behaviours.track_action import TrackAction
from cip_bt.behaviours.walk import FlatIterate, post_order

__all__ = [
    "OPEN_WIDTH",
    "POLICIES",
    "ActionSequence",
    "AnomalyGuard",
    "AnomalyPolicy",
    "BoardRecords",
    "DecisionSelector",
    "FlatIterate",
    "Leg",
    "LoopBack",
    "PathLimits",
    "PolicySelector",
    "RejectAndContinue",
    "Retreat",
    "RobotFault",
    "RetryLoop",
    "RobotIO",
    "SafeMotion",
    "SafeMove",
    "StopOnShutdown",
    "TaskBoard",
    "TrackAction",
    "post_order",
    "safe_path",
    "unique_namespace",
]
