"""Every exception cip_bt raises on purpose, under one base, :class:`CipBtError`.

``except cip_bt.CipBtError`` catches whatever cip_bt itself refuses or fails at. Each
class keeps the built-in base it always had as a second base, so code that catches
``ValueError`` or ``RuntimeError`` keeps working:

* ``ValueError``: :class:`GraphError` (and :class:`GraphFileError`, an invalid graph on
  disk), :class:`DatasetError`, :class:`RobotConfigError`, :class:`RobotCheckError`,
  :class:`XmlError` (and :class:`XmlMismatch`, an XML naming what its task graph does
  not have), :class:`NamespaceError`: input that cannot be used; the message names the
  argument, the file or the field.
* ``RuntimeError``: :class:`SessionError`, :class:`SimulationError`,
  :class:`BackendError`: a teaching session, a simulation or a study's workers that
  cannot go on.
* :class:`RobotFault`: a robot call failed inside a behaviour (the robot has been held);
  behaviours turn it into a failed branch and a published record, never into an
  exception of the host tree.
* :class:`CliError`: a command-line problem the user can fix, reported as one line.

Arguments of a wrong type raise the built-in ``TypeError`` and bad values the built-in
``ValueError`` (see :func:`cip_bt.validation.check_scalar`); the classes here are for
what is wrong beyond one argument.

The classes are defined here and re-exported where they are raised
(``cip_bt.graph.GraphError``, ``cip_bt.sim.SimulationError``, ...).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # nothing is imported at run time: ``import cip_bt`` imports this module
    from cip_bt.records import FaultRecord

__all__ = [
    "BackendError",
    "CipBtError",
    "CliError",
    "DatasetError",
    "GraphError",
    "GraphFileError",
    "GraphFileWarning",
    "NamespaceError",
    "RobotCheckError",
    "RobotConfigError",
    "RobotFault",
    "SessionError",
    "SimulationError",
    "XmlError",
    "XmlMismatch",
]


class CipBtError(Exception):
    """The base of every exception cip_bt raises on purpose."""


class GraphError(CipBtError, ValueError):
    """An invalid task graph or an edit that would make one; nothing was changed."""


class GraphFileError(GraphError):
    """A saved graph that cannot be loaded; the message names the file and the field."""


class GraphFileWarning(UserWarning):
    """A saved graph loaded without its checksum (a hand edit), or a save's leftovers."""


class DatasetError(CipBtError, ValueError):
    """A demonstration file that cannot be read; the message names the file and the key."""


class RobotConfigError(CipBtError, ValueError):
    """A robot description that cannot be used; the message names the file and the field."""


class RobotCheckError(CipBtError, ValueError):
    """A robot does not behave as cip_bt's behaviours need; the message says what to fix."""


class XmlError(CipBtError, ValueError):
    """A BehaviorTree.CPP XML that cannot be loaded: malformed, not BT.CPP v4, of a shape
    cip_bt does not read, or beyond the limits of its depth and size."""


class XmlMismatch(XmlError):
    """A BehaviorTree.CPP node's ports name something its task graph does not have."""


class NamespaceError(CipBtError, ValueError):
    """A blackboard namespace that another open :class:`~cip_bt.task_tree.TaskTree` holds:
    the two would read and overwrite each other's records."""


class SessionError(CipBtError, RuntimeError):
    """A teaching step that cannot go on (for example, the robot could not be brought
    back to the state where a decision state goes, or nothing was taught yet)."""


class SimulationError(CipBtError, RuntimeError):
    """The simulation blew up: NaN states or runaway joint velocities."""


class BackendError(CipBtError, RuntimeError):
    """Where a study's jobs were to run cannot take them (a Ray cluster that does not
    answer at its address); the message names the address and what was waited for."""


class RobotFault(CipBtError):
    """A robot call failed; the robot has been held (or the hold attempted).

    Raised by :class:`~cip_bt.behaviours.RobotIO` for the behaviour to fail its branch;
    it never leaves a behaviour.

    Args:
        record: the published record of the fault.
    """

    def __init__(self, record: FaultRecord) -> None:
        super().__init__(record.reason)
        self.record = record


class CliError(CipBtError):
    """A problem the user of the command line can fix, reported as one line."""
