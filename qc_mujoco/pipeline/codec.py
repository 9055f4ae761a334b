"""Frozen dataclasses to one ``.npz`` (every array, and a JSON of the structure) and back,
without pickle: reading runs no code but constructors of an allow-list.

A frozen dataclass of PACKAGES becomes ``{"$dataclass": name, "$id": n, "fields": {...}}`` (a
second reference to it ``{"$ref": n}``: a kinematic run's reference *is* its linear response),
an array ``{"$array": k}`` (npz member ``a<k>``, each array once), a numpy scalar ``{"$scalar":
dtype, "value": v}`` (complex ``[re, im]``), a tuple ``{"$tuple": [...]}``, a dict ``{"$dict":
[[key, value], ...]}``; None, bool, int, float, str are themselves; anything else a TypeError.
"""

from __future__ import annotations

import dataclasses
import importlib
import io
import json
import sys

import numpy as np

__all__ = ["FORMAT", "PACKAGES", "CodecError", "dataclass_type", "decode", "encode", "loads", "pack"]

FORMAT = 2  # of the structure; an entry of another format is not read (bump on any change here)
STRUCTURE = "structure"  # the npz member holding the JSON (UTF-8 bytes as uint8)
_KINDS = "biufc"  # numpy kinds stored: bool, signed and unsigned integers, floats, complex
PACKAGES = ("qc_mujoco", "linear_ref")  # the only packages whose dataclasses are rebuilt (and imported)


def _name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _ours(cls: type) -> bool:
    return (dataclasses.is_dataclass(cls) and isinstance(cls, type) and cls.__dataclass_params__.frozen
            and cls.__module__.partition(".")[0] in PACKAGES and "<locals>" not in cls.__qualname__)


def dataclass_type(name: str) -> type:
    """The frozen dataclass named ``name`` ("module:qualname") of PACKAGES, else CodecError."""
    module, sep, qualname = name.partition(":") if type(name) is str else ("", "", "")
    if not sep or module.partition(".")[0] not in PACKAGES:
        raise CodecError(f"unknown type {name!r}: only frozen dataclasses of {', '.join(PACKAGES)} are stored")
    try:
        obj = sys.modules.get(module) or importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError):
        raise CodecError(f"unknown type {name!r}") from None
    if not _ours(obj) or _name(obj) != name:
        raise CodecError(f"{name!r} is not a frozen dataclass of {', '.join(PACKAGES)}")
    return obj


class CodecError(ValueError):
    """An entry that cannot be rebuilt (another format, a missing member, an unknown type)."""


def encode(value) -> tuple[object, list[np.ndarray]]:
    arrays: list[np.ndarray] = []
    array_ids: dict[int, int] = {}
    object_ids: dict[int, int] = {}

    def enc(v):
        kind = type(v)
        if v is None or kind in (bool, int, float, str):
            return v
        if isinstance(v, (np.ndarray, np.generic)) and v.dtype.kind not in _KINDS:
            what = "an array" if isinstance(v, np.ndarray) else "a numpy scalar"
            raise TypeError(f"cannot store {what} of dtype {v.dtype} in the run cache")
        if isinstance(v, np.ndarray):
            if id(v) not in array_ids:
                array_ids[id(v)] = len(arrays)
                arrays.append(v)
            return {"$array": array_ids[id(v)]}
        if isinstance(v, np.generic):
            item = v.item()
            return {"$scalar": v.dtype.str, "value": [item.real, item.imag] if v.dtype.kind == "c" else item}
        if kind is tuple:
            return {"$tuple": [enc(x) for x in v]}
        if kind is list:
            return [enc(x) for x in v]
        if kind is dict:
            return {"$dict": [[enc(k), enc(x)] for k, x in v.items()]}
        if _ours(kind):
            if id(v) in object_ids:
                return {"$ref": object_ids[id(v)]}
            object_ids[id(v)] = len(object_ids)
            return {"$dataclass": _name(kind), "$id": object_ids[id(v)],
                    "fields": {f.name: enc(getattr(v, f.name)) for f in dataclasses.fields(v)}}
        raise TypeError(f"cannot store a {kind.__module__}.{kind.__qualname__} in the run cache "
                        f"(only plain data and frozen dataclasses of {', '.join(PACKAGES)})")

    return enc(value), arrays


def decode(structure, arrays: list[np.ndarray]):
    """The value :func:`encode` gave ``structure`` and ``arrays`` for, else CodecError."""
    objects: dict[int, object] = {}

    def dec(s):
        if s is None or type(s) in (bool, int, float, str):
            return s
        if type(s) is list:
            return [dec(x) for x in s]
        if type(s) is not dict or len(s) == 0:
            raise CodecError(f"unexpected element {type(s).__name__} in the structure")
        tag = next(iter(s))
        if tag == "$array":
            k = s["$array"]
            if type(k) is not int or not 0 <= k < len(arrays):
                raise CodecError(f"array index {k!r} out of range 0..{len(arrays) - 1}")
            return arrays[k]
        if tag == "$scalar":
            dtype = np.dtype(s["$scalar"])
            if dtype.kind not in _KINDS:
                raise CodecError(f"numpy scalar of dtype {dtype} is not stored")
            return dtype.type(complex(*s["value"]) if dtype.kind == "c" else s["value"])
        if tag == "$tuple":
            return tuple(dec(x) for x in s["$tuple"])
        if tag == "$dict":
            return {dec(k): dec(v) for k, v in s["$dict"]}
        if tag == "$ref":
            if s["$ref"] not in objects:
                raise CodecError(f"reference to object {s['$ref']!r} before it is defined")
            return objects[s["$ref"]]
        if tag == "$dataclass":
            cls = dataclass_type(s["$dataclass"])
            given = s["fields"]
            names = [f.name for f in dataclasses.fields(cls)]
            if type(given) is not dict or sorted(given) != sorted(names):
                raise CodecError(f"{s['$dataclass']} has fields {names}, the entry {sorted(given)}")
            obj = cls(**{k: dec(v) for k, v in given.items()})
            objects[s["$id"]] = obj
            return obj
        raise CodecError(f"unknown tag {tag!r} in the structure")

    return dec(structure)


def pack(structure, arrays: list[np.ndarray], *, header: dict) -> bytes:
    """One uncompressed ``.npz``: STRUCTURE (JSON ``{"format", **header, "value"}``), ``a0, a1, ...``."""
    text = json.dumps({"format": FORMAT, **header, "value": structure}, separators=(",", ":"))
    members = {STRUCTURE: np.frombuffer(text.encode(), dtype=np.uint8)}
    members.update({f"a{k}": a for k, a in enumerate(arrays)})
    buffer = io.BytesIO()
    np.savez(buffer, **members)
    return buffer.getvalue()


def loads(data: bytes, *, header: dict):
    """The value of :func:`pack`'s ``data``; CodecError unless an entry of this FORMAT and ``header``."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            names, n = set(npz.files), len(npz.files) - 1
            if names != {STRUCTURE} | {f"a{k}" for k in range(n)}:
                raise CodecError(f"members are not {STRUCTURE!r} and a0..aN")
            doc = json.loads(npz[STRUCTURE].tobytes().decode())
            arrays = [npz[f"a{k}"] for k in range(n)]
        if type(doc) is not dict or doc.get("format") != FORMAT:
            found = doc.get("format") if type(doc) is dict else None
            raise CodecError(f"format {found!r}, this code reads {FORMAT}")
        for k, v in header.items():
            if doc.get(k) != v:
                raise CodecError(f"header {k} is {doc.get(k)!r}, expected {v!r}")
        return decode(doc.get("value"), arrays)
    except CodecError:
        raise
    except Exception as exc:  # noqa: BLE001 - a truncated or foreign file (zip, json), a failed rebuild
        raise CodecError(f"not a readable entry: {type(exc).__name__}: {exc}") from None
