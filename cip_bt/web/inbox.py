"""Answering the inbox in the browser: its questions on the page with the live ones.

``cip-bt inbox answer GRAPH --web`` serves a CIP session resumed on a saved graph. The
inbox's open questions go into the session's
:class:`~cip_bt.web.questions.QuestionBox` beside its own, one per situation (the
group's oldest, :mod:`cip_bt.inbox.grouping`): kind ``inbox``, id ``inbox-<question>``,
with the question's figures in the context and the answers it takes (extend,
refine_user where the action ends the task, refine_auto, dismiss). Whichever is
answered first is done as :func:`~cip_bt.teaching.later.answer_question` does it (the
world restored from the snapshot, the demonstration asked on the page as a live
question), the graph and the inbox are saved, and the inbox's questions go up again as
they stand now. A ``next`` question beside them saves and quits.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from cip_bt.errors import InboxError
from cip_bt.records import plain
from cip_bt.teaching import Choice
from cip_bt.web.bridge import WebBridge, WebOptions
from cip_bt.web.dialog import served
from cip_bt.web.questions import Option
from cip_bt.web.teacher import ANOMALY_CHOICES, WebTeacher

if TYPE_CHECKING:
    from cip_bt.inbox import Group, Inbox
    from cip_bt.teaching import CipSession

DISMISS = Option("dismiss", "dismiss: not worth an answer", "")
QUIT = Option("quit", "save and quit", "")


def inbox_questions(session: CipSession, inbox: Inbox) -> dict[str, tuple[Group, list[Option]]]:
    """The inbox's open situations as the page's questions: by box id, the group and its
    answers. Questions that no longer stand are dismissed, saying why."""
    from cip_bt.inbox import group_questions
    from cip_bt.teaching.later import dismiss

    assert session.graph is not None
    graph = session.graph
    grouping = group_questions(graph, inbox.open())
    for refused in grouping.refused:
        dismiss(inbox, refused.question.id, reason=refused.refusal() or "")
    out = {}
    for group in grouping.groups:
        anomaly = group.leader.anomaly()
        ends = graph.nodes[graph.action(anomaly.action).target].kind == "end"
        answers = [c for c in ANOMALY_CHOICES
                   if c.id != Choice.ABORT.value and (ends or c.id != Choice.REFINE_USER.value)]
        out[f"inbox-{group.ids[0]}"] = (group, [*answers, DISMISS])
    return out


def _post(bridge: WebBridge, session: CipSession, inbox: Inbox) -> dict[str, Any]:
    """Put the inbox's situations and the ``next`` question up; returns them by id."""
    posted: dict[str, Any] = {}
    for box_id, (group, answers) in inbox_questions(session, inbox).items():
        question = inbox.get(group.ids[0])
        anomaly = group.leader.anomaly()
        text = (f"Asked at {question.asked:.1f} s while nobody was there "
                f"({question.policy}): {anomaly.modality} anomaly in {anomaly.action} at "
                f"step {anomaly.t_anomaly}; {len(group.ids)} question(s) of this situation.")
        bridge.questions.post("inbox", text, answers, question_id=box_id, context=plain({
            "anomaly": anomaly.to_dict(), "question": question.fields(),
            "group": group.ids,
        }))
        posted[box_id] = group
    bridge.questions.post("next", f"{len(posted)} situation(s) in the inbox. Answer one, or "
                          "save and quit?", [QUIT], question_id="inbox-next")
    return posted


def inbox_dialog(session: CipSession, bridge: WebBridge, inbox: Inbox, folder: Path) -> None:
    """Answer the inbox's questions as the page says until quit; saves after each."""
    from cip_bt.inbox import save_inbox
    from cip_bt.teaching.later import answer_question, dismiss

    assert session.graph is not None
    while True:
        bridge.phase("waiting for an answer")
        posted = _post(bridge, session, inbox)
        chosen, choice = bridge.questions.wait_any([*posted, "inbox-next"])
        bridge.questions.withdraw(*[i for i in (*posted, "inbox-next") if i != chosen])
        if chosen == "inbox-next":
            return
        group = posted[chosen]
        try:
            if choice == DISMISS.id:
                dismiss(inbox, group.ids[0], reason="dismissed on the page")
            else:
                bridge.phase(f"answering {group.ids[0]}: {choice}")
                done = answer_question(session, inbox, group.ids[0], choice, group=group.ids)
                bridge.say(done.describe(), kind="edit")
        except InboxError as exc:
            bridge.say(f"refused: {exc}")
        session.graph.save(folder)  # the graph first: the inbox never runs ahead of it
        save_inbox(inbox, folder)


def answer_in_browser(
    *, folder: Path, scene: str, seed: int, options: WebOptions, robot: str | None = None,
) -> tuple[CipSession, str | None]:
    """``cip-bt inbox answer GRAPH --web``: the inbox of a saved graph answered on the
    page; returns the session and what ended it early, or None after quit."""
    from cip_bt.graph import TaskGraph
    from cip_bt.inbox import load_inbox
    from cip_bt.sim import make_world
    from cip_bt.teaching import CipSession

    graph = TaskGraph.load(folder)
    inbox = load_inbox(folder, graph=graph.name)
    with make_world(scene, seed=seed, robot=robot) as world:
        holder: list[CipSession] = []
        bridge = WebBridge(world, mode="teach", title=f"the inbox of {graph.name}",
                           options=options, tree=lambda: holder[0].tree if holder else None)
        teacher = WebTeacher(questions=bridge.questions, teleop=bridge.teleop, seed=seed,
                             before_asking=bridge.watch.publish)
        session = CipSession(bridge.world, teacher, seed=seed, task_name=graph.name)
        session.resume(graph)
        holder.append(session)
        bridge.follow_log(session.log, echo=print)
        ended = served(bridge, lambda: inbox_dialog(session, bridge, inbox, folder))
    return session, ended
