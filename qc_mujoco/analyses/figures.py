"""Report figures drawn once: each figure's PNG kept in the run cache, so that a report
written again from cached results (``validate`` or ``paper`` a second time, nothing
changed) copies its figures instead of drawing them, and never imports matplotlib.

A figure is named by its drawing function ("module:qualname", returning a matplotlib
Figure) and that function's arguments (the typed results it draws). Its key
(:func:`figure_key`) is a SHA-256 of the function, every value in its arguments (arrays
by their bytes), matplotlib's version, the package's version and the source hash of
qc_mujoco and linear_ref (so any change to plotting code draws again), stored and read
through the run cache's ``store``/``load``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import io

import numpy as np

from qc_mujoco.fileio.report import SAVEFIG, Report
from qc_mujoco.pipeline import cache as run_cache
from qc_mujoco.pipeline.executor import resolve
from qc_mujoco.version import __version__

__all__ = ["Plot", "add", "figure_key", "png"]


def png(function: str, args: tuple) -> bytes:
    """The PNG bytes of the figure that ``function`` ("module:qualname") draws of ``args``."""
    buffer = io.BytesIO()
    resolve(function)(*args).savefig(buffer, format="png", **SAVEFIG)
    return buffer.getvalue()


@dataclasses.dataclass(frozen=True)
class Plot:
    """One figure of a report: its file stem ``name``, the ``function`` that draws it
    ("module:qualname", returning a matplotlib Figure) and its ``args``; the ``caption``
    and the ``data`` it shows (for data.json; None: none)."""

    name: str
    function: str
    args: tuple
    caption: str = ""
    data: object = None


def _feed(h, v) -> None:
    """Hash ``v``'s type and value into ``h``: dataclasses by their fields, containers by
    their items in order, arrays by dtype, shape and bytes (object arrays item by item)."""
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
    elif isinstance(v, dict):
        for k, item in v.items():
            _feed(h, k)
            _feed(h, item)
    elif isinstance(v, (list, tuple)):
        for item in v:
            _feed(h, item)
    elif isinstance(v, (set, frozenset)):
        for item in sorted(v, key=repr):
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
    """Put ``plot`` in ``rep``: its PNG from ``rep.cache`` (a RunCache, or what open_cache
    takes) where it is kept there, else drawn (and kept)."""
    store = rep.cache if isinstance(rep.cache, run_cache.RunCache) else run_cache.open_cache(rep.cache)
    image = key = None
    if store is not None:
        key = figure_key(plot.function, plot.args)
        kept = store.load(key)
        if type(kept) is tuple and len(kept) == 1 and isinstance(kept[0], np.ndarray):
            image = kept[0].tobytes()
    if image is None:
        image = png(plot.function, tuple(plot.args))
        if store is not None:
            store.store(key, (np.frombuffer(image, dtype=np.uint8),))
    rep.figure(plot.name, image, data=plot.data, caption=plot.caption)
