"""The blackboard namespace a compiled task tree publishes its records under."""

from __future__ import annotations

import itertools

import py_trees

from cip_bt.behaviours.line import RobotLine
from cip_bt.records import (
    AnomalyRecord,
    DecisionRecord,
    FaultRecord,
    RetryLimitRecord,
    RetryRecord,
)

_counter = itertools.count(1)


def unique_namespace(prefix: str = "cip_bt") -> str:
    """A fresh namespace such as ``/cip_bt/task3``, unique in this process."""
    return f"/{prefix.strip('/')}/task{next(_counter)}"


class TaskBoard:
    """Read and write access to one task tree's keys: ``anomaly``, ``fault``, ``trace``,
    ``retries`` (the loops restarted in the run) and ``retry_limit`` (the loop whose
    limit ended it).

    One board serves every behaviour of a compiled tree, so two trees with different
    namespaces never see each other's records. Every record is written by assignment
    (the trace as a new list), so py_trees' activity stream shows a WRITE for each.

    :meth:`close` releases the keys and the blackboard client, so a long-running
    application creating and discarding tasks does not grow the blackboard; the last
    records stay readable here. The next :meth:`reset` (the start of a run) or
    :meth:`open` registers them again.

    The board also carries the task's :class:`~cip_bt.behaviours.line.RobotLine`
    (:attr:`line`), which every behaviour's robot calls go through, so that one stop
    reaches them all.

    Args:
        namespace: absolute blackboard namespace, for example ``/cip_bt/sorting``.
        name: the blackboard client's name (what the activity stream shows);
            ``cip_bt<namespace>`` by default.

    Attributes:
        line: the task's :class:`~cip_bt.behaviours.line.RobotLine`.
    """

    KEYS = ("anomaly", "fault", "trace", "retries", "retry_limit")

    def __init__(self, namespace: str, *, name: str | None = None) -> None:
        if not isinstance(namespace, str) or not namespace.strip("/"):
            raise ValueError(f"namespace must be a non-empty string, got {namespace!r}")
        self.namespace = "/" + namespace.strip("/")
        self.name = name or f"cip_bt{self.namespace}"
        self._client: py_trees.blackboard.Client | None = None
        self._kept: dict[str, object] = _cleared()
        self.line = RobotLine()
        self.reset()

    @property
    def is_open(self) -> bool:
        """Whether the keys are registered on the blackboard."""
        return self._client is not None

    def open(self) -> None:
        """Register the keys (again, after :meth:`close`) with the last records."""
        if self._client is not None:
            return
        client = py_trees.blackboard.Client(name=self.name, namespace=self.namespace)
        for key in self.KEYS:
            client.register_key(key=key, access=py_trees.common.Access.WRITE)
            client.set(key, self._kept[key])
        self._client = client

    def close(self) -> None:
        """Keep the records here, then release the keys and the client."""
        client = self._client
        if client is None:
            return
        self._kept = {key: client.get(key) for key in self.KEYS}
        self._client = None
        client.unregister(clear=True)

    def key(self, name: str) -> str:
        """The absolute blackboard key of ``name``."""
        return f"{self.namespace}/{name}"

    def reset(self) -> None:
        """Clear the records at the start of a run (opening the board if closed)."""
        self._kept = _cleared()
        if self._client is None:
            self.open()
            return
        for key, value in self._kept.items():
            self._client.set(key, value)

    @property
    def anomaly(self) -> AnomalyRecord | None:
        """The anomaly of the current run, or None."""
        return self._get("anomaly")

    @property
    def fault(self) -> FaultRecord | None:
        """The fault of the current run, or None."""
        return self._get("fault")

    @property
    def trace(self) -> list[DecisionRecord]:
        """The decisions taken in the current run, in order."""
        return self._get("trace")

    @property
    def retries(self) -> list[RetryRecord]:
        """The loops restarted in the current run, in order."""
        return self._get("retries")

    @property
    def retry_limit(self) -> RetryLimitRecord | None:
        """The retry limit that ended the current run, or None."""
        return self._get("retry_limit")

    def record_retry(self, record: RetryRecord) -> None:
        """Add a restarted loop to the run's retries (a new list, so the write is seen)."""
        self._set("retries", [*self.retries, record])

    def publish_retry_limit(self, record: RetryLimitRecord) -> None:
        """Publish the retry limit that ended the run."""
        self._set("retry_limit", record)

    def publish_anomaly(self, record: AnomalyRecord) -> None:
        """Publish the anomaly that stopped the run."""
        self._set("anomaly", record)

    def publish_fault(self, record: FaultRecord) -> None:
        """Publish the fault that stopped the run."""
        self._set("fault", record)

    def record_decision(self, record: DecisionRecord) -> None:
        """Add a decision to the trace (a new list, so that the write is seen)."""
        self._set("trace", [*self.trace, record])

    def _get(self, key: str):
        if self._client is None:
            return self._kept[key]
        return self._client.get(key)

    def _set(self, key: str, value: object) -> None:
        if self._client is None:
            self._kept[key] = value
        else:
            self._client.set(key, value)


class BoardRecords:
    """The records of a task's :class:`TaskBoard` (its ``board``), as read-only properties.

    What a task shows its host, whether it runs in py_trees
    (:class:`~cip_bt.task_tree.TaskTree`) or in BehaviorTree.CPP
    (:class:`~cip_bt.btcpp.CipNodes`).
    """

    board: TaskBoard

    @property
    def namespace(self) -> str:
        """The blackboard namespace of the records."""
        return self.board.namespace

    @property
    def anomaly(self) -> AnomalyRecord | None:
        """The anomaly that stopped the current (or last) run, or None."""
        return self.board.anomaly

    @property
    def fault(self) -> FaultRecord | None:
        """The fault that stopped the current (or last) run, or None."""
        return self.board.fault

    @property
    def trace(self) -> list[DecisionRecord]:
        """The decisions taken in the current (or last) run (a copy)."""
        return list(self.board.trace)

    @property
    def retries(self) -> list[RetryRecord]:
        """The loops restarted in the current (or last) run (a copy)."""
        return list(self.board.retries)

    @property
    def retry_limit(self) -> RetryLimitRecord | None:
        """The retry limit that ended the current (or last) run, or None."""
        return self.board.retry_limit


def _cleared() -> dict[str, object]:
    """The records of a run that has not started."""
    return {"anomaly": None, "fault": None, "trace": [], "retries": [], "retry_limit": None}
