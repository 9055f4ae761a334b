"""Argument types for the Python API and what it calls: a number is a real (int, float, numpy
real), never a bool or a str; a whole number an int or numpy integer; a name a str from a list;
a path a str or os.PathLike. Each check raises a one-line QcError naming the argument, what is
allowed and what arrived, and returns the value in its canonical type.
"""

from __future__ import annotations

import math
import numbers
import os

from qc_mujoco.errors import QcError, UnknownNameError

__all__ = ["is_real", "real", "number", "whole", "name", "path", "describe"]


def is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def describe(value) -> str:
    """``value`` as a message shows it: repr, with its type for what is not a plain number."""
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return text if is_real(value) else f"{text} ({type(value).__name__})"


def real(arg: str, value, unit: str = "") -> float:
    if not is_real(value):
        unit_s = f" [{unit}]" if unit else ""
        raise QcError(f"{arg} must be a number{unit_s} (int or float, not bool or str), got {describe(value)}")
    return float(value)


def number(name: str, value, unit: str, *, lo: float | None = None, hi: float | None = None,
           nonzero: bool = False, lo_open: bool = True, floor: float | None = None) -> float:
    """``value`` as a finite float in (``lo``, ``hi``], non-zero, at least ``floor``, as asked."""
    value = real(name, value, unit)
    bad = not math.isfinite(value) or (nonzero and value == 0.0)
    if lo is not None:
        bad |= value <= lo if lo_open else value < lo
    if hi is not None:
        bad |= value > hi
    if bad:
        lo_s = "" if lo is None else (f"> {lo:g}" if lo_open else f">= {lo:g}")
        hi_s = "" if hi is None else f"<= {hi:g}"
        allowed = " and ".join(s for s in (lo_s, hi_s, "non-zero" if nonzero else "") if s) or "finite"
        raise QcError(f"{name} must be a finite number {allowed} {unit}, got {value:g}")
    if floor is not None and abs(value) < floor:
        raise QcError(f"{name} must be at least {floor:g} {unit} in magnitude, got {value:g}: below that the "
                      f"error measured is round-off over round-off")
    return value


def whole(arg: str, value, *, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int (int or numpy integer, not bool) within [lo, hi], or QcError."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    ok = ok and (lo is None or value >= lo) and (hi is None or value <= hi)
    if not ok:
        bounds = " and ".join(s for s in ("" if lo is None else f">= {lo}", "" if hi is None else f"<= {hi}") if s)
        raise QcError(f"{arg} must be a whole number{' ' + bounds if bounds else ''} (int, not bool, float or "
                      f"str), got {describe(value)}")
    return int(value)


def name(kind: str, value, allowed) -> str:
    """``value`` if a str among ``allowed``; else an UnknownNameError listing them."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise UnknownNameError(kind, value, allowed)
    return value


def path(arg: str, value) -> str | os.PathLike:
    if not isinstance(value, (str, os.PathLike)):
        raise QcError(f"{arg} must be a file path (str or os.PathLike), got {describe(value)}")
    return value

