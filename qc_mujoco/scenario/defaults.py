"""The default engine setting of each scenario: the cheapest setting measured to stay right.

By ``benchmarks/defaults_map.py`` (mujoco 4.1.0): Euler, implicitfast and RK4 at 2 ms to 31.25 us
on 99 terrain cells (ICE, EV; potholes, bumps, ISO 8608 A-E, a road file), each rule fitted on half
its family's cells, checked on the rest (the bump's on all 24, its flight cap below on 24 fresh). Worst
NRMSE 0.68%, no flight wrong, 0.17x the cost of RK4 at 0.25 ms / 0.2 ms (bumps then on a heightfield, now
on boxes: the same polyline at 0.21x the cost, benchmarks/bump_terrain.py). Euler: over a feature the
error is the contact's, second order for every integrator; RK4 is no better there and 3.5x the cost.
dt = K (h / 1 cm)^A (T / 10 ms)^B (v / 10 m/s)^-C, clamped to [DT_MIN, DT_MAX]: h the height the
wheel follows [m], T the time to cross the feature (or a sampled road's spacing) [s], v the
speed. Kinematic and force scenarios keep RK4 at their own step (RK4's fourth order pays there).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from qc_mujoco.scenario.base import RADIUS_MAX, Scenario

TERRAIN_INTEGRATOR = "Euler"
KINEMATIC_INTEGRATOR = "RK4"
H_REF, T_REF, V_REF = 0.01, 0.01, 10.0  # m, s, m/s: the rule's reference height, transit time, speed
# family: (K [s], A, B, C, DT_MIN [s], DT_MAX [s]). Road files: below 125 us nothing failed;
# at 250 us classes D/E miss flights and class A exceeds 1%. Features capped at 0.25 ms: on
# validate's map (168 cells) and stops cells, capped at 1 ms 6 cells and 2 stops cells fail on
# landing times (up to 7.9 ms off, tolerance 4 ms), at 0.5 ms 2 and 2, at 0.25 ms none.
# iso_road (its 10 cm grid): the NRMSE rule, fitted on the map's 26 ISO cells and checked on 25 fresh
# ones (145-200 us, worst 0.75%, no flight missed), is capped by flight times: on 10 s class D roads
# at 20-30 m/s lift-off and landing times missed their tolerance at 125-173 us (by 0.96-1.75 ms
# against 0.8-1.6 ms), at 100 us none (benchmarks/iso_road_grid.py; paper's 38 runs). Finer grids
# follow T's exponent below the cap (2 cm: 83-100 us).
STEP_RULES = {
    "pothole": (105e-6, 0.32, 0.38, -0.01, 62.5e-6, 2.5e-4),
    "bump": (105e-6, 0.40, 0.00, 0.50, 62.5e-6, 2.5e-4),
    "iso_road": (229e-6, 0.10, 0.50, -0.15, 62.5e-6, 1e-4),
    "sampled": (105e-6, 0.37, 0.29, -0.34, 125e-6, 1e-3),
}
# A bump above the tyres' static deflection (20-24 mm; the lowest of 35 that flew: 33 mm) whose crest
# asks 2 pi^2 h v^2 / L^2 >= LAUNCH_ACCEL of the wheel can throw it: flight times set its step (landings
# 1.7-2.1 ms late, 0.9-1.2 allowed, at 135-250 us; on time at 44-125 us): dt <= K (T / 10 ms)^0.5
# (v / 10 m/s)^-0.5 (benchmarks/bump_flights.py). K = 26 us ran through the worst of 21 on the heightfield;
# on boxes a landing at 68 us came 0.50 ms late against 0.45 (seed 8), K = 20 us none of 50 (seeds 7, 8).
# Near a tolerance of 4 steps (+ 0.1 mm over the gap rate) a landing's verdict flipped with the step's phase
# (that cell: late at 35, 50, 56 us, on time at 31, 40, 44, 52 us); since the tolerance is at least 1 ms
# (grading/flights.py) the default is right on 29 of 29 (seed 8) and 24 of 24 held-out cells (seed 9).
LAUNCH_HEIGHT, LAUNCH_ACCEL = 0.03, 30.0  # m, m/s^2
FLIGHT_RULE = (20e-6, 0.5, 0.5, 31.25e-6)  # K [s], B, C, DT_MIN [s]
# The iso_road cap is for flights: on 51 cells only classes D and E (h 23-63 mm) flew more than once
# and missed flight times at 177-250 us; A-C (h 3-16 mm) keep the NRMSE rule, within SMOOTH_DT_MAX.
ISO_FLIGHT_HEIGHT, SMOOTH_DT_MAX = 0.02, 2.5e-4  # m, s


def with_default_setting(scenario: Scenario) -> Scenario:
    """``scenario`` with the rule's integrator and timestep [s] (3 digits). h: for a narrow pothole
    how far a wheel of RADIUS_MAX sinks; for a sampled road the std of its height."""
    if scenario.kind != "terrain":
        return dataclasses.replace(scenario, integrator=KINEMATIC_INTEGRATOR)
    k, a, b, c, lo, hi = STEP_RULES.get(scenario.name, STEP_RULES["sampled"])
    o, v = scenario.options, scenario.speed
    if scenario.name == "pothole":
        half = o["length"] / 2
        sink = RADIUS_MAX - math.sqrt(RADIUS_MAX ** 2 - half ** 2) if half < RADIUS_MAX else RADIUS_MAX
        h, t = min(o["depth"], sink), o["length"] / v
    elif scenario.name == "bump":
        h, t = o["height"], o["length"] / v
        if h >= LAUNCH_HEIGHT and 2 * math.pi ** 2 * h / t ** 2 >= LAUNCH_ACCEL:
            kf, bf, cf, floor = FLIGHT_RULE
            hi = max(min(hi, kf * (t / T_REF) ** bf * (v / V_REF) ** -cf), floor)  # below lo: min(., hi) wins
    else:
        x, z = np.asarray(scenario.profile.x), np.asarray(scenario.profile.z)
        dx = np.diff(x)
        h, t = float(np.std(z[x >= scenario.feature_start])), float(np.median(dx[dx > 0])) / v
        hi = SMOOTH_DT_MAX if scenario.name == "iso_road" and h < ISO_FLIGHT_HEIGHT else hi
    dt = k * (max(h, 1e-6) / H_REF) ** a * (t / T_REF) ** b * (scenario.speed / V_REF) ** -c
    dt = float(f"{min(max(dt, lo), hi):.3g}")
    return dataclasses.replace(scenario, integrator=TERRAIN_INTEGRATOR, timestep=dt)
