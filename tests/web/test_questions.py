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
