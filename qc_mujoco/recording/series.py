"""A recording's time series: ``plots/<channel>`` float64 ``Scalars``, instances ``reference``,
``engine``, ``error`` (styled by a static ``SeriesLines``); ``plots/road_input`` ``road`` and ``tread``
[m]; ``plots/tyre_load`` [N]; ``plots/airborne`` (1 while airborne). Row k is sample k on ``sim_time``.
A 10 s pothole at 1 kHz: 4.8 MB; one entity per series took 8.4 MB (~14 bytes per row per entity).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from qc_mujoco.grading.compare import CHANNEL_UNITS
from qc_mujoco.recording.entities import (AIRBORNE_PLOT, ENGINE, ERROR, REFERENCE, ROAD_FIELD, ROAD_INPUT,
                                          SERIES_STYLE, STEP, TIME, TREAD_FIELD, TYRE_LOAD, plot_path)

__all__ = ["airborne_steps", "changes", "channels", "indexes", "log_series", "on_road", "reference_airborne",
           "reference_flights", "series_columns"]


def channels(result) -> list[str]:
    """The channels both the engine and the reference have, in CHANNEL_UNITS order."""
    return [n for n in CHANNEL_UNITS if n in result.engine.channels and n in result.reference]


def series_columns(result) -> dict[str, dict[str, np.ndarray]]:
    """{entity path: {series: (N,) float64}}, in the order logged."""
    eng, ref = result.engine.channels, result.reference
    out = {}
    for name in channels(result):
        e, r = np.asarray(eng[name], dtype=np.float64), np.asarray(ref[name], dtype=np.float64)
        out[plot_path(name)] = {REFERENCE: r, ENGINE: e, ERROR: e - r}
    out[plot_path(ROAD_INPUT)] = {ROAD_FIELD: np.asarray(result.road, dtype=np.float64),
                                  TREAD_FIELD: np.asarray(result.engine.tread_disp, dtype=np.float64)}
    if not result.scenario.kinematic:
        # The reference goes negative where a linear tyre would pull.
        out[plot_path(TYRE_LOAD)] = {
            REFERENCE: result.params.static_tyre_load + np.asarray(ref["tyre_force"], np.float64),
            ENGINE: np.asarray(result.engine.contact_force, dtype=np.float64)}
    return out


def indexes(t: np.ndarray, steps: np.ndarray | None = None) -> list[rr.TimeColumn]:
    """The ``sim_time`` timeline at ``t`` [s] (n,), and ``step`` at sample indices ``steps``."""
    # Whole nanoseconds, rounded: Rerun's own float conversion truncates (3 ms -> 2999999 ns).
    ns = np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64).astype("timedelta64[ns]")
    out = [rr.TimeColumn(TIME, duration=ns)]
    if steps is not None:
        out.append(rr.TimeColumn(STEP, sequence=np.asarray(steps, dtype=np.int64)))
    return out


def _send(rec, path: str, idx, series: dict[str, np.ndarray], **style) -> None:
    """``series`` (each (n,)) as Scalars instances at ``idx``, named and styled by SeriesLines."""
    lines = rr.SeriesLines(names=list(series), colors=[SERIES_STYLE[n][0] for n in series],
                           widths=[SERIES_STYLE[n][1] for n in series], **style)
    rec.log(path, lines, static=True, strict=True)
    values = np.stack([np.asarray(v, dtype=np.float64) for v in series.values()], axis=1)  # (n, len(series))
    rec.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=values), strict=True)


def log_series(rec, result) -> None:
    idx = indexes(result.t)  # sim_time only: a row per sample, so the row is the step
    for path, series in series_columns(result).items():
        _send(rec, path, idx, series)
    steps = airborne_steps(result)
    if steps is not None:
        times, _, series = steps
        _send(rec, plot_path(AIRBORNE_PLOT), indexes(times), series, interpolation_mode="StepAfter",
              aggregation_policy="Off")


def reference_flights(result):
    """The exact reference's flights (``lift_off_s``, ``landing_s`` [s]), or None (kinematic runs)."""
    flights = getattr(result.reference, "flights", None)
    return None if flights is None else tuple(flights)


def reference_airborne(flights, times: np.ndarray) -> np.ndarray:
    """(m,) bool at ``times`` [s] (m,): from each lift-off up to its landing."""
    air = np.zeros(times.size, dtype=bool)
    for f in flights:
        air |= (times >= f.lift_off_s) & (times < (np.inf if f.landing_s is None else f.landing_s))
    return air


def changes(state: np.ndarray, *, first: bool = False) -> np.ndarray:
    """Indices k >= 1 where ``state`` (n,) differs from state[k - 1] (with 0 first if ``first``)."""
    state = np.asarray(state)
    found = np.flatnonzero(state[1:] != state[:-1]) + 1
    return np.concatenate([[0], found]) if first and state.size else found


def on_road(result) -> np.ndarray:
    """(N,) bool: the engine's tyre on the road as graded (gap <= 0), not the ringing tread's flag."""
    return np.asarray(result.gap) <= 0.0


def airborne_steps(result):
    """``plots/airborne``: (times [s], sample rows, {series: values}), each (m,), or None (no flight)."""
    flights = reference_flights(result)
    touching = on_road(result)
    if flights is None or (not flights and touching.all()):
        return None
    t = np.asarray(result.t, dtype=np.float64)
    engine_changes = t[changes(touching)]
    ref_changes = [float(x) for f in flights for x in (f.lift_off_s, f.landing_s) if x is not None]
    times = np.unique(np.concatenate([[t[0], t[-1]], engine_changes, np.asarray(ref_changes, dtype=np.float64)]))
    times = times[(times >= t[0]) & (times <= t[-1])]
    rows = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 1)  # the last sample at or before
    return times, rows, {REFERENCE: reference_airborne(flights, times).astype(np.float64),
                         ENGINE: (~touching[rows]).astype(np.float64)}
