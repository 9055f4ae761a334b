"""OpenCRG files (KRBI, KDBI, LRFI, LDFI) read by ``pycrg`` into the long section ``offset`` m left
of the reference line, modifiers applied. Refused before the C library allocates: a header that
cannot describe a road; data not covering what it declares (END_U = 1e9 over 22 m); a hole (NaN)
on the section driven (before the NaN modifier fills it); what the library refuses, in its words.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile

import numpy as np

from qc_mujoco.scenario import terrain
from qc_mujoco.errors import QcError
from qc_mujoco.fileio.resources import check_road_memory

__all__ = ["load"]


def load(name: str, offset: float, *, size: int) -> tuple[terrain.Profile, float, float]:
    """(profile, offset, start height [m]) of the long section ``offset`` [m] left of the reference line."""
    import pycrg

    try:
        offset = float(offset)
    except (TypeError, ValueError):
        raise QcError(f"road_offset must be a number [m], got {offset!r}") from None
    if not math.isfinite(offset):
        raise QcError(f"road_offset must be a finite number [m], got {offset:g}")
    declared = _check_header(name, size)
    ds, noise = _call(name, lambda: pycrg.DataSet.open(name, apply_modifiers=False, check=True))
    try:
        u0, u1 = ds.u_range()
        du, _ = ds.increments()
        _check_held(name, declared, u0, u1, du, noise, size)
        v_right, v_left = ds.v_range()
        if not v_right <= offset <= v_left:
            raise QcError(f"road_offset {offset:g} m is outside the road in {name!r}: it spans {v_right:g} to "
                          f"{v_left:g} m across its reference line (positive: left)")
        _check_holes(name, ds.grid(), offset)  # the data as stored, before any NaN modifier
        _call(name, ds.modifiers_apply)
        u0, u1 = ds.u_range()
        n = int(round((u1 - u0) / du)) + 1
        if n < 2:
            raise QcError(f"OpenCRG road file {name!r} has fewer than 2 cross sections")
        u = u0 + du * np.arange(n)
        u[-1] = min(u[-1], u1)
        with _quiet():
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
    return terrain.sampled(u, z - start, name=label), offset, start


def _call(name: str, fn):
    """(fn(), the lines OpenCRG said meanwhile); its refusal a QcError in its own words."""
    import pycrg

    failure = None
    with _quiet() as noise:
        try:
            value = fn()
        except pycrg.OpenCRGError as exc:
            failure = exc
        except OSError as exc:
            raise QcError(f"cannot read road file {name!r}: {exc.strerror or exc}") from None
    if failure is not None:
        raise QcError(f"cannot read OpenCRG road file {name!r}: {_crg_reason(failure, noise)}") from None
    return value, noise


def _number(road: dict, key: str) -> float | None:
    value = road.get(key)
    return None if value is None else math.nan if isinstance(value, str) else float(value)


def _check_header(name: str, size: int) -> tuple[float, float, float] | None:
    """(start_u, end_u, increment) [m] as the header declares them (None: left to the data)."""
    from pycrg.header import read_header

    try:
        header = read_header(name)
    except OSError as exc:
        raise QcError(f"cannot read road file {name!r}: {exc.strerror or exc}") from None
    road = header.road
    start, end = _number(road, "reference_line_start_u"), _number(road, "reference_line_end_u")
    inc = _number(road, "reference_line_increment")
    where = f"OpenCRG road file {name!r}"
    if inc is not None and not (math.isfinite(inc) and inc > 0):
        raise QcError(f"{where}: reference_line_increment = {road.get('reference_line_increment')} m; the u "
                      f"increment must be a number > 0 m")
    for key, value in (("reference_line_start_u", start), ("reference_line_end_u", end)):
        if value is not None and not math.isfinite(value):
            raise QcError(f"{where}: {key} = {road.get(key)}; it must be a finite number [m]")
    if start is None or end is None or inc is None:
        return None
    if not end > start:
        raise QcError(f"{where}: reference_line_end_u = {end:g} m is not after reference_line_start_u = "
                      f"{start:g} m")
    return start, end, inc


def _check_held(name, declared, u0, u1, du, noise, size) -> None:
    """The data as loaded covers what the header declares, and fits the memory budget."""
    if not (math.isfinite(du) and du > 0):
        raise QcError(f"OpenCRG road file {name!r}: its u increment is {du:g} m; it must be a number > 0 m")
    if declared is not None:
        start, end, inc = declared
        if abs((u1 - u0) - (end - start)) > 0.5 * inc:
            raise QcError(f"OpenCRG road file {name!r} declares {end - start:g} m, holds {u1 - u0:g} m "
                          f"(u from {u0:g} m every {du:g} m): its data section is truncated or longer than "
                          f"its header says")
    check_road_memory(name, file_bytes=size, samples=int(round((u1 - u0) / du)) + 1)
    errors = [line for line in noise if "error" in line.lower()]
    if errors:
        raise QcError(f"OpenCRG road file {name!r}: the OpenCRG library reports {errors[0].strip()}")


def _check_holes(name: str, grid, offset: float) -> None:
    """QcError at the first NaN on the long sections the height at ``offset`` [m] comes from."""
    v, z = np.asarray(grid.v), np.asarray(grid.z)
    j = int(np.clip(np.searchsorted(v, offset, side="right") - 1, 0, v.size - 1))
    columns = [j]
    if j + 1 < v.size:
        w = (offset - v[j]) / (v[j + 1] - v[j])  # the weight of long section j + 1
        if w >= 1.0 - 1e-9:
            columns = [j + 1]
        elif w > 1e-9:
            columns = [j, j + 1]
    for c in columns:
        holes = np.flatnonzero(~np.isfinite(z[:, c]))
        if holes.size:
            i = int(holes[0])
            raise QcError(f"OpenCRG road file {name!r} has a hole (a missing value) at u = {grid.u[i]:g} m, "
                          f"v = {v[c]:g} m, on the long section driven at v = {offset:g} m ({holes.size} missing "
                          f"there); a holed road is refused, not filled in: drive another --road-offset or "
                          f"measure it again")


@contextlib.contextmanager
def _quiet():
    """The lines OpenCRG says while active: pycrg's messages and what its C code prints to fd 2."""
    import pycrg

    lines: list[str] = []
    with contextlib.ExitStack() as stack:
        pycrg.set_message_callback(lambda level, text: lines.append(str(text)))
        stack.callback(pycrg.clear_message_callback)
        with contextlib.suppress(Exception):
            sys.stderr.flush()
        try:
            saved = os.dup(2)
        except OSError:  # no stderr at all (closed by the caller): nothing to keep from it
            yield lines
            return
        stack.callback(os.close, saved)
        tmp = stack.enter_context(tempfile.TemporaryFile())
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            tmp.seek(0)
            lines.extend(tmp.read(1 << 16).decode("utf-8", "replace").splitlines())


def _crg_reason(exc, noise=()) -> str:
    """The C API's message, first line, without its 'crgLoaderAddFile:'-style prefix."""
    messages = [str(m[1] if isinstance(m, tuple) else m).strip() for m in getattr(exc, "messages", ()) or ()]
    messages += [str(m).strip() for m in noise]
    messages = [m for m in messages if m and "released data set" not in m]
    text = messages[0] if messages else str(exc)
    return text.split(": ", 1)[-1].splitlines()[0]
