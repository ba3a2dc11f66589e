"""The session log: every interaction of a teaching session, in order."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

KINDS = (
    "demonstration",
    "repetition",
    "encoding",
    "run",
    "anomaly",
    "choice",
    "refinement",
    "edit",
    "evaluation",
    "merge_offer",
    "merge_answer",
)
"""The kinds of log entries."""


@dataclass(frozen=True)
class LogEntry:
    """One interaction.

    Attributes:
        kind: one of :data:`KINDS`.
        text: one line for the transcript.
        data: the figures behind it, as plain values.
    """

    kind: str
    text: str
    data: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {"kind": self.kind, "text": self.text, **self.data}


class SessionLog:
    """An append-only list of :class:`LogEntry`, echoed as a transcript if asked.

    Args:
        echo: called with each entry's text as it is added (``print`` for a transcript).
    """

    def __init__(self, *, echo: Callable[[str], None] | None = None) -> None:
        self.entries: list[LogEntry] = []
        self.echo = echo

    def add(self, kind: str, text: str, *, quiet: bool = False, **data: Any) -> LogEntry:
        """Append an entry and echo its text (unless ``quiet``)."""
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        entry = LogEntry(kind, text, data)
        self.entries.append(entry)
        if self.echo is not None and not quiet:
            self.echo(text)
        return entry

    def of(self, kind: str) -> list[LogEntry]:
        """The entries of one kind."""
        return [e for e in self.entries if e.kind == kind]

    def count(self, kind: str) -> int:
        """How many entries of one kind there are."""
        return len(self.of(kind))

    def to_dicts(self) -> list[dict[str, Any]]:
        """Every entry as plain values."""
        return [e.to_dict() for e in self.entries]
