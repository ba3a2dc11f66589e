"""Answering a kept question: what is refused before anything changes (an unknown or
closed question, an answer it does not take, refine_user where the action does not end
the task, a question that no longer stands), and what an answer closes with it."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "inbox"))
from helpers import ask, pushed  # noqa: E402

from cip_bt.errors import InboxError  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.inbox import Inbox  # noqa: E402
from cip_bt.teaching import CipSession, ScriptedTeacher  # noqa: E402
from cip_bt.teaching.later import answer_question, close_covered, dismiss  # noqa: E402
from cip_bt.testing import FakeRobot, grasp_robot  # noqa: E402


def _session(graph, s1_model) -> CipSession:
    world = SimpleNamespace(robot=FakeRobot(initial=s1_model.mean[0]), scene="grasp")
    session = CipSession(world, ScriptedTeacher(), task_name="grasp")  # type: ignore[arg-type]
    session.resume(graph)
    return session


@pytest.fixture()
def asked(s1_model):
    graph = TaskGraph.from_action(s1_model, task_name="grasp")
    inbox = Inbox("grasp")
    ask(inbox, graph, pushed(s1_model))
    ask(inbox, graph, grasp_robot(s1_model, "small"))
    return graph, inbox


@pytest.mark.parametrize(
    "question, choice, message",
    [
        ("q7", "extend", "no question 'q7'"),
        ("q1", "abort", "'abort' is not an answer; answers: extend, refine_user, refine_auto"),
        ("q1", "retry", "'retry' is not an answer"),
    ],
)
def test_what_cannot_be_taken_is_refused_unchanged(asked, s1_model, question, choice, message):
    graph, inbox = asked
    session = _session(graph, s1_model)
    with pytest.raises(InboxError, match=message):
        answer_question(session, inbox, question, choice)
    assert graph.revision == 1 and inbox.counts()["open"] == 2


def test_refine_user_needs_an_action_that_ends_the_task(extended_graph, s1_model):
    inbox = Inbox("grasp")
    ask(inbox, extended_graph, pushed(s1_model))  # in s1A, which leads to ds1
    with pytest.raises(InboxError, match="refine_user needs an action that ends the task; s1A"):
        answer_question(_session(extended_graph, s1_model), inbox, "q1", "refine_user")
    assert inbox.get("q1").is_open and extended_graph.revision == 2


def test_a_question_the_graph_knows_since_is_refused_and_closed_when_covered(
    asked, s1_model, small_anomaly, s2_model
):
    graph, inbox = asked
    graph.extend("s1", small_anomaly, s2_model)  # an answer to another, like question
    session = _session(graph, s1_model)
    with pytest.raises(InboxError, match="q2 is no longer unknown: replayed on revision 2"):
        answer_question(session, inbox, "q2", "extend")
    closed, still = close_covered(session, inbox, ["q1", "q2"], by="q0")
    assert (closed, still) == (["q2"], ["q1"])
    assert inbox.get("q2").answer == {"by": "q0", "revision": 2, "asked_at": 1}
    dismiss(inbox, "q1", reason="a test")
    with pytest.raises(InboxError, match="q1 is dismissed already"):
        answer_question(session, inbox, "q1", "extend")
