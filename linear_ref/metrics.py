"""Step-response metrics: peak, overshoot and settling time, with the criterion spelled out."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from linear_ref.errors import ParameterError

__all__ = ["StepMetrics", "step_metrics", "step_metrics_table"]

_ZERO_FINAL = 1e-3  # |final| <= this * |peak| counts as a response that returns to zero


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one step response y(t); values in y's unit, times in t's unit [s].

    peak: the value of y farthest from its initial value y[0] (signed); peak_time: when.
    overshoot: (peak - final) / final [-] (positive when the response goes beyond its final
      value in the direction of the step), nan for a zero final value.
    settling_time: the last time |y - final| exceeds band * reference (interpolated
      between samples); the reference is |final|, or |peak| when final is zero (e.g. a
      velocity). 0 if y never leaves the band; nan if it is still outside at the end.
    criterion: the rule in words, e.g. "within 2% of final value 1".
    """

    peak: float
    peak_time: float
    overshoot: float
    settling_time: float
    final_value: float
    band: float
    criterion: str


def _check_band(band) -> float:
    if isinstance(band, bool) or not isinstance(band, numbers.Real) or not 0.0 < band < 1.0:
        raise ParameterError(f"band must be a fraction in (0, 1), e.g. 0.02 for 2%, got {band!r}")
    return float(band)


def _check_signal(t, y) -> tuple[np.ndarray, np.ndarray]:
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.size < 2 or y.shape != t.shape:
        raise ParameterError(f"t and y must be 1-D of the same length >= 2, "
                             f"got shapes {t.shape} and {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ParameterError("t and y must be finite, got nan or inf")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    return t, y


def _fmt(value: float) -> str:
    return f"{value:.4g}"


def step_metrics(t, y, *, band: float = 0.02, final_value: float | None = None) -> StepMetrics:
    """Peak, overshoot and settling time of a step response.

    Args:
      t: sample times (N,) [s], increasing.
      y: the response (N,).
      band: settling band as a fraction of the reference, in (0, 1); 0.02 is the usual 2%.
      final_value: the value y settles to, e.g. the analytic DC gain; default y[-1]. A final
        value with |final| <= 1e-3 |peak| counts as zero, and the band is then relative to
        the peak.
    """
    t, y = _check_signal(t, y)
    band = _check_band(band)
    final = float(y[-1]) if final_value is None else float(final_value)
    if not math.isfinite(final):
        raise ParameterError(f"final_value must be finite, got {final_value!r}")
    i_peak = int(np.argmax(np.abs(y - y[0])))
    peak, peak_time = float(y[i_peak]), float(t[i_peak])
    returns_to_zero = abs(final) <= _ZERO_FINAL * abs(peak)
    if returns_to_zero:
        overshoot, tolerance = math.nan, band * abs(peak)
        criterion = f"within {band:.0%} of peak {_fmt(peak)} (final value {_fmt(final)})"
    else:
        overshoot, tolerance = (peak - final) / final, band * abs(final)
        criterion = f"within {band:.0%} of final value {_fmt(final)}"

    outside = np.flatnonzero(np.abs(y - final) > tolerance)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == y.size - 1:
        settling = math.nan
        criterion = f"not settled {criterion} by t = {_fmt(t[-1])}"
    else:
        # Interpolate where |y - final| falls to the tolerance between the last sample
        # outside the band and the next one.
        k = outside[-1]
        e0, e1 = abs(y[k] - final), abs(y[k + 1] - final)
        settling = float(t[k] + (t[k + 1] - t[k]) * (e0 - tolerance) / (e0 - e1))
    return StepMetrics(peak=peak, peak_time=peak_time, overshoot=overshoot, settling_time=settling,
                       final_value=final, band=band, criterion=criterion)


def step_metrics_table(response, names: Sequence[str], *, band: float = 0.02,
                       final_values: Mapping[str, float] | None = None) -> dict[str, StepMetrics]:
    """``step_metrics`` of several columns of a Response: name -> StepMetrics.

    final_values: optional name -> final value (e.g. DC gains); missing names use y[-1].
    """
    final_values = {} if final_values is None else dict(final_values)
    return {name: step_metrics(response.t, response[name], band=band, final_value=final_values.get(name))
            for name in names}
