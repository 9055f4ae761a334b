"""The default engine setting of each scenario: the cheapest setting measured to stay right.

Chosen by ``benchmarks/defaults_map.py`` (mujoco 4.1.0, 2 cores): every candidate setting
(Euler, implicitfast and RK4 at 2 ms down to 31.25 us, halving) graded against the exact
contact reference over a drawn map of 99 terrain cells (ICE and EV; potholes 0.05-2 m long,
5-145 mm deep, 0.3-30 m/s, a third with ramps; bumps 10-100 mm high, 0.3-30 m/s; ISO 8608
classes A-E at 10-30 m/s, two seeds each; a road file; stops on some cells). The rule of each
family was fitted on half of its cells and checked on the other half (the bump's on all 24,
after its first check failed 4 of 6: see the README). At these defaults (features capped
at 0.25 ms, see STEP_RULES) the worst displacement NRMSE over the map is 0.81% (the target:
half the 2% tolerance), no exact flight is missed, and MuJoCo costs 0.33x what the previous
defaults (RK4 at 0.25 ms for features, 0.2 ms for roads) cost on the same cells, which missed
by up to 9.8%; every cell of validate's map and stops cells passes, flight times included.

Why Euler: over a terrain feature the error is the contact's, second order in the step for
every integrator (the tread falls under the tyre's preload for part of a step where the stiff
contact lets go); RK4 is no more accurate at the same step and costs about 3.5x per step.

The step follows the scenario: dt = K (h / 1 cm)^A (T / 10 ms)^B (v / 10 m/s)^-C, clamped to
[DT_MIN, DT_MAX], with h the height the wheel follows into or over the feature [m], T the time
the wheel takes to cross it (its length, or a sampled road's spacing, over the speed) [s]
and v the speed [m/s]. Narrow, deep, fast features get small steps (the 0.079 m x 0.063 m
pothole at 6.83 m/s: 62.5 us, 0.32%; RK4 at 0.25 ms gave 4.4%); wide ones 0.25 ms, where the
flight times need it.
Kinematic and force scenarios keep RK4 at their own step (their error is integration alone,
where RK4's fourth order pays).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from qc_mujoco.scenario.base import RADIUS_MAX, Scenario

TERRAIN_INTEGRATOR = "Euler"
KINEMATIC_INTEGRATOR = "RK4"
H_REF, T_REF, V_REF = 0.01, 0.01, 10.0  # m, s, m/s: the rule's reference height, transit time, speed
# family: (K [s], A, B, C, DT_MIN [s], DT_MAX [s]). Sampled roads (iso_road, road): below
# 125 us nothing failed; at 250 us classes D/E miss flights and class A exceeds 1%.
# DT_MAX of the features 0.25 ms: the map's criterion (NRMSE and flights missed) let the rule
# reach 1 ms on slow, deep, long potholes, where the verdict's flight times fail: on
# validate's map (168 cells) and stops cells, with the rule capped at 1 ms 6 cells and 2 stops
# cells fail on landing times (off by up to 7.9 ms, tolerance 4 ms), capped at 0.5 ms 2 and 2,
# capped at 0.25 ms none (worst NRMSE 0.38%, lift-off within 0.68 ms, landing 1.56 ms).
STEP_RULES = {
    "pothole": (105e-6, 0.32, 0.38, -0.01, 62.5e-6, 2.5e-4),
    "bump": (105e-6, 0.40, 0.00, 0.50, 62.5e-6, 2.5e-4),
    "sampled": (105e-6, 0.37, 0.29, -0.34, 125e-6, 1e-3),
}


def feature_height_and_transit(scenario: Scenario) -> tuple[float, float]:
    """(h [m], T [s]) of a terrain scenario. A pothole's h is its depth or, where it is narrower
    than the wheel, how far a wheel of the largest radius the roads allow (RADIUS_MAX: the
    smallest sink, so the smallest step of any wheel) sinks into it; a sampled road's h is the
    standard deviation of its height past the lead-in and T its spacing over the speed."""
    o, v = scenario.options, scenario.speed
    if scenario.name == "pothole":
        half = o["length"] / 2
        sink = RADIUS_MAX - math.sqrt(RADIUS_MAX ** 2 - half ** 2) if half < RADIUS_MAX else RADIUS_MAX
        return min(o["depth"], sink), o["length"] / v
    if scenario.name == "bump":
        return o["height"], o["length"] / v
    x, z = np.asarray(scenario.profile.x), np.asarray(scenario.profile.z)
    dx = np.diff(x)
    h = float(np.std(z[x >= scenario.feature_start]))
    return h, float(np.median(dx[dx > 0])) / v


def default_setting(scenario: Scenario) -> tuple[str, float]:
    """(integrator, timestep [s]) of ``scenario`` by the rule above (3 significant digits)."""
    if scenario.kind != "terrain":
        return KINEMATIC_INTEGRATOR, scenario.timestep
    k, a, b, c, lo, hi = STEP_RULES[scenario.name if scenario.name in ("pothole", "bump") else "sampled"]
    h, t = feature_height_and_transit(scenario)
    dt = k * (max(h, 1e-6) / H_REF) ** a * (t / T_REF) ** b * (scenario.speed / V_REF) ** -c
    return TERRAIN_INTEGRATOR, float(f"{min(max(dt, lo), hi):.3g}")


def with_default_setting(scenario: Scenario) -> Scenario:
    """``scenario`` with its integrator and timestep set by :func:`default_setting`."""
    integrator, timestep = default_setting(scenario)
    return dataclasses.replace(scenario, integrator=integrator, timestep=timestep)
