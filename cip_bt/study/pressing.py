"""UIP's protocol: a simulated user who watches, presses the button, checks, retries.

The user demonstrates the nominal condition once. Then they run programming executions
in rounds (:func:`~cip_bt.study.budget.checking_rounds`), none of them monitored:

* the first execution of the other condition is watched with the finger on the button:
  the user presses at the cue of their belief plus a reaction time
  (:class:`~cip_bt.study.perception.ButtonPress`), the robot stops, the decision state
  goes in at the running action's step, and the user demonstrates the new action from
  there (:meth:`~cip_bt.teaching.uip.UipSession.press`);
* every other execution is a check: the user watches whether the condition is visibly
  done (the scene's goal), and which cues come when;
* after a failed check the next execution of that condition is again watched with the
  finger on the button, now at the next cue after theirs in the check they watched
  (:func:`~cip_bt.study.perception.later_cue`): a user whose program failed judges that
  they pressed too early. The press may then fall into a branch after an existing
  decision state, which it splits in turn. An execution that ends before the user's cue
  (plus reaction) comes passes without a press and counts against the budget; the user
  keeps the cue.

What the user looks at is what tells the conditions apart
(:func:`~cip_bt.study.sight.differing`, from the starts of the nominal condition and
this one), from their own viewpoint (user parameters).

For every press, t_sense is measured on the very placement the user watched: a
monitored execution with the same seed, which nobody sees, gives the tick at which the
robot could first sense the condition (the t_thresh of its anomaly) and where the hand
was then. The press's offset to it is recorded, never used. With
``StudyConfig.press_offset`` the press is instead imposed at t_sense plus that offset
(the uip-press sweep).

``protocol="paper"``: the one press and nothing else (no check, no retry).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.study.budget import graph_session_options, once, user_rounds
from cip_bt.study.perception import (
    BELIEF_CUES,
    REACTION_TIME,
    ButtonPress,
    Watch,
    later_cue,
)
from cip_bt.study.sight import differing

if TYPE_CHECKING:
    from cip_bt.study.config import StudyConfig
    from cip_bt.study.results import ProgramResult
    from cip_bt.study.users import SimulatedUser


class _Presser:
    """The presses of one user on one task: which cue, which draw, what came of it."""

    def __init__(self, session: Any, user: SimulatedUser, config: StudyConfig) -> None:
        self.session = session
        self.user = user
        self.config = config
        profile = user.profile
        self.belief = profile.belief
        self.cue = BELIEF_CUES[profile.belief]
        self.eye = profile.viewpoint.eye
        self.records: list[dict[str, Any]] = []
        self._differing: dict[str, tuple[str, ...]] = {}

    def differing(self, condition: str, seed: int) -> tuple[str, ...]:
        """What tells ``condition`` from the nominal one, found once per condition."""
        if condition not in self._differing:
            world = self.session.world
            nominal = world.conditions[0]
            self._differing[condition] = differing(world, nominal, condition, seed=seed)
        return self._differing[condition]

    def watch(self, condition: str, seed: int) -> Watch:
        """A fresh watch of ``condition``: this user's eye on what differs there."""
        return Watch(eye=self.eye, differing=self.differing(condition, seed))

    def press(self, condition: str) -> dict[str, Any]:
        """One execution of ``condition`` with the finger on the button."""
        session = self.session
        seed = session.next_seed()
        watch = self.watch(condition, seed)
        sensed = session.sense(condition, seed=seed)
        rng = self.user.press_rng(session.world.scene, len(self.records))
        reaction = REACTION_TIME.draw(rng)
        imposed = None
        if self.config.press_offset is not None and sensed is not None:
            imposed = max(1, sensed.tick + int(round(self.config.press_offset * CONTROL_RATE_HZ)))
        watcher = ButtonPress(cue=self.cue, reaction_s=reaction, at_tick=imposed, watch=watch)
        made = session.press(condition, watcher, seed=seed)
        record = {
            "condition": condition,
            "belief": self.belief,
            "differing": list(watch.differing),
            **watcher.record(),
            "pressed": made is not None,
        }
        if sensed is not None:
            record.update(
                t_sense_tick=sensed.tick,
                t_sense_action=sensed.action,
                t_sense_modality=sensed.modality,
                t_sense_position=list(sensed.position),
            )
        if made is not None:
            record.update(
                tick=made.tick,
                action=made.action,
                step=made.step,
                decision=made.decision,
                modality=made.modality,
                differences=made.differences,
            )
            if sensed is not None:
                record["offset_s"] = (made.tick - sensed.tick) / CONTROL_RATE_HZ
                record["early"] = made.tick < sensed.tick
        self.records.append(record)
        return record

    def check(self, condition: str) -> dict[str, Any]:
        """One execution of ``condition`` watched without pressing; after a failure the
        next press waits for the next cue after this one."""
        seed = self.session.next_seed()
        watch = self.watch(condition, seed)
        execution = self.session.check(condition, seed=seed, watch=watch)
        clean = bool(execution.success and execution.fault is None)
        if not clean:
            self.cue = later_cue(self.cue, watch.detector.times)
        return {"kind": "check", "clean": clean, "success": bool(execution.success)}


def program_uip(world, teacher, user, result: ProgramResult, config: StudyConfig, conditions):
    """UIP's protocol (module docs); returns the session."""
    from cip_bt.teaching import UipSession

    session = UipSession(world, teacher, **graph_session_options(world, user, config))
    session.teach(conditions[0])
    presser = _Presser(session, user, config)
    to_press = set(conditions[1:])

    def run(condition: str) -> dict[str, Any]:
        if condition in to_press:
            record = presser.press(condition)
            if record["pressed"]:
                to_press.discard(condition)
            return {"kind": "press", "clean": False, "cue": record["cue"]}
        out = presser.check(condition)
        if not out["clean"]:
            to_press.add(condition)
        return out

    if config.protocol == "paper":
        result.rounds = once(run, conditions[1:2], stopped="one press")
    else:
        result.rounds = user_rounds(run, user, config, conditions)
    result.programming_runs = result.rounds["executions"]
    result.interactions = sum(r["pressed"] for r in presser.records)
    result.details = {"presses": presser.records}
    return session
