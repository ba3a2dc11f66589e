"""``WebTeacher``: a person answering the robot from the page (or a script, by the API).

It implements :class:`~cip_bt.teaching.Teacher` with questions in a
:class:`~cip_bt.web.questions.QuestionBox`: at an anomaly it asks "new action, or
refine?" (extend, refine by the user where the action ends the task, refine by the
robot, abort); after a new action whose end matches a state it asks whether to merge;
for a demonstration it asks how to give it: teleoperated from the page and recorded at
50 Hz (:mod:`~cip_bt.web.teleop`), or by the scripted demonstrator. Each question waits
until it is answered, whoever is connected; the robot stays held meanwhile.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cip_bt.graph import DEFAULT_RETRIES, MERGE_THRESHOLD
from cip_bt.records import AnomalyRecord
from cip_bt.teaching import Choice
from cip_bt.web.questions import Option, QuestionBox
from cip_bt.web.teleop import TeleopChannel, record_teleoperation
from cip_bt.web.watched import WatchedWorld

if TYPE_CHECKING:
    from cip_bt.graph import MergeMatch, TaskGraph
    from cip_bt.sim import World

ANOMALY_CHOICES = (
    Option(Choice.EXTEND.value, "extend: a new action", "e"),
    Option(Choice.REFINE_USER.value, "refine (user): I show the rest", "u"),
    Option(Choice.REFINE_AUTO.value, "refine (robot finishes)", "a"),
    Option(Choice.ABORT.value, "abort", "q"),
)
"""The answers at an anomaly (refine by the user only where the action ends the task)."""

RECORD = Option("record", "teleoperate and record", "enter")
SCRIPT = Option("script", "let the scripted demonstrator show it", "s")


class WebTeacher:
    """Demonstrations and answers from the page (see the module).

    Args:
        questions: where the questions go.
        teleop: the channel teleoperation commands come through.
        seed: seeds the scripted demonstrations.
        before_asking: called before each question (to publish the latest state).
    """

    def __init__(
        self,
        *,
        questions: QuestionBox,
        teleop: TeleopChannel,
        seed: int = 0,
        before_asking: Callable[[], object] | None = None,
    ) -> None:
        self.questions = questions
        self.teleop = teleop
        self.seed = int(seed)
        self.demonstrations = 0
        self.before_asking = before_asking

    def ask(self, kind: str, text: str, choices: Sequence[Option], **context: Any) -> str:
        """Ask a question of the box and wait for its answer."""
        if self.before_asking is not None:
            self.before_asking()
        return self.questions.ask(kind, text, choices, context=context)

    def demonstrate(self, world: World) -> np.ndarray:
        """A teleoperated recording, or the scripted demonstrator, as the person says."""
        from cip_bt.sim import demonstrate

        self.demonstrations += 1
        how = self.ask(
            "demonstration",
            "Demonstrate from where the robot is: teleoperate it (keys on the page) and "
            "record, or let the scripted demonstrator show it?",
            [RECORD, SCRIPT],
            scene=world.scene, condition=world.condition,
        )
        if how == SCRIPT.id:
            return demonstrate(world, seed=self.seed * 1000 + self.demonstrations)
        if isinstance(world, WatchedWorld):
            with world.paced(1.0):  # a person teleoperates in real time
                return record_teleoperation(world.as_world(), self.teleop)
        return record_teleoperation(world, self.teleop)

    def choose(self, anomaly: AnomalyRecord, *, world: World, graph: TaskGraph) -> Choice:
        """Ask "new action, or refine?"; refine by the user only where it can be done."""
        action = graph.action(anomaly.action)
        ends = graph.nodes[action.target].kind == "end"
        choices = [c for c in ANOMALY_CHOICES if ends or c.id != Choice.REFINE_USER.value]
        answer = self.ask(
            "anomaly",
            f"The robot stopped: {anomaly.modality} anomaly in {anomaly.action} at step "
            f"{anomaly.t_anomaly}. New action for this situation, or refine "
            f"{anomaly.action}?",
            choices,
            anomaly=anomaly.to_dict(), condition=world.condition,
        )
        return Choice(answer)

    def restore(self, world: World) -> None:
        """Set the scene back as it was at the start of the run (simulation resets it)."""
        world.reset(world.condition, world.seed)

    def merge(self, match: MergeMatch, *, world: World, graph: TaskGraph) -> bool:
        """Ask whether the new action should end at the state it matched."""
        made = (
            f"a loop back, tried at most {DEFAULT_RETRIES} times per run"
            if match.loop else "the rest of the task shared with it"
        )
        answer = self.ask(
            "merge",
            f"The new action {match.action} ends where {match.into} is at step "
            f"{match.step} (largest D/epsilon {match.distance:.2f}, at most "
            f"{MERGE_THRESHOLD:g}). Go on from there? Merging makes {made}.",
            [Option("yes", "yes, merge", "y"), Option("no", "no", "n")],
            match=match.to_dict(),
        )
        return answer == "yes"
