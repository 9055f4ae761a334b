"""The time series of a recording: one entity per channel, as Rerun's own convention logs series.

``plots/<channel>`` (each of compare.CHANNEL_UNITS the run has) holds Rerun's ``Scalars``
archetype, three instances a row in float64: the series ``reference``, ``engine`` and
``error`` (engine - reference, worked out in float64), named, coloured and sized by a
static ``SeriesLines`` on the entity (entities.SERIES_STYLE): Rerun's default views plot
them as named time series without the shipped blueprint, and any reader of the file finds
Rerun's own component (``Scalars:scalars``, float64), not a custom one. ``plots/road_input`` holds ``road`` (the road given to the reference)
and ``tread`` (the engine's tread) [m]; terrain runs' ``plots/tyre_load`` holds
``reference`` (static + dynamic tyre force; negative where a linear tyre would pull) and
``engine`` (the contact force) [N]. The reference comes first: a plot draws an entity's
series in instance order, so the engine is drawn over it. Every entity has a row on every
sample, on the ``sim_time`` timeline (row k is sample k; the ``step`` timeline is the 3D
scene's, whose rows are thinned). The plots show the series they need (layout.py).

Sizes (the budget: 10 MB per 10,000 samples). Rerun's overhead is ~14 bytes per row per
entity (row id, sim_time, list offsets) whatever the row holds, and float64 noise does not
compress. Measured on a 10 s pothole at 1 kHz: these series take 4.8 MB, one entity per
series (``plots/<channel>/engine``, ``.../reference``, ``errors/<channel>``) 8.4 MB.

Runs whose reference knows its own flights (``result.reference.flights``, each with
``lift_off_s`` and ``landing_s``) also get ``plots/airborne``: the series ``reference``
and ``engine``, 1 while airborne and 0 on the road, as steps at the instants they change
(drawn as steps, StepAfter, with no two rows averaged into one point).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from qc_mujoco.grading.compare import CHANNEL_UNITS
from qc_mujoco.recording.entities import (AIRBORNE_PLOT, ENGINE, ERROR, REFERENCE, ROAD_FIELD, ROAD_INPUT,
                                          SERIES_STYLE, STEP, TIME, TREAD_FIELD, TYRE_LOAD, plot_path)

__all__ = ["airborne_steps", "changes", "channels", "indexes", "log_series", "on_road", "reference_flights",
           "series_columns", "series_lines"]


def channels(result) -> list[str]:
    """The channels both the engine and the reference have, in CHANNEL_UNITS order."""
    return [n for n in CHANNEL_UNITS if n in result.engine.channels and n in result.reference]


def series_columns(result) -> dict[str, dict[str, np.ndarray]]:
    """Every recorded series, {entity path: {series: (N,) float64}}, entities in the order
    logged and series in instance order (entities.CHANNEL_SERIES and the others):
    ``plots/<channel>`` {reference, engine, error}, ``plots/road_input`` {road, tread} [m],
    terrain runs ``plots/tyre_load`` {reference, engine} [N]."""
    eng, ref = result.engine.channels, result.reference
    out = {}
    for name in channels(result):
        e, r = np.asarray(eng[name], dtype=np.float64), np.asarray(ref[name], dtype=np.float64)
        out[plot_path(name)] = {REFERENCE: r, ENGINE: e, ERROR: e - r}
    out[plot_path(ROAD_INPUT)] = {ROAD_FIELD: np.asarray(result.road, dtype=np.float64),
                                  TREAD_FIELD: np.asarray(result.engine.tread_disp, dtype=np.float64)}
    if not result.scenario.kinematic:
        # The road's load on the tyre: the reference's static + dynamic tyre force (it goes
        # negative where a linear tyre would pull) against the engine's contact force.
        out[plot_path(TYRE_LOAD)] = {
            REFERENCE: result.params.static_tyre_load + np.asarray(ref["tyre_force"], np.float64),
            ENGINE: np.asarray(result.engine.contact_force, dtype=np.float64)}
    return out


def indexes(t: np.ndarray, steps: np.ndarray | None = None) -> list[rr.TimeColumn]:
    """The ``sim_time`` timeline at the times ``t`` [s] (n,), and the ``step`` timeline
    at the sample indices ``steps`` (n,) where given."""
    # Whole nanoseconds, rounded: Rerun's own float conversion truncates (3 ms -> 2999999 ns).
    ns = np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64).astype("timedelta64[ns]")
    out = [rr.TimeColumn(TIME, duration=ns)]
    if steps is not None:
        out.append(rr.TimeColumn(STEP, sequence=np.asarray(steps, dtype=np.int64)))
    return out


def series_lines(names, **style) -> rr.SeriesLines:
    """The static ``SeriesLines`` of an entity whose instances are the series ``names``:
    each named, with its colour and width from entities.SERIES_STYLE; ``style``: more
    of SeriesLines' arguments (interpolation_mode, aggregation_policy)."""
    return rr.SeriesLines(names=list(names), colors=[SERIES_STYLE[n][0] for n in names],
                          widths=[SERIES_STYLE[n][1] for n in names], **style)


def _send(rec, path: str, idx, series: dict[str, np.ndarray], **style) -> None:
    """``series`` (each (n,) float64) as the instances of Scalars rows at ``idx``."""
    rec.log(path, series_lines(series, **style), static=True, strict=True)
    values = np.stack([np.asarray(v, dtype=np.float64) for v in series.values()], axis=1)  # (n, len(series))
    rec.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=values), strict=True)


def log_series(rec, result) -> None:
    """Log every series of :func:`series_columns` (and ``plots/airborne``), one entity
    after the other."""
    t = np.asarray(result.t, dtype=np.float64)
    idx = indexes(t)  # sim_time only: a row per sample, so the row is the step
    for path, series in series_columns(result).items():
        _send(rec, path, idx, series)
    steps = airborne_steps(result)
    if steps is not None:
        times, _, series = steps
        _send(rec, plot_path(AIRBORNE_PLOT), indexes(times), series, interpolation_mode="StepAfter",
              aggregation_policy="Off")


def reference_flights(result):
    """The exact reference's flights (objects with ``lift_off_s``, ``landing_s`` [s]), or
    None where the reference does not give them (kinematic runs, older results)."""
    flights = getattr(result.reference, "flights", None)
    return None if flights is None else tuple(flights)


def changes(state: np.ndarray, *, first: bool = False) -> np.ndarray:
    """Indices k >= 1 where ``state`` (n,) differs from state[k - 1] (with 0 first if ``first``)."""
    state = np.asarray(state)
    found = np.flatnonzero(state[1:] != state[:-1]) + 1
    return np.concatenate([[0], found]) if first and state.size else found


def on_road(result) -> np.ndarray:
    """(N,) bool: the engine's tyre on the road as the grading reads it, its massless-tyre
    equivalent not above the road (RunResult.gap <= 0), not the ringing tread's contact flag.
    The plot and the 3D scene's AIRBORNE label both follow it."""
    return np.asarray(result.gap) <= 0.0


def airborne_steps(result):
    """``plots/airborne`` as steps, or None where neither side flies (or the reference
    gives no flights: kinematic runs): (times [s] (m,),
    sample rows (m,), {"reference": (m,), "engine": (m,)}), a row at the first sample, at
    each instant where either side lands or leaves (the state from then on: the plot draws
    them as steps, StepAfter) and at the last sample. The engine is airborne where its
    massless-tyre equivalent is above the road (RunResult.gap > 0, what the flights are graded
    on); the reference from each flight's lift-off up to its landing."""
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
    ref = np.zeros(times.size)
    for f in flights:
        ref[(times >= f.lift_off_s) & (times < (np.inf if f.landing_s is None else f.landing_s))] = 1.0
    return times, rows, {REFERENCE: ref, ENGINE: (~touching[rows]).astype(np.float64)}
