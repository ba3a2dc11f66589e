"""Watching a task tree tick by tick, for the page.

After every tick :meth:`TreeWatch.after_tick` records what the running action's anomaly
guard saw (the step, D/epsilon per modality and the measured state), and every
:data:`PUBLISH_INTERVAL` it publishes the rest into the :class:`~cip_bt.web.hub.Hub`:
each behaviour's status, the running action and step, the actions run so far, the
graph at its revision, the tree at its layout, and the real-time factor. It reads the
tree only, never commands anything, and runs in the thread that ticks.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from py_trees.common import Status

from cip_bt.behaviours import AnomalyGuard
from cip_bt.state import CONTROL_RATE_HZ, MODALITIES
from cip_bt.web.hub import Hub
from cip_bt.web.svg import graph_source, statuses, tree_source

if TYPE_CHECKING:
    from cip_bt.graph import TaskGraph
    from cip_bt.task_tree import TaskTree

PUBLISH_INTERVAL = 0.05
"""Wall-clock seconds between publications of the statuses (20 per second)."""


def graph_info(graph: TaskGraph) -> dict[str, Any]:
    """A plain description of ``graph`` for the page and the API."""
    return {
        "name": graph.name,
        "revision": graph.revision,
        "paths": graph.paths(),
        "nodes": {k: {"kind": n.kind, "modalities": list(n.modalities)}
                  for k, n in graph.nodes.items()},
        "actions": {
            name: {
                "source": a.source, "target": a.target, "n_steps": a.n_steps,
                "back_edge": a.back_edge,
                "thresholds": {m: round(float(v), 4) for m, v in a.model.thresholds.items()},
            }
            for name, a in graph.actions.items()
        },
        "edits": [{"revision": e.revision, "kind": e.kind, "summary": e.summary}
                  for e in graph.edits],
    }


class TreeWatch:
    """Follows a task tree for the page (see the module).

    Args:
        hub: where what is seen goes.
        tree: returns the tree to watch now, or None (before anything is taught).
        interval: wall-clock seconds between publications.
    """

    def __init__(
        self, hub: Hub, *, tree: Callable[[], TaskTree | None],
        interval: float = PUBLISH_INTERVAL,
    ) -> None:
        self.hub = hub
        self._tree_of = tree
        self.interval = float(interval)
        self._published = 0.0
        self._guards: tuple[int, list[AnomalyGuard]] = (0, [])
        self._guard: AnomalyGuard | None = None
        self._starts = 0
        self._last_step: int | None = None
        self._visited: list[str] = []
        self._layout_key: tuple[int, int] | None = None
        self._revision = -1
        self._ticks = 0
        self._clock: deque[tuple[float, int]] = deque(maxlen=200)

    def after_tick(self, world: object = None) -> None:
        """Record the tick; publish when the interval has passed."""
        self._ticks += 1
        tree = self._tree_of()
        if tree is not None:
            self._follow(tree)
        now = time.monotonic()
        self._clock.append((now, self._ticks))
        if now - self._published >= self.interval:
            self.publish()

    def new_run(self) -> None:
        """A run starts (the world was reset): no action run yet."""
        self._visited = []
        self._guard = None

    def publish(self) -> None:
        """Publish the tree's statuses, the graph and the timing into the hub now."""
        self._published = time.monotonic()
        tree = self._tree_of()
        values: dict[str, Any] = {"ticks": self._ticks, "rtf": self.real_time_factor()}
        if tree is not None:
            self._publish_shapes(tree)
            running = self._guard
            values.update(
                statuses=statuses(tree),
                running=None if running is None else running.tracker.action,
                step=self._last_step if running is not None else None,
                ratios=None if running is None else _ratios(running),
                visited=list(self._visited),
                status=tree.status.name,
                tree_revision=tree.compiled_revision,
                feedback=tree.feedback_message,
            )
        self.hub.set(**values)

    def real_time_factor(self) -> float | None:
        """Simulated seconds per wall-clock second over about the last second."""
        if len(self._clock) < 2:
            return None
        now, ticks = self._clock[-1]
        then, before = next((c for c in self._clock if now - c[0] <= 1.5), self._clock[-1])
        if now - then < 0.2 or time.monotonic() - now > 0.5:
            return None  # too short a window, or nothing ticks now
        return round((ticks - before) / CONTROL_RATE_HZ / (now - then), 3)

    def _publish_shapes(self, tree: TaskTree) -> None:
        graph = tree.graph
        if graph.revision != self._revision:
            self._revision = graph.revision
            models = {name: a.model for name, a in graph.actions.items()}
            self.hub.set_graph(graph.revision, graph_source(graph), graph_info(graph), models)
        key = (id(tree.decorated), tree.compiled_revision)
        if key != self._layout_key:
            self._layout_key = key
            self.hub.set_tree(tree_source(tree))

    def _running_guard(self, tree: TaskTree) -> AnomalyGuard | None:
        key, guards = self._guards
        if key != id(tree.decorated):
            guards = [n for n in tree.iterate() if isinstance(n, AnomalyGuard)]
            self._guards = (id(tree.decorated), guards)
        for guard in guards:
            if guard.tracker.status == Status.RUNNING:
                return guard
        return None

    def _follow(self, tree: TaskTree) -> None:
        guard = self._running_guard(tree)
        previous = self._guard
        if previous is not None and (guard is not previous or
                                     previous.tracker.starts != self._starts):
            self._finish(previous)
        if guard is None:
            return
        tracker = guard.tracker
        if guard is not self._guard:
            self._guard, self._starts, self._last_step = guard, tracker.starts, None
            self._visited.append(tracker.action)
            self.hub.start_trace(tracker.action, tree.graph.revision)
        step, measured = tracker.last_step, tracker.last_measurement
        if step is not None and measured is not None and step != self._last_step:
            self._last_step = step
            self.hub.add_row([float(step), *_ratio_row(guard), *map(float, measured)])

    def _finish(self, guard: AnomalyGuard) -> None:
        """The guard's run ended: the anomaly's own tick is the trace's last row."""
        anomaly = guard.anomaly
        if anomaly is not None and guard.status == Status.FAILURE:
            ratios = [float(anomaly.ratios[m]) for m in MODALITIES]
            last = anomaly.measurements[-1]
            self.hub.add_row([float(anomaly.t_anomaly), *ratios, *map(float, last)])
            self.hub.end_trace(anomaly.to_dict())
        else:
            self.hub.end_trace(None)
        self._guard = None


def _ratio_row(guard: AnomalyGuard) -> list[float]:
    ratios = guard.monitor.ratios
    return [round(float(ratios[m]), 4) for m in MODALITIES]


def _ratios(guard: AnomalyGuard) -> dict[str, float]:
    return dict(zip(MODALITIES, _ratio_row(guard), strict=True))
