"""The one serialiser of the paper's results: typed results (frozen dataclasses) to the plain
values of ``data.json``.

:func:`to_json` walks dataclasses by their fields, and mappings, sequences and arrays
inside them, and hands the result to qc_mujoco.report.to_jsonable (numpy to lists, nan to
null). A field may say how it appears through its metadata, made by :func:`json_field`:
under another key, as a view of its value, or not at all; a class may add computed
properties with a ``JSON_EXTRA`` tuple of their names. The keys of ``data.json`` are those
of the report before these types existed, so readers of earlier reports keep working.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping

import numpy as np

from qc_mujoco.report import to_jsonable

_KEY = "qc_mujoco.paper.json"  # metadata entry: (key or None to omit, view or None)


def json_field(*, key: str | None = "", view: Callable | None = None, omit: bool = False, **field_kwargs):
    """A dataclasses.field that appears in JSON under ``key`` (default: the field's name),
    as ``view(value)`` if given, or not at all if ``omit``."""
    return dataclasses.field(metadata={_KEY: (None if omit else key, view)}, **field_kwargs)


def to_json(value):
    """``value`` as plain JSON values (dicts, lists, numbers, strings, bools, None)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {}
        for f in dataclasses.fields(value):
            key, view = f.metadata.get(_KEY, ("", None))
            if key is None:
                continue
            item = getattr(value, f.name)
            out[key or f.name] = to_json(view(item) if view is not None else item)
        for name in getattr(value, "JSON_EXTRA", ()):
            out[name] = to_json(getattr(value, name))
        return out
    if isinstance(value, Mapping):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            raise TypeError("complex arrays have no JSON form: give their real and imaginary parts")
        return to_jsonable(value)
    return to_jsonable(value)
