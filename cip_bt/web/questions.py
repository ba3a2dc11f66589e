"""The robot's questions and their answers, as explicit objects.

A teaching session asks (:meth:`QuestionBox.ask`) and waits; the page or a script
answers (:meth:`QuestionBox.answer`) by the question's id. A question stays pending
until it is answered or the box stops, whoever is connected: a browser that closes
mid-question leaves it pending (the robot held), and any client that connects later
sees it in :meth:`QuestionBox.pending`.

Every question has the same shape whatever it asks (:class:`Question`: id, kind, text,
choices, context), so questions kept to be answered later can go through the same
box: ``pending()`` already lists them all, and ``answer`` is keyed by id.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from cip_bt.errors import CipBtError
from cip_bt.web.errors import RequestError

KINDS = ("anomaly", "merge", "demonstration", "next")
"""What a question asks: what to do at an anomaly, whether to merge a new action,
how to demonstrate, and what the session does next."""


class Stopped(CipBtError, RuntimeError):
    """The web session is stopping (Ctrl-C, SIGTERM, or a client said quit)."""


class AnswerError(RequestError):
    """An answer that cannot be taken (404 unknown question, 409 not pending, 422 not
    one of the choices); nothing was changed."""


@dataclass(frozen=True)
class Option:
    """One answer a question offers.

    Attributes:
        id: what an answer sends (``extend``, ``run:wide-heavy``, ``yes``).
        label: the button's text.
        key: the keyboard shortcut the page offers, or ``""``.
    """

    id: str
    label: str
    key: str = ""

    def to_dict(self) -> dict[str, str]:
        """Plain values for JSON."""
        return {"id": self.id, "label": self.label, "key": self.key}


@dataclass(frozen=True)
class Question:
    """A question of the robot, pending until answered.

    Attributes:
        id: unique within the process (``q1``, ``q2``, ...).
        kind: one of :data:`KINDS`.
        text: the question for a person.
        choices: the answers it takes, in the order they are offered.
        context: what it is about, as plain values (the anomaly, the match, ...).
        asked: when it was asked (``time.time()``).
    """

    id: str
    kind: str
    text: str
    choices: tuple[Option, ...]
    context: dict[str, Any] = field(default_factory=dict)
    asked: float = 0.0

    def choice_ids(self) -> list[str]:
        """The ids of the choices."""
        return [c.id for c in self.choices]

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {
            "id": self.id,
            "kind": self.kind,
            "text": self.text,
            "choices": [c.to_dict() for c in self.choices],
            "context": self.context,
            "asked": self.asked,
        }


_ids = itertools.count(1)


class QuestionBox:
    """The questions pending in one web session, and the answers to them.

    Args:
        notify: called (from the thread that changed it) whenever a question is asked
            or answered; what it returns is ignored.
    """

    def __init__(self, *, notify: Callable[[], object] | None = None) -> None:
        self._lock = threading.Condition()
        self._pending: dict[str, Question] = {}
        self._answers: dict[str, str] = {}
        self._stopped = False
        self._notify = notify

    def ask(
        self,
        kind: str,
        text: str,
        choices: Sequence[Option],
        *,
        context: dict[str, Any] | None = None,
    ) -> str:
        """Ask, wait for the answer and return the chosen option's id.

        Raises:
            Stopped: the box stopped before an answer came (the question is withdrawn).
            ValueError: an unknown kind, no choices, or two choices with one id.
        """
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        ids = [c.id for c in choices]
        if not ids or len(set(ids)) != len(ids):
            raise ValueError(f"choices must be at least one, with distinct ids: {ids}")
        question = Question(
            id=f"q{next(_ids)}", kind=kind, text=text, choices=tuple(choices),
            context=dict(context or {}), asked=time.time(),
        )
        with self._lock:
            if self._stopped:
                raise Stopped("the session is stopping")
            self._pending[question.id] = question
        self._changed()
        try:
            with self._lock:
                while question.id not in self._answers and not self._stopped:
                    # a timeout keeps Ctrl-C responsive in the waiting thread
                    self._lock.wait(0.5)
                if question.id not in self._answers:
                    raise Stopped("the session is stopping")
                return self._answers.pop(question.id)
        finally:
            with self._lock:
                self._pending.pop(question.id, None)
            self._changed()

    def answer(self, question_id: str, choice: str) -> Question:
        """Answer a pending question; returns it.

        Raises:
            AnswerError: no such question (404), one already answered or none pending
                (409), or ``choice`` not among its choices (422). Nothing changes.
        """
        with self._lock:
            question = self._pending.get(question_id)
            if question is None:
                if not self._pending:
                    raise AnswerError(
                        f"no question is pending (asked for {question_id!r})", status=409
                    )
                raise AnswerError(
                    f"no pending question {question_id!r}; pending: "
                    f"{', '.join(self._pending)}",
                    status=404,
                )
            if question_id in self._answers:
                raise AnswerError(f"question {question_id} is already answered", status=409)
            if choice not in question.choice_ids():
                raise AnswerError(
                    f"{choice!r} is not an answer to {question_id}; choices: "
                    f"{', '.join(question.choice_ids())}",
                    status=422,
                )
            self._answers[question_id] = choice
            self._lock.notify_all()
        self._changed()
        return question

    def pending(self) -> list[Question]:
        """The questions waiting for an answer, oldest first."""
        with self._lock:
            return [q for q in self._pending.values() if q.id not in self._answers]

    def stop(self) -> None:
        """Withdraw every pending question: each ``ask`` raises :class:`Stopped`."""
        with self._lock:
            self._stopped = True
            self._lock.notify_all()
        self._changed()

    @property
    def stopped(self) -> bool:
        """Whether :meth:`stop` was called."""
        return self._stopped

    def _changed(self) -> None:
        if self._notify is not None:
            self._notify()
