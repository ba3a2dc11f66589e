"""``Inbox``: the questions of one task graph that wait for an answer, and those closed.

An inbox belongs to a graph (its name) and lives in the graph's folder
(:mod:`cip_bt.inbox.files`). Questions get ids ``q1``, ``q2``, ... in the order they
are asked, never reused; closing one (answered, dismissed) keeps it, with how it was
closed, so the inbox is also the record of what was asked and answered.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from cip_bt.errors import InboxError
from cip_bt.inbox.question import Question, question_of

MAX_QUESTIONS = 500
"""The most questions an inbox holds (a file with more is refused)."""


class Inbox:
    """The questions of the graph ``graph`` (see the module).

    Args:
        graph: the name of the task graph the questions are about.
        questions: the questions, in the order they were asked.
        next_id: the number the next question's id gets; one past the largest by default.
    """

    def __init__(
        self, graph: str, questions: list[Question] | None = None, *, next_id: int | None = None
    ) -> None:
        self.graph = graph
        self._questions: dict[str, Question] = {}
        for question in questions or []:
            if question.id in self._questions:
                raise InboxError(f"two questions with id {question.id!r}")
            self._questions[question.id] = question
        largest = max((_number(q.id) for q in self._questions.values()), default=0)
        self.next_id = largest + 1 if next_id is None else int(next_id)
        if self.next_id <= largest:
            raise InboxError(f"next_id {self.next_id} is not past the largest id q{largest}")

    def __len__(self) -> int:
        return len(self._questions)

    def __iter__(self) -> Iterator[Question]:
        return iter(list(self._questions.values()))

    def open(self) -> list[Question]:
        """The questions that wait for an answer, oldest first."""
        return [q for q in self._questions.values() if q.is_open]

    def get(self, question_id: str) -> Question:
        """The question ``question_id``.

        Raises:
            InboxError: no such question (the message names the open ones).
        """
        try:
            return self._questions[question_id]
        except KeyError:
            open_ids = ", ".join(q.id for q in self.open()) or "none"
            raise InboxError(
                f"no question {question_id!r} in the inbox of {self.graph!r}; open: {open_ids}"
            ) from None

    def ask(self, anomaly: Any, **details: Any) -> Question:
        """Keep a new question of ``anomaly`` (the keywords of
        :func:`~cip_bt.inbox.question.question_of`, without ``id``); returns it.

        Raises:
            InboxError: the inbox is full (:data:`MAX_QUESTIONS`).
        """
        if len(self._questions) >= MAX_QUESTIONS:
            raise InboxError(
                f"the inbox of {self.graph!r} is full ({MAX_QUESTIONS} questions): answer "
                "or dismiss some first"
            )
        question = question_of(anomaly, id=f"q{self.next_id}", **details)
        self.next_id += 1
        self._questions[question.id] = question
        return question

    def replace(self, question: Question) -> None:
        """Put a changed question (closed, say) in place of the one with its id."""
        self.get(question.id)
        self._questions[question.id] = question

    def counts(self) -> dict[str, int]:
        """How many questions are open, answered and dismissed."""
        out = {"open": 0, "answered": 0, "dismissed": 0}
        for question in self._questions.values():
            out[question.status] += 1
        return out


def _number(question_id: str) -> int:
    digits = question_id[1:]
    if not question_id.startswith("q") or not digits.isdigit():
        raise InboxError(f"question ids are q1, q2, ...; got {question_id!r}")
    return int(digits)
