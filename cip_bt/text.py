"""Text from files, shown safely: control characters as their escapes, never raw.

A name read from a file someone else wrote (a graph's ``name``, a dataset's observation
keys) could hold terminal escape sequences, a carriage return or a newline, and fake a
line of ``cip-bt``'s output when printed raw. :func:`printable` shows every character
that ``str.isprintable()`` refuses (control characters, format characters such as
bidirectional overrides, line and paragraph separators, surrogates) as its Python
escape (``\\x1b``, ``\\n``, ``\\u202e``); printable text, accented letters included,
is unchanged.

The task graph refuses such names at the door (:func:`cip_bt.graph.invariants.check_task_name`);
what is printed goes through here anyway, whatever it came from.
"""

from __future__ import annotations

__all__ = ["printable", "printable_lines"]


def printable(text: object) -> str:
    """``str(text)`` with every character that is not printable shown as its escape."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def printable_lines(text: object) -> str:
    """:func:`printable` of each line of ``text``, the lines kept apart by newlines."""
    return "\n".join(printable(line) for line in str(text).split("\n"))
