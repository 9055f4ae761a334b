"""Writing reports: a folder with a Markdown file, PNG figures and a JSON file of every
figure's data, put in place only when complete; and a progress bar for long work.

Used by ``qc-mujoco validate`` and ``qc-mujoco paper``. Numerics stay out of here: callers
pass plain data and matplotlib figures.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from qc_mujoco.errors import QcError

# One look for every figure: ICE and EV always in these colours, engine and reference in
# these line styles.
VEHICLE_COLORS = {"ice": "#1f77b4", "ev": "#d62728"}
VEHICLE_LABELS = {"ice": "ICE", "ev": "EV (in-wheel motor)"}
ENGINE_STYLE = {"linestyle": "-", "linewidth": 1.6}
REFERENCE_STYLE = {"linestyle": "--", "linewidth": 1.2, "color": "k"}


def to_jsonable(value):
    """numpy arrays and scalars to lists and numbers, nan/inf to None, recursively."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Report:
    """A report folder assembled in a temporary folder beside ``out_dir`` and moved into
    place by :meth:`finish`; if the work fails first, ``out_dir`` is left as it was.

    Use as a context manager::

        with Report(out, "Validation") as rep:
            rep.text("Some **markdown**.")
            rep.figure("convergence", fig, data={...}, caption="...")
            rep.table(["a", "b"], [[1, 2]])
        # out/report.md, out/*.png, out/data.json now exist
    """

    def __init__(self, out_dir: str | os.PathLike, title: str):
        self.out_dir = check_out_dir(out_dir)
        parent = self.out_dir.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.out_dir.name}.", dir=parent))
        except OSError as exc:
            raise QcError(f"cannot write the report to {self.out_dir}: {exc.strerror or exc}") from None
        self._lines = [f"# {title}", ""]
        self._data: dict = {}
        self._done = False

    def __enter__(self) -> "Report":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None and not self._done:
            self.finish()
        elif not self._done:
            shutil.rmtree(self._tmp, ignore_errors=True)

    def text(self, markdown: str) -> None:
        self._lines += [markdown.rstrip(), ""]

    def table(self, header: list[str], rows: list[list]) -> None:
        def cell(v):
            if isinstance(v, float):
                return "-" if not math.isfinite(v) else f"{v:.4g}"
            return str(v)

        self._lines.append("| " + " | ".join(header) + " |")
        self._lines.append("|" + "|".join("---" for _ in header) + "|")
        self._lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
        self._lines.append("")

    def data(self, key: str, value) -> None:
        """Add ``value`` to data.json under ``key``."""
        self._data[key] = to_jsonable(value)

    def figure(self, name: str, fig, *, data=None, caption: str = "") -> Path:
        """Save a matplotlib figure as <name>.png (and its data under data.json[name])."""
        import matplotlib.pyplot as plt

        path = self._tmp / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight", metadata={"Software": None})
        plt.close(fig)
        if data is not None:
            self.data(name, data)
        self._lines += [f"![{caption or name}]({name}.png)", ""]
        if caption:
            self._lines += [f"*{caption}*", ""]
        return self.out_dir / f"{name}.png"

    def finish(self) -> Path:
        (self._tmp / "report.md").write_text("\n".join(self._lines) + "\n")
        (self._tmp / "data.json").write_text(json.dumps(self._data, indent=1, allow_nan=False) + "\n")
        if self.out_dir.exists():
            if not self.out_dir.is_dir():
                raise QcError(f"{self.out_dir} exists and is not a folder")
            old = self.out_dir.with_name(f".{self.out_dir.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            self.out_dir.rename(old)
            self._tmp.rename(self.out_dir)
            shutil.rmtree(old, ignore_errors=True)
        else:
            self._tmp.rename(self.out_dir)
        self._done = True
        return self.out_dir / "report.md"


MARKER = "report.md"  # a folder holding this is a report this module wrote, safe to replace


def check_out_dir(out_dir: str | os.PathLike) -> Path:
    """The absolute report folder for ``out_dir``, checked before any work is done: it must
    be new, empty, or a report folder written before (holding report.md), never the
    working folder or one above it. Raises QcError naming the problem."""
    path = Path(out_dir).resolve()
    cwd = Path.cwd().resolve()
    if path == cwd or path in cwd.parents:
        raise QcError(f"refusing to write a report over {path}: it is the working folder or above it; "
                      f"give a new folder such as out/report")
    if path.exists():
        if not path.is_dir():
            raise QcError(f"cannot write the report to {path}: it is a file")
        if any(path.iterdir()) and not (path / MARKER).is_file():
            raise QcError(f"refusing to replace {path}: it is not empty and holds no {MARKER} from an earlier "
                          f"report; give a new or empty folder")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise QcError(f"cannot write the report to {path}: {parent} is a file")
            break
    return path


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
