"""The blackboard namespace a compiled task tree publishes its records under."""

from __future__ import annotations

import itertools

import py_trees

from cip_bt.records import AnomalyRecord, DecisionRecord, FaultRecord

_counter = itertools.count(1)


def unique_namespace(prefix: str = "cip_bt") -> str:
    """A fresh namespace such as ``/cip_bt/task3``, unique in this process."""
    return f"/{prefix.strip('/')}/task{next(_counter)}"


class TaskBoard:
    """Read and write access to one task tree's keys: ``anomaly``, ``fault``, ``trace``.

    One board serves every behaviour of a compiled tree, so two trees with different
    namespaces never see each other's records.

    Args:
        namespace: absolute blackboard namespace, for example ``/cip_bt/sorting``.
    """

    KEYS = ("anomaly", "fault", "trace")

    def __init__(self, namespace: str) -> None:
        if not isinstance(namespace, str) or not namespace.strip("/"):
            raise ValueError(f"namespace must be a non-empty string, got {namespace!r}")
        self.namespace = "/" + namespace.strip("/")
        self._client = py_trees.blackboard.Client(
            name=f"cip_bt{self.namespace}", namespace=self.namespace
        )
        for key in self.KEYS:
            self._client.register_key(key=key, access=py_trees.common.Access.WRITE)
        self.reset()

    def key(self, name: str) -> str:
        """The absolute blackboard key of ``name``."""
        return f"{self.namespace}/{name}"

    def reset(self) -> None:
        """Clear the records at the start of a run."""
        self._client.anomaly = None
        self._client.fault = None
        self._client.trace = []

    @property
    def anomaly(self) -> AnomalyRecord | None:
        """The anomaly of the current run, or None."""
        return self._client.anomaly

    @property
    def fault(self) -> FaultRecord | None:
        """The fault of the current run, or None."""
        return self._client.fault

    @property
    def trace(self) -> list[DecisionRecord]:
        """The decisions taken in the current run, in order."""
        return self._client.trace

    def publish_anomaly(self, record: AnomalyRecord) -> None:
        """Publish the anomaly that stopped the run."""
        self._client.anomaly = record

    def publish_fault(self, record: FaultRecord) -> None:
        """Publish the fault that stopped the run."""
        self._client.fault = record

    def record_decision(self, record: DecisionRecord) -> None:
        """Append a decision to the trace."""
        self._client.trace.append(record)
