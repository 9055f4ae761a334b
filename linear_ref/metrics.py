"""Step-response metrics: peak, overshoot and settling time, with the criterion spelled out."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from linear_ref.errors import ParameterError
from linear_ref.params import is_real_number

__all__ = ["StepMetrics", "step_metrics", "step_metrics_table"]

_ZERO_FINAL = 1e-3  # |final| <= this * |peak| counts as a response that returns to zero


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one step response y(t); values in y's unit, times [s]."""

    peak: float  # the value farthest from y[0], signed
    peak_time: float
    overshoot: float  # (peak - final) / final; nan for a zero final value
    # The last time |y - final| exceeds band * (|final|, or |peak| for a zero final: a velocity),
    # interpolated; 0 if y never leaves the band, nan if it is still outside at the end.
    settling_time: float
    final_value: float
    band: float
    criterion: str  # the rule in words, e.g. "within 2% of final value 1"


def step_metrics(t, y, *, band: float = 0.02, final_value: float | None = None) -> StepMetrics:
    """StepMetrics of y (N,) on increasing t (N,) [s]; band: a fraction in (0, 1) (0.02: 2%);
    final_value: e.g. the analytic DC gain, default y[-1]; |final| <= 1e-3 |peak| counts as zero."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.size < 2 or y.shape != t.shape:
        raise ParameterError(f"t and y must be 1-D of the same length >= 2, "
                             f"got shapes {t.shape} and {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ParameterError("t and y must be finite, got nan or inf")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    if not is_real_number(band) or not 0.0 < band < 1.0:
        raise ParameterError(f"band must be a fraction in (0, 1), e.g. 0.02 for 2%, got {band!r}")
    band = float(band)
    final = float(y[-1]) if final_value is None else float(final_value)
    if not math.isfinite(final):
        raise ParameterError(f"final_value must be finite, got {final_value!r}")
    i_peak = int(np.argmax(np.abs(y - y[0])))
    peak, peak_time = float(y[i_peak]), float(t[i_peak])
    if abs(final) <= _ZERO_FINAL * abs(peak):
        overshoot, tolerance = math.nan, band * abs(peak)
        criterion = f"within {band:.0%} of peak {peak:.4g} (final value {final:.4g})"
    else:
        overshoot, tolerance = (peak - final) / final, band * abs(final)
        criterion = f"within {band:.0%} of final value {final:.4g}"
    outside = np.flatnonzero(np.abs(y - final) > tolerance)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == y.size - 1:
        settling = math.nan
        criterion = f"not settled {criterion} by t = {t[-1]:.4g}"
    else:  # where |y - final| falls to the tolerance after the last sample outside
        k = outside[-1]
        e0, e1 = abs(y[k] - final), abs(y[k + 1] - final)
        settling = float(t[k] + (t[k + 1] - t[k]) * (e0 - tolerance) / (e0 - e1))
    return StepMetrics(peak=peak, peak_time=peak_time, overshoot=overshoot, settling_time=settling,
                       final_value=final, band=band, criterion=criterion)


def step_metrics_table(response, names: Sequence[str], *, band: float = 0.02,
                       final_values: Mapping[str, float] | None = None) -> dict[str, StepMetrics]:
    """name -> step_metrics of that column of a Response; final_values: name -> final (else y[-1])."""
    final_values = {} if final_values is None else dict(final_values)
    return {name: step_metrics(response.t, response[name], band=band, final_value=final_values.get(name))
            for name in names}
