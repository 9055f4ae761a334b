"""Progress reporting for the long parts of the analysis: a callback the caller passes in.

The numerics never draw anything: they call ``progress(part, done, total, what)`` once with
``done == 0`` when a part starts and once after each unit of work, where part is the part's
name ("step responses", "ISO 8608 roads", ...), done and total count its units and what
names the unit just finished. ``None`` reports nothing. The command line turns the calls
into progress bars (qc_mujoco.fileio.progress.Progress).
"""

from __future__ import annotations

from collections.abc import Callable

ProgressCallback = Callable[[str, int, int, str], None]


class Tally:
    """Counts one part's units and reports each to a ProgressCallback (or to nothing)."""

    def __init__(self, progress: ProgressCallback | None, part: str, total: int):
        self.progress, self.part, self.total, self.done = progress, part, int(total), 0
        if progress is not None:
            progress(part, 0, self.total, "")

    def step(self, what: str = "") -> None:
        """One unit done, called ``what``."""
        self.done += 1
        if self.progress is not None:
            self.progress(self.part, self.done, self.total, what)
