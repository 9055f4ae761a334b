"""Parameter files: a flat TOML table of ``field = number`` lines, any subset of QuarterCarParams'
fields in SI units (``m_wheel = 60.0``, ``bump_clearance = inf``). :func:`load` returns overrides
as ``qc.run(params=...)`` takes them; :func:`dumps` writes a complete set that it reads back exactly."""

from __future__ import annotations

import math
import numbers
import os

from linear_ref import FIELD_UNITS, QuarterCarParams
from qc_mujoco.fileio import files
from qc_mujoco.errors import QcError

__all__ = ["load", "loads", "dumps", "MAX_BYTES"]

# The largest parameter file read [bytes]: a complete one is ~1 kB; 1 MB leaves room for any
# comments and refuses a wrong file (a road, a log) before reading it.
MAX_BYTES = 1_000_000

# What each field is, for the comments of a written file (units from FIELD_UNITS).
DESCRIPTIONS = {
    "m_seat": "driver + seat mass", "m_body": "sprung mass", "m_wheel": "unsprung mass",
    "k_seat": "seat stiffness", "k_susp": "suspension stiffness", "k_tyre": "tyre stiffness",
    "c_seat": "seat damping", "c_susp": "suspension damping", "c_tyre": "tyre damping",
    "wheel_radius": "loaded tyre radius",
    "bump_clearance": "suspension compression before the bump stop engages; inf: no stop",
    "rebound_clearance": "suspension extension before the rebound stop engages; inf: no stop",
    "k_stop": "rate of both stops; 0: no stops",
}


def load(path: str | os.PathLike) -> dict[str, float]:
    """{field: value [SI]} set by the file; a one-line QcError naming it when it cannot be read, is
    over MAX_BYTES, is not TOML, names an unknown field or gives a value that is not a number."""
    name = os.fspath(path)
    size = files.input_size(name, what="parameter file")  # a FIFO, device or folder is refused, never opened
    if size > MAX_BYTES:
        raise QcError(f"parameter file {name!r} is {size:,} bytes; a parameter file ({len(FIELD_UNITS)} fields) is "
                      f"at most {MAX_BYTES:,} bytes")
    data = files.read_input(name, what="parameter file", size=MAX_BYTES + 1)
    if len(data) > MAX_BYTES:  # it grew since it was sized
        raise QcError(f"parameter file {name!r} is over {MAX_BYTES:,} bytes; a parameter file is at most that")
    return loads(data, source=name)


def loads(text: str | bytes, *, source: str = "<string>") -> dict[str, float]:
    """As :func:`load`, from the file's contents; ``source`` names it in messages."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError:
            raise QcError(f"parameter file {source!r} is not text (TOML is UTF-8)") from None
    import tomllib  # here: 10-25 ms of every command's start-up, for a file few runs are given

    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise QcError(f"parameter file {source!r} is not valid TOML: {exc}") from None
    fields = QuarterCarParams.field_names()
    out = {}
    for name, value in table.items():
        if name not in fields:
            raise QcError(f"unknown parameter {name!r} in {source!r}; available: {', '.join(fields)}")
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or math.isnan(value):
            raise QcError(f"parameter {name} in {source!r} must be a number [{FIELD_UNITS[name]}], got {value!r}")
        out[name] = float(value)
    return out


def dumps(params: QuarterCarParams, *, title: str | None = None) -> str:
    """``params`` as a parameter file, one field a line, its unit as a comment."""
    lines = [f"# {title}" if title else "# qc-mujoco parameter file",
             "# QuarterCarParams fields in SI units; give any subset with --params FILE.toml", ""]
    # repr round-trips a float exactly, and its forms (1e-05, 44071.0) are TOML floats.
    values = {name: ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(float(v))
              for name, v in params.to_dict().items()}
    width = max(len(f"{n} = {v}") for n, v in values.items())
    for name, value in values.items():
        assignment = f"{name} = {value}"
        lines.append(f"{assignment:<{width}}  # [{FIELD_UNITS[name]}] {DESCRIPTIONS.get(name, '')}".rstrip())
    return "\n".join(lines) + "\n"

