"""A progress bar for long work: an object the caller makes and passes in (never built
inside numerics), drawn on stderr."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """A one-line progress bar on stderr (only when stderr is a terminal, else a line every
    10%), with elapsed time and an estimate of the time left."""

    def __init__(self, total: int, label: str, *, stream=None, enabled: bool = True):
        self.total, self.label, self.done = max(int(total), 1), label, 0
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self._last_decile = -1

    def step(self, what: str = "", n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        if not self.enabled:
            return
        frac = self.done / self.total
        elapsed = time.perf_counter() - self.start
        left = elapsed / frac - elapsed if frac > 0 else float("nan")
        if self.tty:
            bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
            self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} {elapsed:5.0f} s, ~{left:4.0f} s left "
                              f"{what[:30]:<30}")
            if self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()
        elif int(10 * frac) > self._last_decile:
            self._last_decile = int(10 * frac)
            self.stream.write(f"{self.label}: {self.done}/{self.total} ({elapsed:.0f} s) {what}\n")
            self.stream.flush()
