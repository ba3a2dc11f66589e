"""Teaching: the programming methods CIP, SBP and UIP, their teachers, and executing a
tree in a world.

Each method is a session that owns a world, a teacher and a log, and is exported alike:

* :class:`CipSession` (:mod:`~cip_bt.teaching.cip`, Sect. 4.3): collaborative
  incremental programming; the robot detects anomalies and asks its teacher.
* :class:`SbpSession` (:mod:`~cip_bt.teaching.sbp`, Sect. 2.3): sequential batch
  programming; one solution per condition in a :class:`SolutionPool`, which switches at
  an anomaly (each switch a :class:`Transition`; what it entered, a :class:`Switch`).
* :class:`UipSession` (:mod:`~cip_bt.teaching.uip`, Sect. 2.4): user-triggered
  incremental programming; the user presses a button (where it split the graph, a
  :class:`Press`; when the robot could have sensed the condition, :class:`Sensed`).

Every session learns its actions through :mod:`~cip_bt.teaching.encode` and executes
through :func:`execute` or :func:`tick_in_world` (each run an :class:`Execution`); its
teacher is a :class:`Teacher` (:class:`ScriptedTeacher`, :class:`TerminalTeacher`,
:class:`RecordedTeacher`).
"""

from cip_bt.teaching.cip import CipSession
from cip_bt.teaching.execution import Execution, execute, settle, tick_in_world
from cip_bt.teaching.log import SessionLog
from cip_bt.teaching.recorded import RecordedTeacher
from cip_bt.teaching.sbp import SbpSession, SolutionPool, Switch, Transition
from cip_bt.teaching.teacher import Choice, ScriptedTeacher, Teacher, TerminalTeacher
from cip_bt.teaching.uip import Press, Sensed, UipSession

__all__ = [
    "Choice",
    "CipSession",
    "Execution",
    "Press",
    "RecordedTeacher",
    "SbpSession",
    "ScriptedTeacher",
    "Sensed",
    "SessionLog",
    "SolutionPool",
    "Switch",
    "Teacher",
    "TerminalTeacher",
    "Transition",
    "UipSession",
    "execute",
    "settle",
    "tick_in_world",
]
