"""Numbers in report text: the one formatter and the shapes every report prints (quantities in a
unit, percentages, pairs, ranges, ratios); a missing or non-finite number prints as MISSING."""

from __future__ import annotations

import math

import numpy as np

MISSING = "-"  # what a missing or non-finite number prints as


def fmt(x, spec: str = ".3g") -> str:
    """``x`` formatted by ``spec``; MISSING for None, nan and inf."""
    if x is None or (isinstance(x, (float, np.floating)) and not math.isfinite(x)):
        return MISSING
    return format(x, spec)


def pair(a, b, spec: str = ".3f") -> str:
    return f"{fmt(a, spec)} / {fmt(b, spec)}"


def span(values, spec: str = ".3f") -> str:
    """"min-max" of ``values`` by fmt; MISSING for none."""
    values = np.asarray(values, dtype=float)
    return MISSING if values.size == 0 else f"{fmt(values.min(), spec)}-{fmt(values.max(), spec)}"


def ratio(a: float, b: float, spec: str = ".3g") -> str:
    """a / b by fmt; MISSING where b is 0 or either is not finite."""
    if b == 0 or not (math.isfinite(a) and math.isfinite(b)):
        return MISSING
    return fmt(a / b, spec)


# Units a quantity may be printed in, by their factor from the SI unit it is kept in
# (fractions for "%", seconds for "ms", metres for "mm", "cm" and "um").
SCALES = {"%": 100.0, "ms": 1e3, "mm": 1e3, "cm": 100.0, "um": 1e6}


def quantity(x, unit: str = "", spec: str = ".3g") -> str:
    """``x``, kept in SI units, printed in ``unit`` by fmt: quantity(0.0728, "mm", ".1f") ==
    "72.8 mm", quantity(0.02, "%", "g") == "2%" (no space before "%"), a unit not in SCALES
    as it is ("dB", "m"), none for ""; MISSING for None, nan and inf."""
    if x is None or not math.isfinite(x):
        return MISSING
    text = fmt(SCALES[unit] * x if unit in SCALES else x, spec)
    return text + unit if unit in ("", "%") else f"{text} {unit}"


def percent(fraction: float, spec: str = ".0f") -> str:
    """A fraction as a percentage: percent(0.02) == "2%", percent(0.0123, "+.3g") == "+1.23%"."""
    return quantity(fraction, "%", spec)


def milliseconds(seconds: float, spec: str = ".2f") -> str:
    """Seconds as milliseconds: milliseconds(0.0005) == "0.50 ms"."""
    return quantity(seconds, "ms", spec)


def nan_to_zero(x: float) -> float:
    """0 for None and nan, else x (an NRMSE of a flat channel counts as no error in maxima)."""
    return 0.0 if x is None or math.isnan(x) else x
