"""Teaching: teachers, execution in a world, and the programming methods CIP, SBP, UIP."""

from cip_bt.teaching.cip import CipSession
from cip_bt.teaching.execution import Execution, execute, settle, tick_in_world
from cip_bt.teaching.log import SessionLog
from cip_bt.teaching.recorded import RecordedTeacher
from cip_bt.teaching.teacher import Choice, ScriptedTeacher, Teacher, TerminalTeacher

__all__ = [
    "Choice",
    "CipSession",
    "Execution",
    "RecordedTeacher",
    "ScriptedTeacher",
    "SessionLog",
    "Teacher",
    "TerminalTeacher",
    "execute",
    "settle",
    "tick_in_world",
]
