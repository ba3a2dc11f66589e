"""The question box: a question waits for its answer, bad answers change nothing."""

from __future__ import annotations

import threading

import pytest

from cip_bt.web.questions import AnswerError, Option, QuestionBox, Stopped

CHOICES = [Option("extend", "extend"), Option("abort", "abort")]


def _ask_in_thread(box: QuestionBox, results: list) -> threading.Thread:
    def run() -> None:
        try:
            results.append(box.ask("anomaly", "new action, or refine?", CHOICES,
                                   context={"action": "s1"}))
        except Stopped as exc:
            results.append(exc)

    thread = threading.Thread(target=run)
    thread.start()
    return thread


def _pending(box: QuestionBox):
    for _ in range(1000):
        pending = box.pending()
        if pending:
            return pending
        threading.Event().wait(0.005)
    raise AssertionError("the question never became pending")


def test_a_question_waits_until_it_is_answered_by_its_id():
    box = QuestionBox()
    results: list = []
    thread = _ask_in_thread(box, results)
    (question,) = _pending(box)
    assert question.kind == "anomaly" and question.choice_ids() == ["extend", "abort"]
    assert question.context == {"action": "s1"} and results == []
    box.answer(question.id, "extend")
    thread.join(5)
    assert results == ["extend"] and box.pending() == []


@pytest.mark.parametrize(
    ("question", "choice", "status"),
    [("q-none", "extend", 404), (None, "fly", 422)],
)
def test_a_wrong_answer_is_refused_and_the_question_stays_pending(question, choice, status):
    box = QuestionBox()
    results: list = []
    thread = _ask_in_thread(box, results)
    (asked,) = _pending(box)
    with pytest.raises(AnswerError) as refused:
        box.answer(question or asked.id, choice)
    assert refused.value.status == status
    assert [q.id for q in box.pending()] == [asked.id] and results == []
    box.answer(asked.id, "abort")
    thread.join(5)
    assert results == ["abort"]


def test_an_answer_when_nothing_is_pending_is_a_conflict():
    with pytest.raises(AnswerError) as refused:
        QuestionBox().answer("q1", "extend")
    assert refused.value.status == 409


def test_stopping_withdraws_a_pending_question():
    box = QuestionBox()
    results: list = []
    thread = _ask_in_thread(box, results)
    _pending(box)
    box.stop()
    thread.join(5)
    assert isinstance(results[0], Stopped) and box.pending() == []
    with pytest.raises(Stopped):
        box.ask("next", "again?", CHOICES)


def test_a_question_needs_distinct_choices_and_a_known_kind():
    box = QuestionBox()
    with pytest.raises(ValueError, match="kind"):
        box.ask("riddle", "?", CHOICES)
    with pytest.raises(ValueError, match="distinct"):
        box.ask("next", "?", [Option("a", "a"), Option("a", "b")])


def test_posted_questions_wait_together_and_the_first_answered_is_returned():
    box = QuestionBox()
    kept = box.post("inbox", "kept q3", CHOICES, question_id="inbox-q3")
    live = box.post("next", "quit?", [Option("quit", "quit")])
    assert [q.id for q in box.pending()] == ["inbox-q3", live.id] and kept.kind == "inbox"
    with pytest.raises(ValueError, match="'inbox-q3' is pending already"):
        box.post("inbox", "again", CHOICES, question_id="inbox-q3")
    results: list = []
    thread = threading.Thread(target=lambda: results.append(box.wait_any(["inbox-q3", live.id])))
    thread.start()
    box.answer("inbox-q3", "abort")
    thread.join(5)
    assert results == [("inbox-q3", "abort")]
    assert [q.id for q in box.pending()] == [live.id]  # the other stays up until withdrawn
    box.withdraw(live.id)
    assert box.pending() == []


def test_a_stop_withdraws_every_posted_question_it_waited_for():
    box = QuestionBox()
    first = box.post("inbox", "kept", CHOICES, question_id="inbox-q1")
    results: list = []

    def wait() -> None:
        try:
            box.wait_any([first.id])
        except Stopped as exc:
            results.append(exc)

    thread = threading.Thread(target=wait)
    thread.start()
    box.stop()
    thread.join(5)
    assert isinstance(results[0], Stopped) and box.pending() == []
