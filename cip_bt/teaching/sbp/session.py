"""SbpSession: sequential batch programming (SBP, Sect. 2.3 and 6.2), the first baseline.

Teaching and execution are separate phases. The teacher first demonstrates every
solution, one per condition, several times if asked (``demonstrations``, each from home
with the objects set out afresh); the robot repeats the first demonstration, and all of
them are encoded together as one action of a solution pool. Execution runs the nominal
solution; at an anomaly a :class:`~cip_bt.teaching.sbp.pool.SolutionPool` switches to
the nearest state, in Mahalanobis distance, of any other solution and continues from
there. A user who checks the pool and sees a condition fail may
:meth:`SbpSession.replace` its solution with as many new demonstrations.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import py_trees

from cip_bt.errors import SessionError
from cip_bt.learning import DEFAULT_CONSECUTIVE, ActionModel
from cip_bt.teaching.cip import SESSION_COMPONENTS_PER_SECOND
from cip_bt.teaching.encode import demonstrate, repeat_and_fit
from cip_bt.teaching.execution import Execution, settle, tick_in_world
from cip_bt.teaching.log import SessionLog
from cip_bt.teaching.sbp.pool import SolutionPool
from cip_bt.teaching.sbp.switches import Transition
from cip_bt.teaching.teacher import Teacher
from cip_bt.validation import check_scalar

if TYPE_CHECKING:
    from cip_bt.sim import World


class SbpSession:
    """Program a solution pool by demonstration and execute it.

    Args:
        world: the simulated world.
        teacher: who demonstrates.
        seed: seeds placements and encodings.
        echo: called with each log line.
        components_per_second: GMM components per second (as for CIP).
        consecutive: e, the anomaly run length.
        exclude_visited: the pool leaves solutions already executed out of its
            entry-point search (not the paper's pool; off by default).
        noise_floor: the sensor-resolution floor the solutions are encoded with
            (:data:`~cip_bt.learning.noise.DEFAULT_NOISE_FLOOR` by default).
        fit_options: further keywords for :meth:`ActionModel.fit`.
        demonstrations: demonstrations of each solution (the robot repeats the first).
        arrival_ticks: how long a switch may take to reach its entry state
            (:class:`~cip_bt.teaching.sbp.pool.SolutionPool`); None: the duration of
            the solution it enters.

    Attributes:
        solutions: the encoded solutions, the nominal one first.
        log: every interaction.
        executions: every execution, in order.
        transitions: the switches of each execution, one list per entry of
            :attr:`executions`; an execution's ``details`` hold them as plain values.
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
        exclude_visited: bool = False,
        noise_floor: np.ndarray | None = None,
        fit_options: dict[str, Any] | None = None,
        demonstrations: int = 1,
        arrival_ticks: int | None = None,
    ) -> None:
        check_scalar(demonstrations, "demonstrations", int, min_val=1)
        self.demonstrations = demonstrations
        self.arrival_ticks = arrival_ticks
        self.world = world
        self.exclude_visited = bool(exclude_visited)
        self.noise_floor = noise_floor
        self.fit_options = dict(fit_options or {})
        self.teacher = teacher
        self.seed = int(seed)
        self.components_per_second = float(components_per_second)
        self.consecutive = int(consecutive)
        self.log = SessionLog(echo=echo)
        self.solutions: list[ActionModel] = []
        self.conditions: list[str] = []
        self.executions: list[Execution] = []
        self.transitions: list[list[Transition]] = []
        self._runs = 0

    def next_seed(self) -> int:
        """A fresh placement seed for the next run."""
        self._runs += 1
        return self.seed * 10_000 + self._runs

    def program(self, conditions: Sequence[str]) -> list[ActionModel]:
        """Demonstrate one solution per condition, the nominal condition first."""
        for condition in conditions:
            self.solutions.append(self.demonstrate_solution(condition))
            self.conditions.append(condition)
            self.log.add(
                "encoding",
                f"  solution {len(self.solutions) - 1} ({condition}): "
                f"{self.solutions[-1].n_steps} steps",
                n_steps=self.solutions[-1].n_steps,
            )
        return self.solutions

    def replace(self, condition: str) -> ActionModel:
        """Demonstrate the solution of ``condition`` anew; it replaces the old one."""
        index = self.conditions.index(condition)
        self.solutions[index] = self.demonstrate_solution(condition)
        self.log.add(
            "encoding",
            f"  solution {index} ({condition}) replaced: {self.solutions[index].n_steps} steps",
            n_steps=self.solutions[index].n_steps,
            replaced=index,
        )
        return self.solutions[index]

    def demonstrate_solution(self, condition: str) -> ActionModel:
        """The demonstrations of ``condition`` from home, the repetition of the first in
        its placement, all encoded together."""
        world = self.world
        first_seed = self.next_seed()
        trials = []
        for number in range(self.demonstrations):
            world.reset(condition, first_seed if number == 0 else self.next_seed())
            what = f"the user demonstrates the solution for {condition}"
            if self.demonstrations > 1:
                what += f" ({number + 1} of {self.demonstrations})"
            trials.append(demonstrate(world, self.teacher, self.log, what, condition=condition))
        if self.demonstrations > 1:  # the repetition in the first one's placement
            world.reset(condition, first_seed)
        self.teacher.restore(world)
        options = dict(self.fit_options)
        if self.noise_floor is not None:
            options["noise_floor"] = self.noise_floor
        return repeat_and_fit(
            world,
            trials[0],
            self.log,
            seed=self.seed,
            components_per_second=self.components_per_second,
            more=trials[1:],
            **options,
        )

    def tree(self) -> py_trees.behaviour.Behaviour:
        """The execution as a py_trees tree: the pool, then the end."""
        pool = SolutionPool(
            "solution pool",
            solutions=self.solutions,
            robot=self.world.robot,
            consecutive=self.consecutive,
            exclude_visited=self.exclude_visited,
            arrival_ticks=self.arrival_ticks,
        )
        return py_trees.composites.Sequence(
            "sbp", memory=True, children=[pool, py_trees.behaviours.Success(name="end")]
        )

    def run(self, condition: str, *, seed: int | None = None) -> Execution:
        """Execute the pool once on ``condition``."""
        if not self.solutions:
            raise SessionError("nothing programmed yet: call program() first")
        world = self.world
        world.reset(condition, self.next_seed() if seed is None else seed)
        root = self.tree()
        pool = root.children[0]
        assert isinstance(pool, SolutionPool)  # tree() puts the pool first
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
                "transitions": [t.to_dict() for t in pool.transitions],
                "arrivals": list(pool.arrivals),
                "reason": pool.reason,
            },
        )
        switches = ", ".join(
            f"{t.modality} anomaly at step {t.from_step} of solution {t.from_solution} -> "
            f"solution {t.to_solution} step {t.to_step}"
            for t in pool.transitions
        )
        self.executions.append(execution)
        self.transitions.append(list(pool.transitions))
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
