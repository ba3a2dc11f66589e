"""Which sensor tells a demo's conditions apart, and what the camera sees in each.

:func:`tells_apart` runs the first action as first encoded (the one demonstration and
its repetition) from home in every condition with monitoring off, to its end, and
measures each modality's D / epsilon through the run: its largest value, and its largest
value held for e steps in a row (what the monitor fires on). A modality whose held
value stays at or below 1 in a condition cannot tell that condition from the taught
one. :func:`camera_views` keeps the camera's frame of each condition.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from py_trees.common import Status

from cip_bt.behaviours import TaskBoard
from cip_bt.compiler import compile_action
from cip_bt.demo.plots import ratio_series
from cip_bt.graph import Action
from cip_bt.learning import ActionModel
from cip_bt.teaching.execution import tick_in_world

if TYPE_CHECKING:
    from cip_bt.sim import World
    from cip_bt.teaching import CipSession

__all__ = ["TellsApart", "camera_views", "tells_apart"]


@dataclass(frozen=True)
class TellsApart:
    """The first action run unmonitored in every condition.

    Attributes:
        series: per condition, the samples measured through the run.
        largest: per condition and modality, the largest D / epsilon of the run.
        held: per condition and modality, the largest D / epsilon held for e steps.
        consecutive: e.
    """

    series: dict[str, np.ndarray]
    largest: dict[str, dict[str, float]]
    held: dict[str, dict[str, float]]
    consecutive: int

    def lines(self) -> list[str]:
        """The transcript's lines: per condition, each modality's figures."""
        out = []
        for condition, largest in self.largest.items():
            shown = ", ".join(
                f"{m} {largest[m]:.2f} ({self.held[condition][m]:.2f})" for m in largest
            )
            out.append(f"  {condition}: {shown}")
        return out

    def to_dict(self) -> dict[str, object]:
        """Plain values for summary.json (the series left out)."""
        return {"consecutive": self.consecutive, "largest": self.largest, "held": self.held}


def tells_apart(session: CipSession, first: ActionModel, conditions: Sequence[str]) -> TellsApart:
    """Run ``first`` unmonitored from home in each condition (fresh placements of the
    session) and measure each modality's D / epsilon through the run (see the module).

    Raises:
        RuntimeError: a run did not reach the action's end.
    """
    world = session.world
    graph = session.graph
    e = graph.consecutive if graph is not None else 30
    alpha = graph.alpha if graph is not None else 1.0 / 3.0
    names = list(first.layout.modalities)
    series, largest, held = {}, {}, {}
    for condition in conditions:
        world.reset(condition, session.next_seed())
        measured = _unmonitored(world, first, f"/cip_bt/{session.task_name}/apart", alpha, e)
        ratios = ratio_series(first, measured)
        windows = np.lib.stride_tricks.sliding_window_view(ratios, e, axis=0).min(axis=-1)
        series[condition] = measured
        largest[condition] = dict(zip(names, ratios.max(axis=0).tolist(), strict=True))
        held[condition] = dict(zip(names, windows.max(axis=0).tolist(), strict=True))
    return TellsApart(series=series, largest=largest, held=held, consecutive=e)


def _unmonitored(world: World, model: ActionModel, namespace: str, alpha: float, e: int):
    """The samples of ``model`` run from where the robot is to its end, unmonitored."""
    board = TaskBoard(namespace)
    guard = compile_action(
        Action("s1", "start", "end", model), world.robot, board=board, alpha=alpha,
        consecutive=e, monitoring=False,
    )
    try:
        status, _ = tick_in_world(guard, world)
    finally:
        board.close()
    if status != Status.SUCCESS:
        raise RuntimeError(f"the action did not run to its end: {guard.feedback_message}")
    return guard.tracker.measurements()


def camera_views(
    world: World, conditions: Sequence[str], *, seed: int
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The camera's first frame (colours and the watched object's mask) in each
    condition, placed and lit by ``seed``; empty for a world without a camera."""
    if world.camera is None:
        return {}
    views = {}
    for condition in conditions:
        world.reset(condition, seed)
        rgb, mask = world.camera.image()
        views[condition] = (rgb.copy(), mask.copy())
    return views
