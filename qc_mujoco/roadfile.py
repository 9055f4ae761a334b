"""Measured road profiles from files: CSV and OpenCRG, read into a terrain.Profile.

- CSV: two columns, distance along the road [m] and height [m], separated by a comma (or
  a semicolon, a tab or spaces), an optional header line, '#' comment lines. Distances
  must not decrease; a repeated distance is a vertical step (as at a pothole's edge).
- OpenCRG (``.crg``, ASAM's road-surface standard), read by ASAM's own C API through
  ``pycrg``: every encoding it reads (binary KRBI / KDBI, text LRFI / LDFI). The long
  section is taken along the reference line, or ``offset`` metres left of it (negative:
  right), at the file's own u increment, with the file's modifiers applied (by default
  OpenCRG moves the reference line's start to the origin). Heights include the reference
  line's own elevation (its slope), as the file states them.

Heights are relative to the road's start: the first sample is z = 0, the level of the flat
road the car starts on (scenarios puts that lead-in before the file's first sample).

Every problem with a file is a QcError of one line that names the file and, where it
applies, the line or the position: missing, empty, unreadable, not the expected columns,
distances that decrease, NaN or empty cells (holes), too few samples.
"""

from __future__ import annotations

import errno
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from qc_mujoco import terrain
from qc_mujoco.errors import QcError

__all__ = ["RoadFile", "load", "FORMATS"]

FORMATS = ("csv", "crg")
CSV_EXPECTED = "two columns, distance [m] and height [m], with an optional header line"
# A grid whose spacings agree to this fraction of the spacing is taken as uniform and its
# distances snapped onto it (a heightfield carries a uniform grid exactly): CSV files
# written with 6 significant digits move a sample by at most ~1e-6 of a 1 cm spacing,
# 1e-8 m, far below the tyre contact's own static penetration (31-39 um).
UNIFORM_RTOL = 1e-4
_SPLIT = re.compile(r"\s*[,;\t]\s*|\s+")


@dataclass(frozen=True)
class RoadFile:
    """A road profile read from a file.

    Attributes:
      profile: the long section, distances as in the file (u for OpenCRG) [m], heights
        relative to the first sample [m]; uniform when the file's grid is.
      path: the file, as given.
      format: 'csv' or 'crg'.
      offset: lateral position of the long section, positive left of the reference line [m]
        (0 for CSV).
      start_height: the first sample's height as the file states it [m] (subtracted).
    """

    profile: terrain.Profile
    path: str
    format: str
    offset: float = 0.0
    start_height: float = 0.0

    @property
    def length(self) -> float:
        """Distance the profile covers [m]."""
        lo, hi = self.profile.x_range
        return hi - lo


def load(path: str | os.PathLike, *, offset: float | None = None) -> RoadFile:
    """Read the road profile in ``path`` (format from the extension ``.crg`` or its first
    byte '$', else CSV); ``offset`` [m], left of the reference line, is for OpenCRG only."""
    name = str(path)
    if name == "":
        raise QcError("the road file name is empty; give a .csv or .crg file")
    head = _read(name, 1)
    fmt = "crg" if name.lower().endswith(".crg") or head.startswith(b"$") else "csv"
    if fmt == "csv":
        if offset not in (None, 0, 0.0):
            raise QcError(f"--road-offset applies to OpenCRG (.crg) files only; {name!r} is a CSV profile")
        return _load_csv(name)
    return _load_crg(name, 0.0 if offset is None else offset)


def _reason(exc: OSError) -> str:
    if exc.errno == errno.ENOENT:
        return "no such file"
    if exc.errno == errno.EISDIR:
        return "it is a folder, not a file"
    if exc.errno == errno.ENAMETOOLONG:
        return "the file name is too long"
    return exc.strerror or str(exc)


def _read(name: str, size: int = -1) -> bytes:
    """The file's first ``size`` bytes (all of it for -1); QcError if it cannot be read or is empty."""
    try:
        with open(name, "rb") as f:
            data = f.read(size)
    except OSError as exc:
        raise QcError(f"cannot read road file {name!r}: {_reason(exc)}") from None
    if not data:
        raise QcError(f"road file {name!r} is empty; expected {CSV_EXPECTED}, or an OpenCRG (.crg) file")
    return data


def _load_csv(name: str) -> RoadFile:
    try:
        text = _read(name).decode("utf-8-sig")
    except UnicodeDecodeError:
        raise QcError(f"road file {name!r} is not a text file; expected {CSV_EXPECTED}") from None
    xs, zs, lines = [], [], []
    first = True
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = _SPLIT.split(line)
        values = [_float(f) for f in fields]
        if first:
            first = False
            if all(v is None and not _is_hole(f) for f, v in zip(fields, values)):
                continue  # a header line: names, not numbers ("distance [m], height [m]")
        where = f"road file {name!r}, line {number}"
        if len(fields) != 2:
            raise QcError(f"{where}: expected {CSV_EXPECTED}; got {len(fields)} column(s): {line[:60]!r}")
        for label, field, value in zip(("distance", "height"), fields, values):
            if field == "" or _is_hole(field):
                raise QcError(f"{where}: no {label} ({field or 'empty cell'}): a hole in the profile")
            if value is None:
                raise QcError(f"{where}: the {label} {field[:30]!r} is not a number; expected {CSV_EXPECTED}")
            if not math.isfinite(value):
                raise QcError(f"{where}: the {label} {field!r} is not finite")
        if xs and values[0] < xs[-1]:
            raise QcError(f"{where}: distance {values[0]:g} m comes after {xs[-1]:g} m (line {lines[-1]}); "
                          f"distances must not decrease (a repeated distance is a vertical step)")
        xs.append(values[0])
        zs.append(values[1])
        lines.append(number)
    if len(xs) < 2:
        raise QcError(f"road file {name!r} has {len(xs)} data line(s); expected at least 2 lines of {CSV_EXPECTED}")
    x, z = np.array(xs), np.array(zs)
    if x[-1] == x[0]:
        raise QcError(f"road file {name!r}: every distance is {x[0]:g} m; the profile must have a length")
    label = f"road profile {os.path.basename(name)}"
    start = float(z[0])
    grid = _uniform_grid(x)
    if grid is not None:
        profile = terrain.sampled(grid, z - start, name=label)
    else:
        profile = terrain.Profile(x, z - start, name=label)
    return RoadFile(profile=profile, path=name, format="csv", start_height=start)


def _float(field: str) -> float | None:
    try:
        return float(field)
    except ValueError:
        return None


def _is_hole(field: str) -> bool:
    return field.lower() in ("nan", "-nan", "+nan", "na", "n/a", "null", "none", "")


def _uniform_grid(x: np.ndarray) -> np.ndarray | None:
    """x snapped onto x0 + k dx when its spacings agree within UNIFORM_RTOL, else None."""
    dx = np.diff(x)
    if np.any(dx <= 0):
        return None
    step = (x[-1] - x[0]) / (x.size - 1)
    grid = x[0] + step * np.arange(x.size)
    return grid if np.max(np.abs(x - grid)) <= UNIFORM_RTOL * step else None


def _load_crg(name: str, offset: float) -> RoadFile:
    import pycrg

    try:
        offset = float(offset)
    except (TypeError, ValueError):
        raise QcError(f"road_offset must be a number [m], got {offset!r}") from None
    if not math.isfinite(offset):
        raise QcError(f"road_offset must be a finite number [m], got {offset:g}")
    _read(name, 1)  # missing, a folder, unreadable, empty: said before OpenCRG tries
    try:
        ds = pycrg.DataSet.open(name, check=True)
    except pycrg.OpenCRGError as exc:
        raise QcError(f"cannot read OpenCRG road file {name!r}: {_crg_reason(exc)}") from None
    except OSError as exc:
        raise QcError(f"cannot read road file {name!r}: {_reason(exc)}") from None
    try:
        u0, u1 = ds.u_range()
        v_right, v_left = ds.v_range()
        du, _ = ds.increments()
        if not v_right <= offset <= v_left:
            raise QcError(f"road_offset {offset:g} m is outside the road in {name!r}: it spans {v_right:g} to "
                          f"{v_left:g} m across its reference line (positive: left)")
        n = int(round((u1 - u0) / du)) + 1
        if n < 2:
            raise QcError(f"OpenCRG road file {name!r} has fewer than 2 cross sections")
        u = u0 + du * np.arange(n)
        u[-1] = min(u[-1], u1)
        cp = ds.create_contact_point()
        try:
            z = np.asarray(cp.uv_to_z_many(u, offset), dtype=float)
        finally:
            cp.close()
    finally:
        ds.close()
    bad = np.flatnonzero(~np.isfinite(z))
    if bad.size:
        raise QcError(f"OpenCRG road file {name!r} has no height at u = {u[bad[0]]:g} m, v = {offset:g} m "
                      f"(cross section {bad[0] + 1} of {n}: a hole in the road's data)")
    start = float(z[0])
    label = f"OpenCRG road {os.path.basename(name)}, {offset:+g} m from its reference line"
    return RoadFile(profile=terrain.sampled(u, z - start, name=label), path=name, format="crg", offset=offset,
                    start_height=start)


def _crg_reason(exc) -> str:
    """The C API's own message, first line, without its 'crgLoaderAddFile:'-style prefix."""
    messages = [str(m[1] if isinstance(m, tuple) else m).strip() for m in getattr(exc, "messages", ()) or ()]
    messages = [m for m in messages if m and "released data set" not in m]
    text = messages[0] if messages else str(exc)
    return text.split(": ", 1)[-1].splitlines()[0]
