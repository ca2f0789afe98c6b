"""Progress as a line now and then, for logs: off a terminal a bar's every redraw would land in the
file, and no output at all cannot be told from a hung run.

``evaluate``, ``train``, ``tune`` and ``show`` print, when stderr is not a terminal, a line like
``evaluate dwa rocks-eval: 37/100 episodes, 0.8/s, ETA 79 s`` at most every :data:`EVERY` seconds
(and a last one with the total time, if they printed any).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

__all__ = ["EVERY", "Ticker", "duration", "on_terminal"]

#: Seconds between two progress lines.
EVERY = 30.0


def on_terminal() -> bool:
    """Whether stderr is a terminal (a progress bar's place) rather than a file or a pipe."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced by an object without it, or closed
        return False


def duration(seconds: float) -> str:
    """``seconds`` as a person reads a wait: 79 s, 12 min, 3.5 h."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


class Ticker:
    """Prints ``LABEL: done/total UNIT, RATE, ETA T[, note]`` at most every ``every`` seconds.

    Args:
        label: What is in progress, e.g. ``"evaluate dwa rocks-eval"``.
        total: How many units there are to do.
        unit: What is counted, plural: ``"episodes"``, ``"steps"``.
        start: Units done before this session (a resumed run): the rate counts those done since.
        every: Seconds between lines (default: :data:`EVERY`).
        clock: Seconds on a monotonic clock (a test's fake one).
        write: Where a line goes (default: stderr).
    """

    def __init__(self, label: str, total: int, unit: str, start: int = 0, every: float | None = None,
                 clock: Callable[[], float] = time.monotonic, write: Callable[[str], None] | None = None) -> None:
        self.label, self.total, self.unit, self.start = label, total, unit, start
        self.every = EVERY if every is None else every
        self.clock = clock
        self.write = write or _stderr
        self.t0 = self.last = clock()
        self.printed = 0
        self.finished = False

    def line(self, done: int, note: str = "") -> str:
        """The progress line for ``done`` units now."""
        elapsed = self.clock() - self.t0
        rate = (done - self.start) / elapsed if elapsed > 0 else 0.0
        text = f"{self.label}: {done}/{self.total} {self.unit}"
        if rate > 0:
            text += f", {rate:.0f}/s" if rate >= 10 else f", {rate:.2g}/s" if rate >= 0.1 else (
                f", {duration(1 / rate)} each")
        if done >= self.total:
            text += f", {duration(elapsed)}"
        else:
            text += f", ETA {duration((self.total - done) / rate)}" if rate > 0 else ", ETA ?"
        return f"{text}, {note}" if note else text

    def update(self, done: int, note: str = "", force: bool = False) -> bool:
        """Print the line if ``every`` seconds have passed since the last one, or ``force``; the end
        (``done`` reaching ``total``) gets a line too once one was printed. Whether a line was printed."""
        if self.finished:
            return False
        now = self.clock()
        end = done >= self.total
        if not (force or now - self.last >= self.every or (end and self.printed)):
            return False
        self.write(self.line(done, note))
        self.last = now
        self.printed += 1
        self.finished = end
        return True
