"""The one serialiser from typed results to JSON: frozen dataclasses, mappings, sequences and
numpy arrays and scalars to plain dicts, lists, numbers, strings, bools and None, with nan
and inf as null (JSON has no such numbers). Every JSON output goes through :func:`to_json`:
``run --json``, ``validate --json``, ``linear --json`` and every report's data.json.

A dataclass appears as its fields, in order, under their names. A field may say otherwise
through its metadata, made by :func:`json_field`: under another key, as a view of its
value, or not at all; a class may add computed properties with a ``JSON_EXTRA`` tuple of
their names. Where the class cannot carry that metadata (its module publishes no JSON),
:func:`fields_json` takes a rename table instead.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

import numpy as np

__all__ = ["fields_json", "json_field", "to_json"]

_KEY = "qc_mujoco.json"  # field metadata entry: (key, "" for the field's name, None to omit; view or None)


def json_field(*, key: str | None = "", view: Callable | None = None, omit: bool = False, **field_kwargs):
    """A dataclasses.field that appears in JSON under ``key`` (default: the field's name),
    as ``view(value)`` if given, or not at all if ``omit``."""
    return dataclasses.field(metadata={_KEY: (None if omit else key, view)}, **field_kwargs)


def fields_json(value, rename: Mapping[str, str | None] | None = None) -> dict:
    """The dataclass instance ``value`` as a JSON object: its fields in order (after their
    :func:`json_field` metadata), then its ``JSON_EXTRA`` properties. ``rename`` maps a
    field's name to the key it is published under, or to None to leave it out."""
    out = {}
    for f in dataclasses.fields(value):
        key, view = f.metadata.get(_KEY, ("", None))
        key = (rename or {}).get(f.name, f.name if key == "" else key)
        if key is not None:
            item = getattr(value, f.name)
            out[key] = to_json(view(item) if view is not None else item)
    for name in getattr(value, "JSON_EXTRA", ()):
        out[name] = to_json(getattr(value, name))
    return out


def to_json(value):
    """``value`` as plain JSON values, recursively: dataclass instances by
    :func:`fields_json`, mappings to objects (keys as str), lists, tuples and arrays to
    lists, numpy scalars to numbers, non-finite floats to None; anything else as it is.
    Complex arrays raise TypeError (give their real and imaginary parts)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return fields_json(value)
    if isinstance(value, Mapping):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            raise TypeError("complex arrays have no JSON form: give their real and imaginary parts")
        if value.dtype.kind in "biu" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            return value.tolist()  # plain numbers already: no walk item by item
        return to_json(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
