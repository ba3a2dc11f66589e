"""The inbox on the page: its questions beside the live ones, one per situation, with
the answers each takes; answered on the page, the folder is saved after each."""

from __future__ import annotations

import sys
import threading
from pathlib import Path
from types import SimpleNamespace

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "inbox"))
from helpers import ask, pushed  # noqa: E402

pytest.importorskip("aiohttp")

from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.inbox import Inbox, load_inbox, save_inbox  # noqa: E402
from cip_bt.teaching import CipSession, ScriptedTeacher  # noqa: E402
from cip_bt.testing import FakeRobot, grasp_robot  # noqa: E402
from cip_bt.web.inbox import inbox_dialog, inbox_questions  # noqa: E402
from cip_bt.web.questions import QuestionBox  # noqa: E402


def _session(graph, s1_model):
    world = SimpleNamespace(robot=FakeRobot(initial=s1_model.mean[0]), scene="grasp")
    session = CipSession(world, ScriptedTeacher(), task_name="grasp")  # type: ignore[arg-type]
    session.resume(graph)
    return session


@pytest.fixture()
def kept(tmp_path, extended_graph, s1_model):
    inbox = Inbox("grasp")
    ask(inbox, extended_graph, pushed(s1_model))                      # s1A: not the end
    ask(inbox, extended_graph, pushed(s1_model, -30.5, start=52))     # the same situation
    original = TaskGraph.from_action(s1_model, task_name="grasp")
    ask(inbox, original, grasp_robot(s1_model, "small"))              # known since
    extended_graph.save(tmp_path)
    save_inbox(inbox, tmp_path)
    return tmp_path, extended_graph, inbox


def test_one_question_per_situation_with_the_answers_it_takes(kept, s1_model):
    _, graph, inbox = kept
    questions = inbox_questions(_session(graph, s1_model), inbox)
    assert list(questions) == ["inbox-q1"]
    group, answers = questions["inbox-q1"]
    assert group.ids == ["q1", "q2"]
    assert [a.id for a in answers] == ["extend", "refine_auto", "dismiss"]  # s1A goes on
    assert inbox.get("q3").status == "dismissed"  # no longer standing, and it says why
    assert "no longer unknown" in inbox.get("q3").answer["reason"]


def test_answered_on_the_page_the_folder_is_saved(kept, s1_model):
    folder, graph, inbox = kept
    box = QuestionBox()
    said: list[str] = []
    bridge = SimpleNamespace(questions=box, phase=lambda text: None,
                             say=lambda text, **_: said.append(text))

    def page() -> None:  # a person on the page: dismisses the situation, then quits
        # q2 leads its situation once q1 is dismissed: the page has been put up again
        for seen, wanted, choice in (("inbox-q1", "inbox-q1", "dismiss"),
                                     ("inbox-q2", "inbox-next", "quit")):
            for _ in range(2000):
                ids = [q.id for q in box.pending()]
                if seen in ids and wanted in ids:
                    box.answer(wanted, choice)
                    break
                threading.Event().wait(0.005)
            else:
                box.stop()  # never put up: the dialog raises Stopped, the test fails

    thread = threading.Thread(target=page)
    thread.start()
    inbox_dialog(_session(graph, s1_model), bridge, inbox, folder)
    thread.join(5)
    assert box.pending() == []
    saved = load_inbox(folder, graph="grasp")
    assert saved.get("q1").status == "dismissed" and saved.get("q2").is_open
