"""``qc-mujoco linear``: modes and road-step metrics of the exact linear reference."""

from __future__ import annotations

import argparse
import json

import numpy as np

import linear_ref
from linear_ref import PRESETS, final_values, modes, step_metrics_table, step_response
from qc_mujoco.fileio.formatting import fmt
from qc_mujoco.fileio.jsonable import to_json

DURATION = 5.0  # [s] long enough for every Table 2 response to settle to 2% (slowest ~1.1 s)
TIMESTEP = 1e-3  # [s] 1 ms, as the brief's MuJoCo runs; the reference is exact at any step
AMPLITUDE = 1.0  # [m] a unit road step: responses per metre of step, as the paper plots them
BAND = 0.02  # the usual 2% settling band (the paper does not state its criterion)
STEP_OUTPUTS = {"seat_disp": "m", "body_disp": "m", "wheel_disp": "m", "seat_vel": "m/s", "body_vel": "m/s",
                "wheel_vel": "m/s", "seat_acc": "m/s^2"}  # reported, units per metre of road step


def register(add_parser) -> None:
    parser = add_parser(
        description="Print the vibration modes and the response metrics to a unit (1 m) road "
                    f"step of the linear quarter car: {DURATION:g} s at {TIMESTEP * 1e3:g} ms, "
                    f"settling within {BAND:.0%}, Table 2 parameters.")
    parser.add_argument("--vehicle", choices=("ice", "ev", "both"), default="both",
                        help="which Table 2 car (default: both)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    parser.set_defaults(func=run)


def _analyse(params: linear_ref.QuarterCarParams) -> dict:
    """Modes and step metrics of one car, as plain JSON-ready values (nan kept as float)."""
    t = np.arange(round(DURATION / TIMESTEP) + 1) * TIMESTEP
    response = step_response(params, t, input="road_disp", amplitude=AMPLITUDE)
    finals = final_values(params, amplitude=AMPLITUDE)  # analytic: a DC gain is 1 (displacements) or 0
    metrics = step_metrics_table(response, list(STEP_OUTPUTS), band=BAND, final_values=finals)
    found = modes(params)
    return {
        "params": params.to_dict(),
        "modes": [{"label": label, "freq_hz": float(f), "damping_ratio": float(z),
                   "damped_freq_hz": float(fd)}
                  for label, f, z, fd in zip(found.labels, found.freqs_hz, found.damping_ratios,
                                             found.damped_freqs_hz)],
        "step": {
            "input": "road_disp", "amplitude_m": AMPLITUDE, "duration_s": DURATION, "timestep_s": TIMESTEP,
            "band": BAND,
            "outputs": {name: {"unit": unit, "peak": m.peak, "peak_time_s": m.peak_time,
                               "overshoot": m.overshoot, "settling_time_s": m.settling_time,
                               "final_value": m.final_value, "criterion": m.criterion}
                        for (name, unit), m in zip(STEP_OUTPUTS.items(), metrics.values())},
        },
    }


def _table(name: str, result: dict) -> list[str]:
    p = result["params"]
    lines = [
        f"{name.upper()}: m_seat {p['m_seat']:g} kg, m_body {p['m_body']:g} kg, m_wheel {p['m_wheel']:g} kg, "
        f"k_seat {p['k_seat']:g}, k_susp {p['k_susp']:g}, k_tyre {p['k_tyre']:g} N/m, "
        f"c_seat {p['c_seat']:g}, c_susp {p['c_susp']:g}, c_tyre {p['c_tyre']:g} N s/m",
        "  modes",
        f"    {'mass':<6} {'freq [Hz]':>9} {'zeta':>6} {'damped [Hz]':>11}",
    ]
    lines += [f"    {m['label']:<6} {m['freq_hz']:9.3f} {m['damping_ratio']:6.3f} {m['damped_freq_hz']:11.3f}"
              + ("  (overdamped)" if m["damping_ratio"] >= 1 else "") for m in result["modes"]]
    lines += ["  unit road step",
              f"    {'output':<11} {'unit':<6} {'peak':>9} {'t_peak [s]':>10} {'overshoot':>9} "
              f"{'settling [s]':>12}  criterion"]
    return lines + [f"    {output:<11} {m['unit']:<6} {m['peak']:9.4g} {m['peak_time_s']:10.3f} "
                    f"{fmt(m['overshoot'], '.1%'):>9} {fmt(m['settling_time_s'], '12.3f'):>12}  "
                    f"{m['criterion']}" for output, m in result["step"]["outputs"].items()]


def run(args: argparse.Namespace) -> int:
    names = ("ice", "ev") if args.vehicle == "both" else (args.vehicle,)
    results = {name: _analyse(PRESETS[name]) for name in names}
    if args.json:
        print(json.dumps(to_json(results), indent=2, allow_nan=False))
        return 0
    lines = [f"Linear reference (exact), Table 2 parameters: response to a {AMPLITUDE:g} m road step "
             f"(values per metre of step, as in the paper),",
             f"{DURATION:g} s at {TIMESTEP * 1e3:g} ms; settling = last time outside a {BAND:.0%} band "
             "around the analytic final value (or around 0, relative to the peak, for velocities and "
             "accelerations)."]
    for name, result in results.items():
        lines += [""] + _table(name, result)
    print("\n".join(lines))
    return 0
