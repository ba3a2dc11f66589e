"""What the page shows, kept in one place that two threads share.

The thread that ticks (a teaching session, or a host application's loop) writes into a
:class:`Hub`; the server's thread reads from it. Every write and read takes the hub's
lock for a moment only, and what is read is a copy (or immutable), so a slow client
never holds up a tick.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from cip_bt.web.questions import QuestionBox
from cip_bt.web.teleop import TeleopChannel

MAX_LOG = 2000
"""Log entries kept for the page (the session's own log keeps them all)."""


@dataclass
class Trace:
    """What the monitor saw of one run of one action, tick by tick.

    Attributes:
        id: unique within the hub; a new run of an action gets a new id.
        action: the action's name.
        revision: the graph revision whose model was executed (for its band).
        rows: per tick ``[step, D/eps pose, D/eps wrench, D/eps gripper, x_0 .. x_14]``.
        anomaly: the anomaly that ended it, as plain values, or None.
    """

    id: int
    action: str
    revision: int
    rows: list[list[float]] = field(default_factory=list)
    anomaly: dict[str, Any] | None = None


class Hub:
    """The shared state of one web session (see the module).

    Args:
        mode: ``"teach"``, ``"run"`` or ``"monitor"`` (a host application's tree).
        title: what the page is headed with.
        questions: the session's questions (an empty box for a monitor).
        teleop: the teleoperation channel, or None where nobody demonstrates.
    """

    def __init__(
        self,
        *,
        mode: str,
        title: str,
        questions: QuestionBox | None = None,
        teleop: TeleopChannel | None = None,
    ) -> None:
        self.mode = mode
        self.title = title
        self.questions = questions or QuestionBox()
        self.teleop = teleop
        self.started = time.time()
        self._lock = threading.Lock()
        self._log: deque[dict[str, Any]] = deque(maxlen=MAX_LOG)
        self._logged = 0
        self._values: dict[str, Any] = {"phase": "starting", "revision": 0}
        self._graph: dict[str, Any] = {"revision": -1, "source": "", "info": {}}
        self._models: dict[str, Any] = {}
        self._tree: dict[str, Any] = {"layout": 0, "source": ""}
        self._trace: Trace | None = None
        self._traces = 0
        self.camera: Any = None
        self.stopping = threading.Event()

    # -- written by the ticking thread ------------------------------------------------

    def set(self, **values: Any) -> None:
        """Set values of the state (plain values only)."""
        with self._lock:
            self._values.update(values)

    def log(self, entry: dict[str, Any]) -> None:
        """Append a log entry (plain values with ``kind`` and ``text``)."""
        with self._lock:
            self._logged += 1
            self._log.append({"index": self._logged, "time": time.time(), **entry})

    def set_graph(
        self, revision: int, source: str, info: dict[str, Any], models: dict[str, Any]
    ) -> None:
        """The task graph at ``revision``: its dot source, its plain description and its
        action models by name (immutable, so the server may read them)."""
        with self._lock:
            self._graph = {"revision": int(revision), "source": source, "info": info}
            self._models = dict(models)
            self._values["revision"] = int(revision)

    def set_tree(self, source: str) -> int:
        """A new layout of the behaviour tree (dot source); returns its number."""
        with self._lock:
            layout = self._tree["layout"] + 1
            self._tree = {"layout": layout, "source": source}
            self._values["tree_layout"] = layout
            return layout

    def start_trace(self, action: str, revision: int) -> Trace:
        """Start the trace of a new run of ``action``."""
        with self._lock:
            self._traces += 1
            self._trace = Trace(id=self._traces, action=action, revision=int(revision))
            return self._trace

    def add_row(self, row: list[float]) -> None:
        """Append one tick to the current trace."""
        with self._lock:
            if self._trace is not None:
                self._trace.rows.append(row)

    def end_trace(self, anomaly: dict[str, Any] | None) -> None:
        """Mark the current trace as ended by ``anomaly`` (None: it was not)."""
        with self._lock:
            if self._trace is not None:
                self._trace.anomaly = anomaly

    # -- read by the server -------------------------------------------------------------

    def values(self) -> dict[str, Any]:
        """A copy of the state's values."""
        with self._lock:
            return dict(self._values)

    def log_since(self, index: int) -> list[dict[str, Any]]:
        """The log entries after the one numbered ``index`` (0: all kept)."""
        with self._lock:
            return [e for e in self._log if e["index"] > index]

    def graph(self) -> dict[str, Any]:
        """The graph's revision, dot source and plain description."""
        with self._lock:
            return dict(self._graph)

    def model(self, action: str) -> Any:
        """The model of ``action`` at the graph's current revision, or None."""
        with self._lock:
            return self._models.get(action)

    def tree(self) -> dict[str, Any]:
        """The behaviour tree's layout number and dot source."""
        with self._lock:
            return dict(self._tree)

    def trace_since(self, trace_id: int, start: int) -> dict[str, Any] | None:
        """The current trace's rows from ``start`` on, if it is trace ``trace_id``; all
        of them if it is another one. None before the first trace."""
        with self._lock:
            trace = self._trace
            if trace is None:
                return None
            first = start if trace.id == trace_id else 0
            return {
                "id": trace.id,
                "action": trace.action,
                "revision": trace.revision,
                "start": first,
                "rows": trace.rows[first:],
                "anomaly": trace.anomaly,
            }
