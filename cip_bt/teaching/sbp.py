"""Sequential batch programming (SBP, Sect. 2.3 and 6.2), the first baseline.

Teaching and execution are separate phases. The teacher first demonstrates every
solution, one per condition, each followed by its robot repetition and encoded as an
action of a solution pool. Execution runs the nominal solution; at an anomaly a
:class:`~cip_bt.behaviours.SolutionPool` switches to the nearest state, in Mahalanobis
distance, of any other solution and continues from there.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import py_trees

from cip_bt.behaviours import SolutionPool
from cip_bt.learning import DEFAULT_CONSECUTIVE, ActionModel
from cip_bt.state import GRASP_STATUS, ORIENTATION, quat_angle
from cip_bt.teaching.cip import SESSION_COMPONENTS_PER_SECOND
from cip_bt.teaching.execution import Execution, settle, tick_in_world
from cip_bt.teaching.log import SessionLog
from cip_bt.teaching.teacher import Teacher

if TYPE_CHECKING:
    from cip_bt.sim import World


def phase_of(model: ActionModel, step: int) -> str:
    """The phase of a solution at ``step``: "before grasp", "holding" or "after release"."""
    held = np.flatnonzero(model.mean[:, GRASP_STATUS] > 0.5)
    if len(held) == 0 or step < held[0]:
        return "before grasp"
    return "holding" if step <= held[-1] else "after release"


def entry_geometry(model: ActionModel, measured: np.ndarray, step: int) -> dict[str, float]:
    """How far [m] the measured position was from the entry state, and from the nearest
    state of the solution while it holds the object, with the Mahalanobis distances
    there: the figures that show whether a switch chose a near state or an uncertain one.
    """
    measured = np.asarray(measured, dtype=np.float64)
    position = measured[:3]
    held = np.flatnonzero(model.mean[:, GRASP_STATUS] > 0.5)
    series = np.broadcast_to(measured, (model.n_steps, measured.shape[0]))
    total = np.sqrt((model.mahalanobis_series(series) ** 2).sum(axis=1))
    out = {
        "entry_distance_m": float(np.linalg.norm(model.mean[step, :3] - position)),
        "entry_mahalanobis": float(total[step]),
    }
    if len(held):
        gaps = np.linalg.norm(model.mean[held, :3] - position, axis=1)
        nearest = int(held[np.argmin(gaps)])
        out["nearest_holding_m"] = float(gaps.min())
        out["nearest_holding_mahalanobis"] = float(total[nearest])
    return out


def turn_done_at(model: ActionModel, step: int) -> float:
    """How far [deg] the hand of a solution has turned at ``step`` since it grasped."""
    held = np.flatnonzero(model.mean[:, GRASP_STATUS] > 0.5)
    start = int(held[0]) if len(held) else 0
    angle = quat_angle(model.mean[step, ORIENTATION], model.mean[start, ORIENTATION])
    return math.degrees(float(angle))


def turn_while_holding(model: ActionModel) -> float:
    """The largest turn [deg] of a solution's hand, from its grasp, while it holds."""
    held = np.flatnonzero(model.mean[:, GRASP_STATUS] > 0.5)
    if len(held) == 0:
        return 0.0
    angles = quat_angle(model.mean[held, ORIENTATION], model.mean[held[0], ORIENTATION])
    return math.degrees(float(np.max(angles)))


class SbpSession:
    """Program a solution pool by demonstration and execute it.

    Args:
        world: the simulated world.
        teacher: who demonstrates.
        seed: seeds placements and encodings.
        echo: called with each log line.
        components_per_second: GMM components per second (as for CIP).
        consecutive: e, the anomaly run length.

    Attributes:
        solutions: the encoded solutions, the nominal one first.
        log: every interaction.
        executions: every execution, in order.
    """

    def __init__(
        self,
        world: World,
        teacher: Teacher,
        *,
        seed: int = 0,
        echo: Callable[[str], None] | None = None,
        components_per_second: float = SESSION_COMPONENTS_PER_SECOND,
        consecutive: int = DEFAULT_CONSECUTIVE,
    ) -> None:
        self.world = world
        self.teacher = teacher
        self.seed = int(seed)
        self.components_per_second = float(components_per_second)
        self.consecutive = int(consecutive)
        self.log = SessionLog(echo=echo)
        self.solutions: list[ActionModel] = []
        self.conditions: list[str] = []
        self.executions: list[Execution] = []
        self._runs = 0

    def next_seed(self) -> int:
        """A fresh placement seed for the next run."""
        self._runs += 1
        return self.seed * 10_000 + self._runs

    def program(self, conditions: Sequence[str]) -> list[ActionModel]:
        """Demonstrate one solution per condition, the nominal condition first."""
        from cip_bt.sim import replay

        world = self.world
        for condition in conditions:
            world.reset(condition, self.next_seed())
            demonstration = self.teacher.demonstrate(world)
            self.log.add(
                "demonstration",
                f"  the user demonstrates the solution for {condition} "
                f"({len(demonstration) / 50:.1f} s)",
                condition=condition,
                n_steps=len(demonstration),
            )
            self.teacher.restore(world)
            repetition = replay(world, demonstration)
            self.log.add("repetition", f"  the robot repeats it ({len(repetition) / 50:.1f} s)")
            model = ActionModel.fit(
                [demonstration, repetition],
                seed=self.seed,
                components_per_second=self.components_per_second,
            )
            self.solutions.append(model)
            self.conditions.append(condition)
            self.log.add(
                "encoding",
                f"  solution {len(self.solutions) - 1} ({condition}): {model.n_steps} steps",
                n_steps=model.n_steps,
            )
        return self.solutions

    def tree(self) -> py_trees.behaviour.Behaviour:
        """The execution as a py_trees tree: the pool, then the end."""
        pool = SolutionPool(
            "solution pool",
            solutions=self.solutions,
            robot=self.world.robot,
            consecutive=self.consecutive,
        )
        return py_trees.composites.Sequence(
            "sbp", memory=True, children=[pool, py_trees.behaviours.Success(name="end")]
        )

    def run(self, condition: str, *, seed: int | None = None) -> Execution:
        """Execute the pool once on ``condition``."""
        if not self.solutions:
            raise RuntimeError("nothing programmed yet: call program() first")
        world = self.world
        world.reset(condition, self.next_seed() if seed is None else seed)
        root = self.tree()
        pool = root.children[0]
        try:
            status, ticks = tick_in_world(root, world)
        finally:
            pool.shutdown()  # releases the pool's board; its records stay on the pool
        settle(world)
        execution = Execution(
            condition=condition,
            seed=world.seed,
            status=status,
            success=world.success(),
            ticks=ticks,
            fault=pool.fault,
            details={
                "transitions": [
                    {
                        **t.to_dict(),
                        "entry_phase": phase_of(self.solutions[t.to_solution], t.to_step),
                        "turn_done_deg": turn_done_at(self.solutions[t.to_solution], t.to_step),
                        "turn_total_deg": turn_while_holding(self.solutions[t.to_solution]),
                        **entry_geometry(
                            self.solutions[t.to_solution], np.array(t.measured), t.to_step
                        ),
                    }
                    for t in pool.transitions
                ],
                "reason": pool.reason,
            },
        )
        switches = ", ".join(
            f"{t.modality} anomaly at step {t.from_step} of solution {t.from_solution} -> "
            f"solution {t.to_solution} step {t.to_step}"
            for t in pool.transitions
        )
        self.executions.append(execution)
        self.log.add(
            "run",
            f"{condition}: {status.name.lower()}"
            + (f" after switching ({switches})" if switches else "")
            + (f"; {pool.reason}" if pool.reason else "")
            + f"; {'goal reached' if execution.success else 'goal not reached'}",
            **execution.to_dict(),
        )
        return execution

    def evaluate(self, conditions: Sequence[str], *, repeats: int = 1) -> list[Execution]:
        """Execute each condition ``repeats`` times with fresh placements."""
        return [self.run(c) for c in conditions for _ in range(repeats)]
