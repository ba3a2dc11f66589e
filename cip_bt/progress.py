"""Progress lines with elapsed time and an estimate of the time left.

:func:`format_progress` formats one counter, ``[ 12/126] 00:03:10 elapsed, ETA 00:29:00``
(the ETA is the time still to go at the average pace so far). :class:`ProgressLines`
wraps a callback that prints a runner's lines: a line that starts with such a counter
(``[ 12/126] ...``, as the study's runner prints one per finished job) gets the times
after the counter; other lines get the elapsed time.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable

from cip_bt.validation import check_scalar

_COUNTER = re.compile(r"^\[\s*(\d+)\s*/\s*(\d+)\s*\]\s?")


def format_duration(seconds: float) -> str:
    """``HH:MM:SS`` of a non-negative duration (hours grow past 99); ``--:--:--`` if unknown."""
    if not math.isfinite(seconds) or seconds < 0:
        return "--:--:--"
    whole = int(round(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours:02d}:{minutes:02d}:{secs:02d}"


def eta(done: int, total: int, elapsed: float) -> float:
    """Seconds still to go at the average pace so far; NaN before anything is done.

    Raises:
        ValueError: counts out of order (``0 <= done <= total``) or negative ``elapsed``.
    """
    _check(done, total, elapsed)
    if done == 0:
        return math.nan
    return elapsed / done * (total - done)


def format_progress(done: int, total: int, elapsed: float) -> str:
    """``[ 12/126] 00:03:10 elapsed, ETA 00:29:00`` (ETA ``--:--:--`` while done is 0)."""
    _check(done, total, elapsed)
    width = len(str(total))
    return (
        f"[{done:{width}d}/{total}] {format_duration(elapsed)} elapsed, "
        f"ETA {format_duration(eta(done, total, elapsed))}"
    )


class ProgressLines:
    """Wraps a line printer, adding elapsed time and ETA to counted lines.

    Args:
        say: where the lines go (``print``).
        clock: seconds, monotonic; the clock starts when this object is made.
    """

    def __init__(
        self, say: Callable[[str], None], *, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.say = say
        self.clock = clock
        self.started = clock()

    def __call__(self, line: str) -> None:
        """Print ``line`` with the times."""
        elapsed = max(0.0, self.clock() - self.started)
        match = _COUNTER.match(line)
        if match is None:
            self.say(f"{format_duration(elapsed)} {line}")
            return
        done, total = int(match.group(1)), int(match.group(2))
        if done > total:
            self.say(f"{format_duration(elapsed)} {line}")
            return
        rest = line[match.end() :]
        self.say(f"{format_progress(done, total, elapsed)}  {rest}".rstrip())


def _check(done: int, total: int, elapsed: float) -> None:
    if not 0 <= done <= total:
        raise ValueError(f"expected 0 <= done <= total, got done={done}, total={total}")
    check_scalar(elapsed, "elapsed", float, min_val=0)
