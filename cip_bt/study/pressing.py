"""UIP's protocol: a simulated user who watches, presses the button, checks, retries.

The user demonstrates the nominal condition once. Then they run programming executions
in rounds (:func:`~cip_bt.study.programming.checking_rounds`), none of them monitored:

* the first execution of the other condition is watched with the finger on the button:
  the user presses at their cue plus a reaction time
  (:class:`~cip_bt.study.perception.ButtonPress`), the robot stops, the decision state
  goes in at the running action's step, and the user demonstrates the new action from
  there (:meth:`~cip_bt.teaching.uip.UipSession.press`);
* every other execution is a check: the user watches whether the condition is visibly
  done (the scene's goal);
* after a failed check the next execution of that condition is again watched with the
  finger on the button, now at the next later cue
  (:func:`~cip_bt.study.perception.later_cue`): a user whose program failed judges that
  they pressed too early. The press may then fall into a branch after an existing
  decision state, which it splits in turn. An execution that ends before the user's cue
  (plus reaction) comes passes without a press and counts against the budget; the user
  keeps the cue.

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
from cip_bt.study.budget import checking_rounds, graph_session_options, rounds_for
from cip_bt.study.perception import REACTION_TIME, ButtonPress, later_cue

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
        self.cue = user.profile.cue
        self.records: list[dict[str, Any]] = []

    def press(self, condition: str) -> dict[str, Any]:
        """One execution of ``condition`` with the finger on the button."""
        session = self.session
        seed = session.next_seed()
        sensed = session.sense(condition, seed=seed)
        rng = self.user.press_rng(session.world.scene, len(self.records))
        reaction = REACTION_TIME.draw(rng)
        imposed = None
        if self.config.press_offset is not None and sensed is not None:
            imposed = max(1, sensed.tick + int(round(self.config.press_offset * CONTROL_RATE_HZ)))
        watcher = ButtonPress(cue=self.cue, reaction_s=reaction, at_tick=imposed)
        made = session.press(condition, watcher, seed=seed)
        record = {"condition": condition, **watcher.record(), "pressed": made is not None}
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
        execution = session.check(condition)
        clean = bool(execution.success and execution.fault is None)
        if not clean:
            to_press.add(condition)
            presser.cue = later_cue(presser.cue)
        return {"kind": "check", "clean": clean, "success": bool(execution.success)}

    if config.protocol == "paper":
        result.rounds = checking_rounds(
            run, conditions[1:2], rounds=1, clean_rounds=1, executions=1
        )
        result.rounds["stopped"] = "one press"
    else:
        result.rounds = checking_rounds(
            run,
            [*conditions[1:], conditions[0]],
            rounds=rounds_for(user, config, conditions),
            clean_rounds=config.budget.clean_rounds,
            executions=config.budget.executions,
        )
    result.programming_runs = result.rounds["executions"]
    result.interactions = sum(r["pressed"] for r in presser.records)
    result.details = {"presses": presser.records}
    return session
