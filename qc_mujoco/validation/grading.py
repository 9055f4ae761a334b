"""Grading: the checks whose failure makes ``qc-mujoco validate`` exit 1, each a
:class:`Check` whose name states its bound and whose detail states what was measured."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qc_mujoco.validation.agreement import AgreementMap, agreement_summary
from qc_mujoco.validation.config import INTEGRATORS, Config
from qc_mujoco.validation.contact_convergence import ContactConvergence
from qc_mujoco.validation.convergence import Convergence
from qc_mujoco.validation.frequency import FrequencyCheck
from qc_mujoco.validation.modes import MODE_NOISE, ModeTable
from qc_mujoco.validation.runs import RunLog
from qc_mujoco.validation.sanity import STATIC_SECONDS, Sanity


@dataclass(frozen=True)
class Check:
    """One graded check: its name (with its bound), whether it passed, and the measured
    values behind it (detail)."""

    name: str
    passed: bool
    detail: str


def _cars(vehicles) -> str:
    return "/".join(v.upper() for v in vehicles)


def grade_convergence(config: Config, conv: Convergence) -> list[Check]:
    """RK4's lowest order at least config.rk4_min_order; Euler's within euler_order_range."""
    cases = f"{_cars(config.vehicles)} x {'/'.join(config.convergence_scenarios)}"
    rk4, euler = conv.order("RK4"), conv.order("Euler")
    a, b = config.euler_order_range
    return [Check(f"RK4 order of convergence >= {config.rk4_min_order:g}", bool(rk4.lowest >= config.rk4_min_order),
                  f"fitted {rk4.lowest:.2f} to {rk4.highest:.2f} over {cases}"),
            Check(f"Euler order of convergence in [{a:g}, {b:g}]", bool(a <= euler.lowest and euler.highest <= b),
                  f"fitted {euler.lowest:.3f} to {euler.highest:.3f} over {cases}")]


def grade_modes(config: Config, modes: ModeTable) -> list[Check]:
    """Per integrator that mjd_transitionFD linearises: every mode's frequency error falls
    along config.mode_check_timesteps (or is below MODE_NOISE) and is within
    config.mode_tolerance at the last."""
    out = []
    checked = config.mode_check_timesteps
    for integ in INTEGRATORS:
        if integ in modes.excluded:
            continue
        worst_last, problems = 0.0, []
        for vehicle in config.vehicles:
            rows = modes.rows_of(vehicle, integ)
            missing = [dt for dt in checked if dt not in rows]
            if missing:
                problems.append(f"{vehicle.upper()}: no linearisation at {missing}")
                continue
            errs = np.array([np.abs(rows[dt].freq_rel_error) for dt in checked])  # (timesteps x modes)
            worst_last = max(worst_last, float(errs[-1].max()))
            if errs[-1].max() > config.mode_tolerance:
                problems.append(f"{vehicle.upper()} off by {100 * errs[-1].max():.3g}% at {checked[-1] * 1e3:g} ms")
            falling = np.all((errs[1:] < errs[:-1]) | (errs[1:] < MODE_NOISE), axis=0)
            for label, ok in zip(rows[checked[0]].labels, falling):
                if not ok:
                    problems.append(f"{vehicle.upper()} {label} mode does not converge")
        steps = ", ".join(f"{dt * 1e3:g}" for dt in checked)
        detail = (f"largest frequency error {100 * worst_last:.3g}% at {checked[-1] * 1e3:g} ms; errors fall "
                  f"along {steps} ms") if not problems else "; ".join(problems)
        out.append(Check(f"modes ({integ}) converge, within {100 * config.mode_tolerance:g}% at "
                         f"{checked[-1] * 1e3:g} ms", not problems, detail))
    return out


def grade_bode(config: Config, freq: FrequencyCheck) -> Check:
    """The engine's Bode magnitude within config.bode_tolerance_db where coherent."""
    lo, hi = freq.band_hz
    name = (f"engine Bode magnitude within {config.bode_tolerance_db:g} dB "
            f"({lo:g}-{hi:g} Hz, coherence > {freq.coherence_min:g})")
    if not np.isfinite(freq.max_error_db):
        return Check(name, False, "no frequency with coherence above the threshold")
    return Check(name, bool(freq.max_error_db <= config.bode_tolerance_db),
                 f"largest {freq.max_error_db:.3g} dB ({freq.max_error_vehicle.upper()} {freq.max_error_output} at "
                 f"{freq.max_error_freq_hz:.2f} Hz), {freq.lines} lines, {freq.integrator} at "
                 f"{freq.timestep * 1e3:g} ms")


def grade_contact(config: Config, contact: ContactConvergence) -> list[Check]:
    """MuJoCo converges to the exact contact reference on config.contact_graded_case at an
    order of at least config.contact_min_order, for every car (none if the case is not run)."""
    graded = [s for s in contact.series if s.case.name == config.contact_graded_case]
    if not graded:
        return []
    order = np.array([s.fit.order for s in graded])
    ok = bool(np.all(np.nan_to_num(order, nan=-np.inf) >= config.contact_min_order))
    detail = "; ".join(f"{s.vehicle.upper()} fitted {s.fit.order:.2f}, NRMSE {100 * s.nrmse[0]:.3g}% at "
                       f"{s.timesteps[0] * 1e3:g} ms to {100 * s.nrmse[-1]:.3g}% at {s.timesteps[-1] * 1e3:g} ms"
                       for s in graded)
    return [Check(f"contact convergence order >= {config.contact_min_order:g} against the exact contact reference "
                  f"({config.contact_graded_case})", ok, detail)]


def _where(c) -> str:
    return (f"{c.vehicle.upper()}, {c.speed_m_s:g} m/s, {100 * c.depth_m:g} cm deep, "
            f"{100 * c.length_m:g} cm long")


def grade_agreement(config: Config, amap: AgreementMap) -> list[Check]:
    """The map at the pothole's default settings: every cell passes against the exact
    contact reference (displacement NRMSE within the tolerance and the flights agree) and no
    reference flight is missed; and every stops cell passes with a stop engaged in the
    exact reference (none if config.map_stops is empty)."""
    s = agreement_summary(amap)
    name = (f"agreement map at default settings ({amap.integrator} at {amap.timestep * 1e3:g} ms): every cell "
            f"within {100 * amap.tolerance:g}% against the exact contact reference, flights agree, none missed")
    detail = f"{s.passed} of {s.cells} cells pass"
    if s.failed or s.diverged:
        detail += f" ({s.failed} fail, {s.diverged} diverged)"
    if s.worst_cell is not None:
        detail += f"; worst NRMSE {100 * s.worst_cell.nrmse:.3g}% ({_where(s.worst_cell)})"
    detail += f"; {s.missed_flights} reference flight(s) missed"
    if s.max_lift_off_time_error_s is not None:
        detail += (f"; lift-off times within {1e3 * s.max_lift_off_time_error_s:.2g} ms (bound "
                   f"{1e3 * amap.flight_time_tolerance_s:.2g} ms)")
    checks = [Check(name, s.all_pass, detail)]
    if amap.stops:
        bad = [c.label for c in amap.stops
               if c.run is None or c.run.verdict != "pass" or c.run.missed_flights or not c.engaged]
        ran = [c.run for c in amap.stops if c.run is not None]
        worst = max((r.nrmse for r in ran), default=float("nan"))
        engaged = sum(1 for c in amap.stops if c.engaged)
        detail = (f"{len(amap.stops) - len(bad)} of {len(amap.stops)} cells pass, worst NRMSE {100 * worst:.3g}%; "
                  f"the reference engages a stop in {engaged}")
        checks.append(Check(f"bump and rebound stops: every stops cell within {100 * amap.tolerance:g}% against the "
                            f"exact contact reference (which has the stops too), a stop engaged", not bad,
                            detail + (f"; failing: {', '.join(bad)}" if bad else "")))
    return checks


def grade_sanity(config: Config, sane: Sanity) -> list[Check]:
    """Static drift within config.static_drift_m, tyre deflection within
    config.tyre_deflection_rtol, determinism."""
    worst = sane.worst_drift
    drift = float(np.nan_to_num(worst.drift_m, nan=np.inf))  # a NaN (blown-up run) fails
    roads = "/".join(dict.fromkeys(d.road for d in sane.static_drift))
    integrators = len(dict.fromkeys(d.integrator for d in sane.static_drift))
    checks = [Check(f"static equilibrium: no mass moves > {config.static_drift_m:g} m in {STATIC_SECONDS:g} s",
                    bool(drift <= config.static_drift_m),
                    f"largest {drift:.2g} m ({worst.vehicle} {worst.road} {worst.integrator}), "
                    f"{len(sane.static_drift)} runs: {_cars(config.vehicles)} x {roads} x {integrators} integrators")]
    checks.append(Check(f"static tyre deflection within {100 * config.tyre_deflection_rtol:g}% of weight / k_tyre",
                        bool(all(abs(d.rel_error) <= config.tyre_deflection_rtol for d in sane.tyre_deflection)),
                        ", ".join(f"{d.vehicle.upper()} {1e3 * d.measured_m:.3f} mm vs {1e3 * d.expected_m:.3f} mm "
                                  f"({100 * d.rel_error:+.3f}%)" for d in sane.tyre_deflection)))
    checks.append(Check("determinism: same run, same numbers, bit for bit", sane.deterministic,
                        sane.determinism_detail))
    return checks


def grade_warnings(log: RunLog) -> Check:
    """No MuJoCo warning (and no divergence) in any run of the matrix."""
    warned = ", ".join(f"{k}: {v}" for k, v in list(log.warned.items())[:3])
    return Check("no MuJoCo warnings", not log.warned,
                 f"none in {log.count} runs" if not log.warned
                 else f"{len(log.warned)} of {log.count} runs warned, e.g. {warned}")
