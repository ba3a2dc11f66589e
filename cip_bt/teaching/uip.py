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
from collections.abc import Sequence

import numpy as np

from cip_bt.learning import ActionModel
from cip_bt.robot import CONTROL_RATE_HZ
from cip_bt.state import MODALITIES, ORIENTATION, quat_align
from cip_bt.task_tree import TaskTree
from cip_bt.teaching.cip import CipSession, SessionError
from cip_bt.teaching.execution import Execution, execute, find_tracker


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


class UipSession(CipSession):
    """A UIP teaching session: the CIP graph, grown where the user presses the button.

    :meth:`teach` is CIP's first demonstration; :meth:`press` is one programming run
    with the user's button press. Executions after programming (:meth:`run` with
    ``learn=False``, :meth:`evaluate`) are monitored like CIP's, so a wrong branch ends
    in an anomaly stop rather than a collision; success is judged by the scene alone.
    """

    def sense_step(self, condition: str, action: str = "s1") -> int | None:
        """The first step at which the robot could sense ``condition`` during ``action``.

        A monitored execution that nobody sees: the t_thresh of the anomaly it raises,
        or None if it raises none. This is the reference the study draws users' button
        presses from; it does not change the graph.
        """
        tree = self._require_tree()
        self.world.reset(condition, self.next_seed())
        execution = execute(tree, self.world)
        anomaly = execution.anomaly
        if anomaly is None or anomaly.action != action:
            return None
        return int(anomaly.t_thresh)

    def press(self, condition: str, step: int, *, action: str = "s1") -> str:
        """The user presses the button at ``step`` of ``action`` while it runs on ``condition``.

        Returns:
            The id of the new decision state.
        """
        graph = self._require_graph()
        world = self.world
        current = graph.action(action)
        if not 0 < step < current.n_steps:
            raise SessionError(
                f"the button must be pressed within {action}, steps 1..{current.n_steps - 1}"
            )
        unwatched = TaskTree(
            graph, world.robot, namespace=f"/cip_bt/{self.task_name}/uip", monitoring=False
        )
        seed = self.next_seed()
        world.reset(condition, seed)
        run = execute(unwatched, world, stop_at=(action, step))
        self._expect_stopped(run, action, step)
        at_press = find_tracker(unwatched, action).measurements()[-1:]
        self.log.add(
            "run",
            f"{condition}: the user presses the button at step {step} of {action} "
            f"({step / CONTROL_RATE_HZ:.2f} s)",
            condition=condition,
            step=step,
            action=action,
        )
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
        return decision

    @staticmethod
    def _expect_stopped(run: Execution, action: str, step: int) -> None:
        if run.status.name != "RUNNING":
            raise SessionError(
                f"the execution ended ({run.describe()}) before {action} reached step {step}"
            )
