"""A one-line progress report on stderr for the long commands (a rendered walk, an evaluation).

On a terminal the line is rewritten in place (at most every ``min_interval_s``) and left
showing the final count; elsewhere (a log file, CI, a captured stream) one line is written
per quarter of the work, and the final count, so logs stay short. Never written to stdout,
which carries the tables and JSON.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

QUARTERS = (0.25, 0.5, 0.75, 1.0)


class Progress:
    """``label: done/total unit (percent, elapsed, about remaining)`` on ``stream``;
    ``initial`` units were done before (the count starts there, the time left is estimated
    from this process's own rate)."""

    def __init__(
        self,
        label: str,
        total: int,
        unit: str = "",
        stream: TextIO | None = None,
        min_interval_s: float = 0.2,
        initial: int = 0,
    ) -> None:
        if total < 0:
            raise ValueError(f"total must be >= 0, got {total}")
        if not 0 <= initial <= total:
            raise ValueError(f"initial must be in [0, total={total}], got {initial}")
        self.label = label
        self.total = total
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.min_interval_s = min_interval_s
        self.initial = initial  # done before this process started (a resumed run's steps)
        self.done = initial
        self._start = time.perf_counter()
        self._last_write = -float("inf")
        self._next_quarter = 0
        self._written: int | None = None
        isatty = getattr(self.stream, "isatty", None)
        self.interactive = bool(isatty and isatty())

    def text(self) -> str:
        """The current line (no newline)."""
        elapsed = time.perf_counter() - self._start
        unit = f" {self.unit}" if self.unit else ""
        line = f"{self.label}: {self.done}/{self.total}{unit}"
        if self.total:
            line += f" ({self.done / self.total:.0%}, {elapsed:.0f} s"
            if self.initial < self.done < self.total:  # at this process's own rate
                remaining = elapsed * (self.total - self.done) / (self.done - self.initial)
                line += f", ~{remaining:.0f} s left"
            line += ")"
        return line

    def update(self, done: int) -> None:
        """Record ``done`` units finished and write the line if it is time to."""
        self.done = min(max(done, 0), self.total)
        if self.interactive:
            now = time.perf_counter()
            if now - self._last_write >= self.min_interval_s or self.done == self.total:
                self._last_write = now
                self._write("\r" + self.text() + "\x1b[K")
            return
        fraction = self.done / self.total if self.total else 1.0
        wrote = False
        while self._next_quarter < len(QUARTERS) and fraction >= QUARTERS[self._next_quarter]:
            self._next_quarter += 1
            wrote = True
        if wrote:
            self._write(self.text() + "\n")

    def _write(self, text: str) -> None:
        self.stream.write(text)
        self.stream.flush()
        self._written = self.done

    def close(self) -> None:
        """Write the final count (work that stopped early, e.g. a fall, included) and end it."""
        if self.interactive:
            self._write("\r" + self.text() + "\x1b[K\n")
        elif self._written != self.done:
            self._write(self.text() + "\n")
