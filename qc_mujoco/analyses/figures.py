"""Report figures drawn once: each PNG kept in the run cache, so that a report written again from
cached results copies its figures and never imports matplotlib. A figure's key is a SHA-256 of
its drawing function ("module:qualname"), every value in its arguments, matplotlib's and the
package's versions and the source hash of qc_mujoco and linear_ref (a change to plotting code draws again).
The figures a report still has to draw are drawn together when it finishes, one forked process per
core: matplotlib draws with the GIL held, 1-3 s a figure, and validate's 7 and paper's 10 were drawn
one after another (cold validate + paper 67.1 s against 76.2 s, benchmarks/bench_pipeline.py --full)."""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import io
import os

import numpy as np

from qc_mujoco.fileio.report import SAVEFIG, Report
from qc_mujoco.pipeline import cache as run_cache
from qc_mujoco.pipeline import forked
from qc_mujoco.pipeline.executor import call, resolve
from qc_mujoco.version import __version__

__all__ = ["Plot", "add", "figure_key", "png"]


def png(function: str, args: tuple) -> bytes:
    """The PNG bytes of the figure that ``function`` ("module:qualname") draws of ``args``."""
    buffer = io.BytesIO()
    resolve(function)(*args).savefig(buffer, format="png", **SAVEFIG)
    return buffer.getvalue()


@dataclasses.dataclass(frozen=True)
class Plot:
    """One figure of a report: file stem, the ``function`` ("module:qualname") drawing a
    matplotlib Figure of ``args``, its caption and the data it shows (for data.json)."""

    name: str
    function: str
    args: tuple
    caption: str = ""
    data: object = None


def _feed(h, v) -> None:
    """Hash ``v``'s type and value into ``h``: dataclasses by fields, containers by items,
    arrays by dtype, shape and bytes (object arrays item by item)."""
    h.update(f"<{type(v).__module__}.{type(v).__qualname__}".encode())
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        for f in dataclasses.fields(v):
            h.update(f.name.encode())
            _feed(h, getattr(v, f.name))
    elif isinstance(v, np.ndarray):
        h.update(f"{v.dtype.str}{v.shape}".encode())
        if v.dtype.kind == "O":
            for item in v.ravel().tolist():
                _feed(h, item)
        else:
            h.update(np.ascontiguousarray(v).tobytes())
    elif isinstance(v, (dict, list, tuple, set, frozenset)):
        items = ([x for kv in v.items() for x in kv] if isinstance(v, dict)
                 else sorted(v, key=repr) if isinstance(v, (set, frozenset)) else v)
        for item in items:
            _feed(h, item)
    else:
        h.update(repr(v).encode())
    h.update(b">")


def figure_key(function: str, args: tuple) -> str:
    """The cache key (64 hex digits) of the figure ``function`` draws of ``args``."""
    h = hashlib.sha256(f"qc-mujoco figure\0{function}\0{importlib.metadata.version('matplotlib')}\0"
                       f"{__version__}\0{run_cache.source_sha256()}\0".encode())
    _feed(h, tuple(args))
    return h.hexdigest()


def add(rep: Report, plot: Plot) -> None:
    """Put ``plot`` in ``rep``: its PNG from ``rep.cache`` (a RunCache or what open_cache takes)
    where kept there, else drawn (and kept) with the report's other new figures when it finishes."""
    store = rep.cache if isinstance(rep.cache, run_cache.RunCache) else run_cache.open_cache(rep.cache)
    key = None if store is None else figure_key(plot.function, plot.args)
    kept = None if store is None else store.load(key)
    if type(kept) is tuple and len(kept) == 1 and isinstance(kept[0], np.ndarray):
        rep.figure(plot.name, kept[0].tobytes(), data=plot.data, caption=plot.caption)
        return
    rep.figure_slot(plot.name, data=plot.data, caption=plot.caption)
    rep.hook("figures", lambda: _Drawing(rep)).jobs.append((plot, store, key))


class _Drawing:
    """A report's figures still to draw: drawn when it finishes, on one forked worker per core (or
    rep.workers) where there are two or more (pipeline.forked: workers ignore Ctrl-C and are ended on
    any error, Ctrl-C or SIGTERM in this process), else here; then filled in and kept."""

    def __init__(self, rep: Report):
        self.rep, self.jobs = rep, []

    def __call__(self) -> None:
        calls = [(plot.function, tuple(plot.args)) for plot, _, _ in self.jobs]
        for function, _ in calls:
            resolve(function)  # the plotting modules (and matplotlib) imported once, before forking
        workers = min(len(calls), self.rep.workers or os.cpu_count() or 1)
        if workers > 1 and forked.can_fork():  # the executor's forked workers, each drawing png(*call)
            images: list = [None] * len(calls)

            def arrived(indices, values, took):
                images[indices[0]] = values[0]

            forked.run([((k,), f"{__name__}:png", c) for k, c in enumerate(calls)], call, arrived, workers=workers)
        else:
            images = [png(*c) for c in calls]
        for (plot, store, key), image in zip(self.jobs, images):
            self.rep.fill(plot.name, image)
            if store is not None:
                store.store(key, (np.frombuffer(image, dtype=np.uint8),))

