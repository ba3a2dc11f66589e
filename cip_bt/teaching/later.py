"""Answering the inbox: the robot's kept questions, answered later as if live.

An answer to a kept question (:mod:`cip_bt.inbox`) is first checked against the graph
as it is now (:func:`~cip_bt.inbox.replay.replay`: the action and step still exist, the
monitor still fires on the recorded samples); a question that no longer stands is
refused with the reason, and nothing changes. Then the world is restored to the
question's snapshot (:func:`~cip_bt.sim.snapshot.restore_snapshot`: the part in the
hand, the robot held where it stopped), and the answer goes through the same edit as a
live one (:meth:`CipSession.apply <cip_bt.teaching.CipSession.apply>`):

* ``extend``: the teacher demonstrates from the restored moment; the scene is reset to
  the question's condition and seed, the robot brought back to t_alpha by the current
  graph, and the new action and decision state go in (Eq. 5), or a new branch;
* ``refine_auto``: the robot finishes the action from the restored moment, unmonitored;
  the action is refined with that completion. No policy records a completion: a policy
  never resumes the anomalous action, so its samples after the anomaly (kept with the
  question) are never encoded;
* ``refine_user``: the teacher demonstrates the rest from the restored moment.

The question is closed with its answer, and so is every other member of its group
(:mod:`cip_bt.inbox.grouping`) that the edited graph now knows. :func:`clear_inbox`
answers a whole inbox with a teacher's choices, group by group, and checks each answered
situation by running it again; what a check asks goes into the inbox and is answered in
the next round.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from cip_bt.errors import InboxError
from cip_bt.inbox import Inbox, Question, QuestionKeeper, group_questions, replay
from cip_bt.teaching.teacher import Choice

if TYPE_CHECKING:
    from cip_bt.teaching.cip import CipSession

ANSWERS = (Choice.EXTEND, Choice.REFINE_USER, Choice.REFINE_AUTO)
"""The answers a kept question takes (``abort`` is for a live session)."""


@dataclass(frozen=True)
class Answered:
    """What one answer did.

    Attributes:
        question: the question answered.
        choice: the answer.
        revision: the graph's revision after the edit.
        closed: the other questions of its group the answer closed.
        open: the other questions of its group that still stand.
    """

    question: str
    choice: str
    revision: int
    closed: tuple[str, ...] = ()
    open: tuple[str, ...] = ()

    def describe(self) -> str:
        """One line for a person."""
        also = f"; also closes {', '.join(self.closed)}" if self.closed else ""
        left = f"; {', '.join(self.open)} still open" if self.open else ""
        return f"{self.question}: {self.choice} -> graph revision {self.revision}{also}{left}"


def answer_question(
    session: CipSession,
    inbox: Inbox,
    question_id: str,
    choice: Choice | str,
    *,
    group: Sequence[str] = (),
) -> Answered:
    """Answer the kept question ``question_id`` with ``choice`` (see the module).

    Args:
        session: the teaching session whose graph the answer edits (its world restores
            the snapshot, its teacher demonstrates).
        inbox: the inbox the question is in.
        question_id: the question.
        choice: ``extend``, ``refine_user`` or ``refine_auto``.
        group: other open questions about the same situation, closed with it if the
            edited graph knows them.

    Raises:
        InboxError: an unknown or closed question, an answer it does not take, or a
            question that no longer stands against the current graph; nothing changed.
    """
    question = _open(inbox, question_id)
    choice = _choice(choice, question_id)
    graph = session.graph
    if graph is None:
        raise InboxError("the session has no graph: resume it with the saved one first")
    anomaly = (found := replay(graph, question)).anomaly()
    target = graph.nodes[graph.action(anomaly.action).target]
    if choice == Choice.REFINE_USER and target.kind != "end":
        raise InboxError(
            f"{question_id}: refine_user needs an action that ends the task; "
            f"{anomaly.action} leads to {target.id}: answer refine_auto or extend"
        )
    restore(session, question)
    session.log.add(
        "choice", f"  the user answers {question_id} later: {choice.value}",
        choice=choice.value, question=question_id,
    )
    session.apply(choice, anomaly, start=found.passes)
    inbox.replace(question.closed(
        "answered", choice=choice.value, revision=graph.revision, asked_at=question.revision
    ))
    closed, still = close_covered(session, inbox, [g for g in group if g != question_id],
                                  by=question_id)
    return Answered(question_id, choice.value, graph.revision, tuple(closed), tuple(still))


def close_covered(
    session: CipSession, inbox: Inbox, ids: Sequence[str], *, by: str
) -> tuple[list[str], list[str]]:
    """Close each open question of ``ids`` the session's graph now knows (answered by
    ``by``); returns the ids closed and those still open."""
    assert session.graph is not None
    closed, still = [], []
    for question_id in ids:
        question = inbox.get(question_id)
        if not question.is_open:
            continue
        if replay(session.graph, question).still_unknown:
            still.append(question_id)
            continue
        inbox.replace(question.closed(
            "answered", by=by, revision=session.graph.revision, asked_at=question.revision
        ))
        closed.append(question_id)
    return closed, still


def dismiss(inbox: Inbox, question_id: str, *, reason: str) -> Question:
    """Close a question unanswered, saying why; returns it closed.

    Raises:
        InboxError: an unknown or closed question.
    """
    question = _open(inbox, question_id).closed("dismissed", reason=reason)
    inbox.replace(question)
    return question


def restore(session: CipSession, question: Question) -> None:
    """Put the session's world back to the question's moment.

    Raises:
        InboxError: the question has no snapshot (asked without a simulation), or its
            snapshot does not fit the world.
    """
    from cip_bt.sim.snapshot import restore_snapshot

    if question.snapshot is None:
        raise InboxError(
            f"{question.id} has no snapshot of the world to restore: answer it where the "
            "robot can be brought to the situation"
        )
    try:
        restore_snapshot(session.world, question.snapshot)
    except ValueError as exc:
        raise InboxError(f"{question.id}: {exc}") from None


@dataclass
class Clearing:
    """What clearing an inbox took.

    Attributes:
        answers: every answer given, in order.
        dismissed: the questions closed unanswered (no longer standing).
        checks: the runs that checked an answered situation again.
        asked: the questions the checks asked (answered in a later round).
        rounds: rounds of answering and checking.
        demonstrations: demonstrations the teacher gave.
        ticks: simulated ticks it all took (50 per second).
    """

    answers: list[Answered] = field(default_factory=list)
    dismissed: list[str] = field(default_factory=list)
    checks: int = 0
    asked: list[str] = field(default_factory=list)
    rounds: int = 0
    demonstrations: int = 0
    ticks: int = 0

    def to_dict(self) -> dict[str, Any]:
        """Plain values."""
        return {
            "answers": [a.describe() for a in self.answers], "dismissed": self.dismissed,
            "checks": self.checks, "asked": self.asked, "rounds": self.rounds,
            "demonstrations": self.demonstrations, "ticks": self.ticks,
        }


def clear_inbox(session: CipSession, inbox: Inbox, *, max_rounds: int = 4) -> Clearing:
    """Answer every open question with the session's teacher, group by group, and check
    each answered situation by running it again (see the module).

    The teacher chooses as it would live (:meth:`Teacher.choose
    <cip_bt.teaching.Teacher.choose>`), with the world restored to the group's first
    question; a question no longer standing is dismissed with the reason.
    """
    assert session.graph is not None
    world = session.world
    started, demos = world.steps, session.log.count("demonstration")
    clearing = Clearing()
    for _ in range(max_rounds):
        if not inbox.open():
            break
        clearing.rounds += 1
        answered = _answer_round(session, inbox, clearing)
        for question in answered:  # every situation an answer closed, its group's too
            asked = check(session, inbox, question)
            clearing.checks += 1
            if asked is not None:
                clearing.asked.append(asked.id)
    clearing.demonstrations = session.log.count("demonstration") - demos
    clearing.ticks = world.steps - started
    return clearing


def _answer_round(session: CipSession, inbox: Inbox, clearing: Clearing) -> list[Question]:
    assert session.graph is not None
    grouping = group_questions(session.graph, inbox.open())
    for refused in grouping.refused:
        dismiss(inbox, refused.question.id, reason=refused.refusal() or "")
        clearing.dismissed.append(refused.question.id)
    answered = []
    for group in grouping.groups:
        leader = inbox.get(group.leader.question.id)
        if not leader.is_open:
            continue
        found = replay(session.graph, leader)
        if not found.still_unknown:
            dismiss(inbox, leader.id, reason=found.refusal() or "")
            clearing.dismissed.append(leader.id)
            continue
        restore(session, leader)
        choice = session.teacher.choose(found.anomaly(), world=session.world,
                                        graph=session.graph)
        if choice not in ANSWERS:
            continue
        done = answer_question(session, inbox, leader.id, choice, group=group.ids)
        clearing.answers.append(done)
        answered += [inbox.get(i) for i in (leader.id, *done.closed)]
    return answered


def check(session: CipSession, inbox: Inbox, question: Question) -> Question | None:
    """Run the situation of ``question`` again (its condition and seed, from the start)
    with the session's graph; a new anomaly becomes a new question, returned."""
    from cip_bt.sim.snapshot import take_snapshot

    assert question.snapshot is not None and session.tree is not None
    world = session.world
    keeper = QuestionKeeper(inbox, session.tree, snapshot=lambda: take_snapshot(world))
    keeper.begin()
    snapshot = question.snapshot
    session.run(snapshot["condition"], seed=int(snapshot["seed"]), learn=False,
                watch=keeper.after_tick)
    return keeper.finish(**{**question.context, "check_of": question.id})


def _open(inbox: Inbox, question_id: str) -> Question:
    question = inbox.get(question_id)
    if not question.is_open:
        how = ", ".join(f"{k} {v}" for k, v in (question.answer or {}).items())
        raise InboxError(f"{question_id} is {question.status} already ({how})")
    return question


def _choice(choice: Choice | str, question_id: str) -> Choice:
    try:
        chosen = Choice(choice)
    except ValueError:
        chosen = None
    if chosen not in ANSWERS:
        raise InboxError(
            f"{question_id}: {choice!r} is not an answer; answers: "
            f"{', '.join(c.value for c in ANSWERS)}"
        )
    assert chosen is not None
    return chosen
