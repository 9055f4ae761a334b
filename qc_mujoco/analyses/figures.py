"""Report figures drawn once: each PNG kept in the run cache, so that a report written again from
cached results copies its figures and never imports matplotlib. A figure's key is a SHA-256 of
its drawing function ("module:qualname"), every value in its arguments, matplotlib's and the
package's versions and the source hash of qc_mujoco and linear_ref (a change to plotting code draws again)."""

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
    where kept there, else drawn (and kept)."""
    store = rep.cache if isinstance(rep.cache, run_cache.RunCache) else run_cache.open_cache(rep.cache)
    key = None if store is None else figure_key(plot.function, plot.args)
    kept = None if store is None else store.load(key)
    if type(kept) is tuple and len(kept) == 1 and isinstance(kept[0], np.ndarray):
        image = kept[0].tobytes()
    else:
        image = png(plot.function, tuple(plot.args))
        if store is not None:
            store.store(key, (np.frombuffer(image, dtype=np.uint8),))
    rep.figure(plot.name, image, data=plot.data, caption=plot.caption)
