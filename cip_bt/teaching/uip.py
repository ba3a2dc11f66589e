"""User-triggered incremental programming (UIP, Sect. 2.4 and 6.2), the second baseline.

The task graph of CIP, but during programming the robot detects nothing by itself: the
user watches an execution and presses a button. The robot stops at that step, the
decision state goes in there, and the user demonstrates the new action from there; as
in CIP the scene is then restored, the robot brought back to the step and the new
demonstration repeated, and both encode the new action.

The decision state needs a modality, which no anomaly names. It takes the modality
whose first samples differ most between its branches (:func:`decision_modality`),
measured in units of the sensor resolution per dimension and divided by the square root
of the modality's number of dimensions, so that the seven pose dimensions do not
outvote the two of the gripper. Where the user pressed before the robot could sense the
new condition, all differences are small and the choice is close to arbitrary: that is
the failure the paper observed (Fig. 10b, 13e-f).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from cip_bt.behaviours import unique_namespace
from cip_bt.learning import ActionModel
from cip_bt.state import CONTROL_RATE_HZ, MODALITIES, ORIENTATION, quat_align
from cip_bt.task_tree import TaskTree
from cip_bt.teaching.cip import CipSession, SessionError
from cip_bt.teaching.execution import Execution, execute, find_tracker, running_action

if TYPE_CHECKING:
    from cip_bt.sim import World


def modality_differences(branches: Sequence[ActionModel]) -> dict[str, float]:
    """Per modality, the largest difference between the branches' first mean samples.

    Each dimension is divided by the sensor resolution (the models' noise floor); a
    modality's difference is the Euclidean norm over its dimensions divided by the
    square root of their number.
    """
    if len(branches) < 2:
        raise ValueError("need at least two branches to compare")
    scale = np.max([b.noise_floor for b in branches], axis=0)
    firsts = [b.mean[0].copy() for b in branches]
    out = {name: 0.0 for name in MODALITIES}
    for a, b in itertools.combinations(firsts, 2):
        b = b.copy()
        b[ORIENTATION] = quat_align(b[ORIENTATION], a[ORIENTATION])
        diff = (a - b) / scale
        for name, part in MODALITIES.items():
            size = part.stop - part.start
            out[name] = max(out[name], float(np.linalg.norm(diff[part]) / math.sqrt(size)))
    return out


def decision_modality(branches: Sequence[ActionModel]) -> str:
    """The modality a user-placed decision state decides on (see the module docs)."""
    differences = modality_differences(branches)
    return max(differences, key=differences.__getitem__)


@dataclass(frozen=True)
class Sensed:
    """When a monitored execution first sensed its condition (t_thresh of its anomaly).

    Attributes:
        tick: the tick of the execution, from 0.
        action: the action the anomaly was sensed in.
        step: t_thresh, the step of that action.
        modality: the modality that fired.
        position: the hand's measured position then (3,).
    """

    tick: int
    action: str
    step: int
    modality: str
    position: tuple[float, ...] = ()


@dataclass(frozen=True)
class Press:
    """Where a UIP user's button press put a decision state.

    Attributes:
        tick: the tick of the execution at the press, from 0.
        action: the action running then.
        step: its step (the split step of the decision state).
        decision: the id of the new decision state.
        modality: the modality it decides on.
        differences: the first-sample differences per modality it was chosen by.
    """

    tick: int
    action: str
    step: int
    decision: str
    modality: str
    differences: dict[str, float]


class UipSession(CipSession):
    """A UIP teaching session: the CIP graph, grown where the user presses the button.

    :meth:`teach` is CIP's first demonstration; :meth:`press` is one programming run
    during which the user watches and may press the button, at any tick of the
    execution: the press splits whichever action is running there. :meth:`check` is a
    programming run the user only watches. No run is monitored, in programming or in
    :meth:`evaluate`: in UIP the robot detects nothing itself, and success is judged by
    the scene alone. (:meth:`sense` is the one monitored run, which nobody sees: the
    study's reference for when the robot could have sensed the condition.)
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._unmonitored: TaskTree | None = None

    def _unwatched(self) -> TaskTree:
        """The task without monitoring, made once; it recompiles with the graph."""
        if self._unmonitored is None:
            namespace = unique_namespace(f"cip_bt/{self.task_name}/uip")
            self._unmonitored = TaskTree(
                self._require_graph(), self.world.robot, namespace=namespace, monitoring=False
            )
        return self._unmonitored

    def sense(self, condition: str, *, seed: int | None = None) -> Sensed | None:
        """When the robot could first sense ``condition``: a monitored run nobody sees.

        The t_thresh of the anomaly the current graph raises on ``condition`` (with the
        placement ``seed``, a fresh one by default), as a tick of the execution; None if
        it raises none. The study reports button presses against it; it changes nothing.
        """
        tree = self._require_tree()
        self.world.reset(condition, self.next_seed() if seed is None else seed)
        timeline: list[tuple[str, int] | None] = []
        hand: list[tuple[float, ...]] = []

        def record() -> bool:
            timeline.append(running_action(tree))
            hand.append(tuple(float(v) for v in self.world.robot.measure()[:3]))
            return False

        execution = execute(tree, self.world, until=record)
        anomaly = execution.anomaly
        if anomaly is None:
            return None
        where = (anomaly.action, int(anomaly.t_thresh))
        ticks = [k for k, at in enumerate(timeline) if at == where]
        if not ticks:
            return None
        tick = ticks[0]
        return Sensed(tick, anomaly.action, int(anomaly.t_thresh), anomaly.modality, hand[tick])

    def check(
        self,
        condition: str,
        *,
        seed: int | None = None,
        watch: Callable[[World], object] | None = None,
    ) -> Execution:
        """A programming run on ``condition`` that the user watches without pressing.

        Args:
            condition: the scene's condition.
            seed: the placement; a fresh one by default.
            watch: called after every tick with the world (what the user sees); what it
                returns is ignored.
        """
        self.world.reset(condition, self.next_seed() if seed is None else seed)
        world = self.world
        until = None if watch is None else (lambda: bool(watch(world)) and False)
        execution = execute(self._unwatched(), world, until=until)
        self.executions.append(execution)
        self.log.add("run", "  check " + execution.describe(), **execution.to_dict())
        return execution

    def evaluate(self, conditions: Sequence[str], *, repeats: int = 1) -> list[Execution]:
        """Execute each condition ``repeats`` times with fresh placements, unmonitored.

        In UIP the robot never detects anything itself: a wrong branch fails by the
        scene's check (a collision, a misplaced object), not by a stop.
        """
        results = []
        for condition in conditions:
            for _ in range(repeats):
                self.world.reset(condition, self.next_seed())
                execution = execute(self._unwatched(), self.world)
                self.executions.append(execution)
                self.log.add("run", "  evaluation " + execution.describe(), quiet=True)
                results.append(execution)
        return results

    def press(
        self, condition: str, presses: Callable[[World], bool], *, seed: int | None = None
    ) -> Press | None:
        """A programming run on ``condition`` during which the user may press the button.

        Args:
            condition: the scene's condition.
            presses: called after every tick with the world (what the user sees); the
                first True is the press.
            seed: the placement; a fresh one by default.

        Returns:
            Where the press put the new decision state, or None if the run ended
            without a press.
        """
        world = self.world
        unwatched = self._unwatched()
        seed = self.next_seed() if seed is None else seed
        world.reset(condition, seed)
        state: dict[str, Any] = {"ticks": 0, "pressed": False, "at": None}

        def stop() -> bool:
            state["ticks"] += 1
            if not state["pressed"]:
                state["pressed"] = bool(presses(world))
                if not state["pressed"]:
                    return False
            at = running_action(unwatched)
            if at is None or at[1] < 1:  # an action's first step cannot be split: a tick on
                return False
            state["at"] = at
            return True

        run = execute(unwatched, world, until=stop)
        if state["at"] is None:
            self.executions.append(run)
            self.log.add("run", f"  {condition}: no press; " + run.describe(), **run.to_dict())
            return None
        tick = state["ticks"] - 1
        action, step = state["at"]
        self.log.add(
            "run",
            f"{condition}: the user presses the button at step {step} of {action} "
            f"(tick {tick}, {tick / CONTROL_RATE_HZ:.2f} s)",
            condition=condition,
            step=step,
            action=action,
            tick=tick,
        )
        at_press = find_tracker(unwatched, action).measurements()[-1:]
        decision, modality, differences = self._split_at(condition, seed, action, step, at_press)
        return Press(tick, action, step, decision, modality, differences)

    def _split_at(
        self, condition: str, seed: int, action: str, step: int, at_press: np.ndarray
    ) -> tuple[str, str, dict[str, float]]:
        """Demonstrate from the press, bring the robot back, encode, split, attach."""
        graph = self._require_graph()
        world = self.world
        unwatched = self._unwatched()
        current = graph.action(action)
        rest = self.demonstrate("demonstration of a new action from the button press")
        user = np.concatenate([at_press, rest])
        self.teacher.restore(world)
        world.reset(condition, seed)
        back = execute(unwatched, world, stop_at=(action, step))
        self._expect_stopped(back, action, step)
        model = self.repeat_and_encode(user, name="the new action")
        tail = current.model.split(step)[1]
        differences = modality_differences([tail, model])  # for the log
        modality = decision_modality([tail, model])
        decision = graph.split(action, step, modality=modality)
        self.log_edit()
        graph.add_action(decision, model)
        self.log_edit()
        self.log.add(
            "choice",
            f"  the decision state decides on {modality} "
            f"(first-sample differences: "
            + ", ".join(f"{k} {v:.1f}" for k, v in differences.items())
            + ")",
            choice="press",
            modality=modality,
            differences=differences,
        )
        return decision, modality, differences

    @staticmethod
    def _expect_stopped(run: Execution, action: str, step: int) -> None:
        if run.status.name != "RUNNING":
            raise SessionError(
                f"the execution ended ({run.describe()}) before {action} reached step {step}"
            )
