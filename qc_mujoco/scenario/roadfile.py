"""Road files read into a terrain.Profile, heights relative to the first sample: CSV (distance [m],
height [m], separated by a comma, semicolon, tab or spaces; a header, '#' comments; a repeated
distance is a vertical step) or OpenCRG (scenario.road_crg). A problem is a QcError naming the line.
"""

from __future__ import annotations

import io
import math
import os
import re
import warnings
from dataclasses import dataclass

import numpy as np

from qc_mujoco.fileio import files
from qc_mujoco.scenario import terrain
from qc_mujoco.errors import QcError
from qc_mujoco.fileio.resources import check_road_memory

__all__ = ["RoadFile", "load"]

WHAT = "road file"
CSV_EXPECTED = "two columns, distance [m] and height [m], with an optional header line"
_SPLIT = re.compile(r"\s*[,;\t]\s*|\s+")


@dataclass(frozen=True)
class RoadFile:
    """``profile`` as in the file [m]; ``offset`` [m] left of the reference line (0 for CSV)."""

    profile: terrain.Profile
    path: str
    format: str
    offset: float = 0.0
    start_height: float = 0.0

    @property
    def length(self) -> float:
        lo, hi = self.profile.x_range
        return hi - lo

    @property
    def start(self) -> float:  # the file's first distance [m]
        return self.profile.x_range[0]


def load(path: str | os.PathLike, *, offset: float | None = None) -> RoadFile:
    """The road in ``path``: OpenCRG for ``.crg`` or a first byte '$' (``offset`` [m]), else CSV."""
    name = os.fspath(path)
    if name == "":
        raise QcError("the road file name is empty; give a .csv or .crg file")
    size = files.input_size(name, what=WHAT)
    if size == 0:
        raise QcError(f"{WHAT} {name!r} is empty; expected {CSV_EXPECTED}, or an OpenCRG (.crg) file")
    check_road_memory(name, file_bytes=size)
    if not (name.lower().endswith(".crg") or files.read_input(name, what=WHAT, size=1).startswith(b"$")):
        if offset not in (None, 0, 0.0):
            raise QcError(f"--road-offset applies to OpenCRG (.crg) files only; {name!r} is a CSV profile")
        return _load_csv(name, size)
    from qc_mujoco.scenario import road_crg

    profile, offset, start = road_crg.load(name, 0.0 if offset is None else offset, size=size)
    return RoadFile(profile=profile, path=name, format="crg", offset=offset, start_height=start)


def _load_csv(name: str, size: int) -> RoadFile:
    data = files.read_input(name, what=WHAT)
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if b"\0" in data:
        raise QcError(f"{WHAT} {name!r} is not a text file (it holds NUL bytes); expected {CSV_EXPECTED}")
    check_road_memory(name, file_bytes=size, samples=data.count(b"\n") + 1)
    x, z = _parse_fast(data)
    if x is None:
        x, z = _parse_checked(name, data)  # the exact line of any problem
    del data
    if x.size < 2:
        raise QcError(f"{WHAT} {name!r} has {x.size} data line(s); expected at least 2 lines of {CSV_EXPECTED}")
    if x[-1] == x[0]:
        raise QcError(f"{WHAT} {name!r}: every distance is {x[0]:g} m; the profile must have a length")
    label = f"road profile {os.path.basename(name)}"
    grid, start = terrain.uniform_grid(x), float(z[0])
    z = z - start
    profile = terrain.sampled(grid, z, name=label) if grid is not None else terrain.Profile(x, z, name=label)
    return RoadFile(profile=profile, path=name, format="csv", start_height=start)


HEAD_BYTES = 65536  # the head searched for comment and header lines before the data
MAX_LINE_BYTES = 4096  # no line of two numbers (or a header, or a comment) is longer


def _parse_fast(data: bytes) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Both columns by NumPy's C reader for a well-formed file, else (None, None)."""
    try:
        head = data[:HEAD_BYTES].decode("utf-8").splitlines()
    except UnicodeDecodeError:
        return None, None
    if len(data) > HEAD_BYTES:
        head = head[:-1]  # its last line may be cut
    skip, line, header = 0, None, True
    for raw in head:
        text = raw.strip()
        if not text or text.startswith("#"):
            skip += 1
            continue
        if header and _is_header(_SPLIT.split(text)):
            skip, header = skip + 1, False
            continue
        line = text
        break
    if line is None:
        return None, None
    delimiter = next((d for d in (",", ";", "\t") if d in line), None)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            values = np.loadtxt(io.BytesIO(data), delimiter=delimiter, skiprows=skip, comments=None, ndmin=2,
                                dtype=float, encoding="utf-8")
    except (ValueError, UnicodeDecodeError):
        return None, None
    if values.shape[1] != 2 or not np.all(np.isfinite(values)):
        return None, None
    x, z = np.ascontiguousarray(values[:, 0]), np.ascontiguousarray(values[:, 1])
    if np.any(np.diff(x) < 0):
        return None, None
    return x, z


def _parse_checked(name: str, data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Line by line, without Python lists: the first problem a QcError naming its line."""
    def rows():
        previous = None  # (distance, line number)
        first = True
        for number, raw in enumerate(io.BytesIO(data), start=1):
            if len(raw) > MAX_LINE_BYTES:
                raise QcError(f"{WHAT} {name!r}, line {number}: {len(raw):,} bytes long, more than the "
                              f"{MAX_LINE_BYTES:,} of a line of {CSV_EXPECTED}")
            try:
                line = raw.decode("utf-8").strip()
            except UnicodeDecodeError:
                raise QcError(f"{WHAT} {name!r} is not a text file; expected {CSV_EXPECTED}") from None
            if not line or line.startswith("#"):
                continue
            fields = _SPLIT.split(line)
            if first:
                first = False
                if _is_header(fields):
                    continue
            values = [_float(f) for f in fields]
            where = f"{WHAT} {name!r}, line {number}"
            if len(fields) != 2:
                raise QcError(f"{where}: expected {CSV_EXPECTED}; got {len(fields)} column(s): {line[:60]!r}")
            for label, field, value in zip(("distance", "height"), fields, values):
                if field == "" or _is_hole(field):
                    raise QcError(f"{where}: no {label} ({field or 'empty cell'}): a hole in the profile")
                if value is None:
                    raise QcError(f"{where}: the {label} {field[:30]!r} is not a number; expected {CSV_EXPECTED}")
                if not math.isfinite(value):
                    raise QcError(f"{where}: the {label} {field!r} is not finite")
            if previous is not None and values[0] < previous[0]:
                raise QcError(f"{where}: distance {values[0]:g} m comes after {previous[0]:g} m (line {previous[1]}); "
                              f"distances must not decrease (a repeated distance is a vertical step)")
            previous = (values[0], number)
            yield values[0], values[1]

    table = np.fromiter(rows(), dtype=[("x", float), ("z", float)])
    return np.ascontiguousarray(table["x"]), np.ascontiguousarray(table["z"])


def _float(field: str) -> float | None:
    try:
        return float(field)
    except ValueError:
        return None


def _is_header(fields: list[str]) -> bool:
    """Names, not numbers ("distance [m], height [m]")."""
    return all(_float(f) is None and not _is_hole(f) for f in fields)


def _is_hole(field: str) -> bool:
    return field.lower() in ("nan", "-nan", "+nan", "na", "n/a", "null", "none", "")
