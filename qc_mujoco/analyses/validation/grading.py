"""The checks whose failure makes ``qc-mujoco validate`` exit 1, each a :class:`Check`
keeping its value and bound as numbers, rendered by one template (``Check.detail``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qc_mujoco.fileio.jsonable import json_field
from qc_mujoco.fileio.formatting import fmt, milliseconds, percent, quantity
from qc_mujoco.analyses.validation.agreement import AgreementMap, agreement_summary
from qc_mujoco.analyses.validation.config import INTEGRATORS, Config, RunLog
from qc_mujoco.analyses.validation.convergence import ContactConvergence, Convergence
from qc_mujoco.analyses.validation.linear import MODE_NOISE, FrequencyCheck, ModeTable
from qc_mujoco.analyses.validation.sanity import STATIC_SECONDS, Sanity


@dataclass(frozen=True)
class Check:
    """One graded check. measures: the words leading the detail ("fitted", "largest"; empty
    where the value leads). value: in ``unit`` (a fraction for "%"), or (lowest, highest);
    bound: a number or (low, high) for "in"; comparison: ">=", "<=", "in", "==" or "" (no
    number); passed may ask more than the comparison, as the name says. spec formats the
    value; context follows it in the detail. Not in JSON: spec, context."""

    name: str
    passed: bool
    measures: str
    value: float | tuple | None
    bound: float | tuple | None
    comparison: str
    unit: str = ""
    spec: str = json_field(omit=True, default=".3g")
    context: str = json_field(omit=True, default="")

    JSON_EXTRA = ("detail",)

    @property
    def detail(self) -> str:
        """Measures, the value in its unit ("low to high"), the context: "fitted 4.01 to 4.01 over ..."."""
        values = () if self.value is None else self.value if isinstance(self.value, tuple) else (self.value,)
        shown = " to ".join(quantity(x, self.unit, self.spec) for x in values)
        return " ".join(part for part in (self.measures, shown) if part) + self.context


def _cars(vehicles) -> str:
    return "/".join(v.upper() for v in vehicles)


def grade_convergence(config: Config, conv: Convergence) -> list[Check]:
    """RK4's lowest order at least config.rk4_min_order; Euler's within euler_order_range."""
    over = f" over {_cars(config.vehicles)} x {'/'.join(config.convergence_scenarios)}"
    rk4, euler = ({o.integrator: o for o in conv.orders}[i] for i in ("RK4", "Euler"))
    a, b = config.euler_order_range
    return [Check(f"RK4 order of convergence >= {fmt(config.rk4_min_order, 'g')}",
                  bool(rk4.lowest >= config.rk4_min_order), "fitted", (rk4.lowest, rk4.highest),
                  config.rk4_min_order, ">=", spec=".2f", context=over),
            Check(f"Euler order of convergence in [{fmt(a, 'g')}, {fmt(b, 'g')}]",
                  bool(a <= euler.lowest and euler.highest <= b), "fitted", (euler.lowest, euler.highest),
                  (a, b), "in", spec=".3f", context=over)]


def grade_modes(config: Config, modes: ModeTable) -> list[Check]:
    """Per integrator mjd_transitionFD linearises: every mode's frequency error falls along
    config.mode_check_timesteps (or is below MODE_NOISE), within mode_tolerance at the last."""
    out, checked = [], config.mode_check_timesteps
    last = milliseconds(checked[-1], "g")
    for integ in INTEGRATORS:
        if integ in modes.excluded:
            continue
        worst_last, problems = 0.0, []
        for vehicle in config.vehicles:
            rows = modes.rows_of(vehicle, integ)
            if missing := [dt for dt in checked if dt not in rows]:
                problems.append(f"{vehicle.upper()}: no linearisation at {missing}")
                continue
            errs = np.array([np.abs(rows[dt].freq_rel_error) for dt in checked])  # (timesteps x modes)
            worst_last = max(worst_last, float(errs[-1].max()))
            if errs[-1].max() > config.mode_tolerance:
                problems.append(f"{vehicle.upper()} off by {percent(errs[-1].max(), '.3g')} at {last}")
            falling = np.all((errs[1:] < errs[:-1]) | (errs[1:] < MODE_NOISE), axis=0)
            problems += [f"{vehicle.upper()} {label} mode does not converge"
                         for label, ok in zip(rows[checked[0]].labels, falling) if not ok]
        steps = ", ".join(fmt(1e3 * dt, "g") for dt in checked)
        context = f" at {last}; " + ("; ".join(problems) if problems else f"errors fall along {steps} ms")
        out.append(Check(f"modes ({integ}) converge, within {percent(config.mode_tolerance, 'g')} at {last}",
                         not problems, "largest frequency error", worst_last, config.mode_tolerance, "<=", "%",
                         context=context))
    return out


def grade_bode(config: Config, freq: FrequencyCheck) -> Check:
    """The engine's Bode magnitude within config.bode_tolerance_db where coherent."""
    lo, hi = freq.band_hz
    name = (f"engine Bode magnitude within {quantity(config.bode_tolerance_db, 'dB', 'g')} "
            f"({fmt(lo, 'g')}-{quantity(hi, 'Hz', 'g')}, coherence > {fmt(freq.coherence_min, 'g')})")
    if not np.isfinite(freq.max_error_db):
        return Check(name, False, "no frequency with coherence above the threshold", None,
                     config.bode_tolerance_db, "<=", "dB")
    return Check(name, bool(freq.max_error_db <= config.bode_tolerance_db), "largest", freq.max_error_db,
                 config.bode_tolerance_db, "<=", "dB",
                 context=f" ({freq.max_error_vehicle.upper()} {freq.max_error_output} at "
                         f"{quantity(freq.max_error_freq_hz, 'Hz', '.2f')}), {freq.lines} lines, {freq.integrator} "
                         f"at {milliseconds(freq.timestep, 'g')}")


def grade_contact(config: Config, contact: ContactConvergence) -> list[Check]:
    """Every car's order on config.contact_graded_case at least contact_min_order (none if not run)."""
    graded = [s for s in contact.series if s.case.name == config.contact_graded_case]
    if not graded:
        return []
    order = np.array([s.fit.order for s in graded])
    ok = bool(np.all(np.nan_to_num(order, nan=-np.inf) >= config.contact_min_order))
    nrmse = ", ".join(f"{s.vehicle.upper()} {percent(s.nrmse[0], '.3g')} at {milliseconds(s.timesteps[0], 'g')} to "
                      f"{percent(s.nrmse[-1], '.3g')} at {milliseconds(s.timesteps[-1], 'g')}" for s in graded)
    return [Check(f"contact convergence order >= {fmt(config.contact_min_order, 'g')} against the exact contact "
                  f"reference ({config.contact_graded_case})", ok, "fitted", (float(order.min()), float(order.max())),
                  config.contact_min_order, ">=", spec=".2f",
                  context=f" over {_cars(s.vehicle for s in graded)}; NRMSE {nrmse}")]


def cell_words(c) -> str:
    """Where a map cell is: "CAR, speed, depth deep, length long"."""
    return (f"{c.vehicle.upper()}, {quantity(c.speed_m_s, 'm/s', 'g')}, {quantity(c.depth_m, 'cm', 'g')} deep, "
            f"{quantity(c.length_m, 'cm', 'g')} long")


def grade_agreement(config: Config, amap: AgreementMap) -> list[Check]:
    """Every map cell passes (NRMSE and flights) with no reference flight missed; every stops
    cell passes with a stop engaged in the exact reference."""
    s = agreement_summary(amap)
    tolerance = percent(amap.tolerance, "g")
    name = (f"agreement map at default settings ({amap.integrator} at {map_steps(amap)}): every "
            f"cell within {tolerance} against the exact contact reference, flights agree, none missed")
    context = f" of {s.cells} cells pass"
    if s.failed or s.diverged:
        context += f" ({s.failed} fail, {s.diverged} diverged)"
    if s.worst_cell is not None:
        context += f"; worst NRMSE {percent(s.worst_cell.nrmse, '.3g')} ({cell_words(s.worst_cell)})"
    context += f"; {s.missed_flights} reference flight(s) missed"
    if s.max_lift_off_time_error_s is not None:
        context += (f"; lift-off times within {milliseconds(s.max_lift_off_time_error_s, '.2g')} (bound "
                    f"{milliseconds(amap.flight_time_tolerance_s, '.2g')})")
    checks = [Check(name, s.all_pass, "", s.passed, s.cells, "==", spec="d", context=context)]
    if amap.stops:
        bad = [c.label for c in amap.stops
               if c.run is None or c.run.verdict != "pass" or c.run.missed_flights or not c.engaged]
        ran = [c.run for c in amap.stops if c.run is not None]
        worst = max((r.nrmse for r in ran), default=float("nan"))
        engaged = sum(1 for c in amap.stops if c.engaged)
        context = (f" of {len(amap.stops)} cells pass, worst NRMSE {percent(worst, '.3g')}; the reference engages a "
                   f"stop in {engaged}" + (f"; failing: {', '.join(bad)}" if bad else ""))
        checks.append(Check(f"bump and rebound stops: every stops cell within {tolerance} against the exact contact "
                            f"reference (which has the stops too), a stop engaged", not bad, "",
                            len(amap.stops) - len(bad), len(amap.stops), "==", spec="d", context=context))
    return checks


def grade_sanity(config: Config, sane: Sanity) -> list[Check]:
    """Static drift, static tyre deflection, determinism."""
    worst = max(sane.static_drift, key=lambda d: np.nan_to_num(d.drift_m, nan=np.inf))
    drift = float(np.nan_to_num(worst.drift_m, nan=np.inf))  # a NaN (blown-up run) fails: infinitely far
    roads = "/".join(dict.fromkeys(d.road for d in sane.static_drift))
    integrators = len(dict.fromkeys(d.integrator for d in sane.static_drift))
    deflection = max(abs(d.rel_error) for d in sane.tyre_deflection)
    return [
        Check(f"static equilibrium: no mass moves > {quantity(config.static_drift_m, 'm', 'g')} in "
              f"{quantity(STATIC_SECONDS, 's', 'g')}", bool(drift <= config.static_drift_m), "largest", drift,
              config.static_drift_m, "<=", "m", spec=".2g",
              context=f" ({worst.vehicle} {worst.road} {worst.integrator}), {len(sane.static_drift)} runs: "
                      f"{_cars(config.vehicles)} x {roads} x {integrators} integrators"),
        Check(f"static tyre deflection within {percent(config.tyre_deflection_rtol, 'g')} of weight / k_tyre",
              bool(deflection <= config.tyre_deflection_rtol), "largest error", deflection,
              config.tyre_deflection_rtol, "<=", "%", spec=".3f",
              context=": " + ", ".join(f"{d.vehicle.upper()} {quantity(d.measured_m, 'mm', '.3f')} vs "
                                       f"{quantity(d.expected_m, 'mm', '.3f')} ({percent(d.rel_error, '+.3f')})"
                                       for d in sane.tyre_deflection)),
        Check("determinism: same run, same numbers, bit for bit", sane.deterministic, sane.determinism_detail,
              None, None, ""),
    ]


def grade_warnings(log: RunLog) -> Check:
    """No MuJoCo warning (and no divergence) in any run of the matrix."""
    warned = ", ".join(f"{k}: {v}" for k, v in list(log.warned.items())[:3])
    return Check("no MuJoCo warnings", not log.warned, "", len(log.warned), 0, "==", spec="d",
                 context=f" of {log.count} runs warned" + (f", e.g. {warned}" if log.warned else ""))


def map_steps(amap) -> str:
    """The map's MuJoCo steps, "0.0625-1 ms" (each cell at its scenario's default)."""
    lo, hi = amap.timestep_range
    return milliseconds(lo, "g") if lo == hi else f"{fmt(lo * 1e3, 'g')}-{milliseconds(hi, 'g')}"
