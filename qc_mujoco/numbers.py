"""Numbers in report text: one formatter, and the few shapes the reports print (pairs,
ranges, ratios, percentages, milliseconds), used by the run table, the findings, the paper
and the validation reports alike. A missing or non-finite number prints as MISSING."""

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
    """"a / b", each by fmt."""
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


def percent(fraction: float, spec: str = ".0f") -> str:
    """A fraction as a percentage: percent(0.02) == "2%"; MISSING for None, nan and inf."""
    if fraction is None or not math.isfinite(fraction):
        return MISSING
    return f"{fmt(100.0 * fraction, spec)}%"


def milliseconds(seconds: float, spec: str = ".2f") -> str:
    """Seconds as milliseconds: milliseconds(0.0005) == "0.50 ms"; MISSING for None and nan."""
    if seconds is None or not math.isfinite(seconds):
        return MISSING
    return f"{fmt(1000.0 * seconds, spec)} ms"


def nan_to_zero(x: float) -> float:
    """0 for None and nan, else x (an NRMSE of a flat channel counts as no error in maxima)."""
    return 0.0 if x is None or math.isnan(x) else x
