"""The one serialiser from typed results to JSON (every ``--json`` and data.json): dataclasses,
mappings, sequences, numpy arrays and scalars to plain values, nan and inf as null. A dataclass
is its fields in order (:func:`json_field` metadata may rename, view or omit one) and its
class's ``JSON_EXTRA`` properties."""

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
    """The dataclass instance ``value`` as a JSON object; ``rename`` maps a field's name to the key
    it is published under, or to None to leave it out."""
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
    """``value`` as plain JSON values, recursively; complex arrays raise TypeError."""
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
