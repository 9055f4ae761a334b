"""Defaults chosen as the cheapest right settings: every candidate setting measured over an
extended map of terrain scenarios against the exact contact reference, a default rule per
scenario family fitted on half the map and checked on the other half, and the new defaults
run beside today's on the whole map (the successor of benchmarks/default_timesteps.py).

    python benchmarks/defaults_map.py --quick        # a handful of cells, < 2 minutes
    python benchmarks/defaults_map.py                # the full map (~90 cells, one core)
    python benchmarks/defaults_map.py --from FILE    # analyse rows measured before (JSON lines)

The map (a stratified draw, fixed seed): ICE and EV; potholes 0.05-2 m long, 0.005-0.145 m
deep (the scenario takes at most half the wheel radius), at 0.3-30 m/s, a third with ramps,
a quarter with suspension stops; bumps 0.01-0.1 m high, 0.3-3.7 m long, 0.3-30 m/s; ISO 8608
roads of classes A-E at 10-30 m/s, two seeds each; a measured-like road file (written under
the output folder); and, for sampled roads, the terrain spacing (2, 5, 10 cm heightfield)
and representation (boxes), by writing the ISO road's own profile to a road file.

Each cell climbs a ladder per integrator (Euler, implicitfast, RK4; --integrators) from 2 ms
down to 31.25 us by halving, and stops once the setting passes comfortably (worst
displacement NRMSE <= COMFORT and no flight missed), or when the next rung would cost more
than COST_CAP_S of MuJoCo time or CELL_MARGIN times the cheapest pass found on the cell.
Measured per rung: the worst displacement NRMSE (seat, body, wheel), flights missed (every
flight the verdict's rule gets wrong: missed, spurious, or its lift-off or landing late),
MuJoCo cost (engine seconds per simulated second).

A rule is   dt = clamp(largest ladder step <= T / N, dt_min, dt_max)   with T the
scenario's transit time (its shortest feature's length / speed; for a sampled road its
spacing / speed), one integrator and (N, dt_min, dt_max) per family, the cheapest on the
tune half whose every cell passes (NRMSE <= TARGET, no flight missed), then checked on the
check half. Only the public API is used (qc.run, qc.make_scenario and RunResult's fields).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

import qc_mujoco as qc

DISPLACEMENTS = ("seat_disp", "body_disp", "wheel_disp")
LADDER = tuple(2e-3 / 2 ** k for k in range(7))  # 2 ms .. 31.25 us
INTEGRATORS = ("Euler", "implicitfast", "RK4")
TARGET = 0.01  # worst displacement NRMSE a default must keep: half the 2% terrain tolerance
INTERP_MARGIN = 0.8  # a step between two rungs passes where its interpolated NRMSE is within 0.8 TARGET
COMFORT = 0.005  # a rung this good (and no flight missed) ends its integrator's ladder
COST_CAP_S = 10.0  # s of MuJoCo time: a rung predicted to cost more is not run
CELL_MARGIN = 4.0  # nor one predicted to cost more than this times the cell's cheapest pass
ISO_DURATION_S = 3.0  # s: ISO roads are stationary; 3 s of road grades as 10 s, at less cost
ROAD_DURATION_S = 3.0
STOPS = {"bump_clearance": 0.03, "rebound_clearance": 0.03, "k_stop": 2.0e5}  # m, m, N/m
MAP_SIZES = dict(n_pothole=44, n_bump=12, n_iso=16, n_road=4, n_spacing=4, n_bump2=12, n_iso2=10)  # the full map's
ISSUE_CELL = dict(family="pothole", vehicle="ev", speed=6.83, depth=0.063, length=0.079, ramp=0.0)
# The previous defaults, for the side by side: RK4 at 0.25 ms on features, 0.2 ms on roads.
TODAY = "RK4 at the previous defaults (pothole/bump 0.25 ms, iso_road/road 0.2 ms; bump on a heightfield)"
PREVIOUS_STEP = {"pothole": 2.5e-4, "bump": 2.5e-4, "iso_road": 2e-4, "road": 2e-4}
ISO_GRID = 0.02  # m: the grid an iso_road is defined on, and its heightfield's before the 10 cm default
ISO_SPACING = qc.make_scenario("iso_road").options["spacing"]  # m: its heightfield's default grid


def previous(vehicle, scenario, params) -> dict:
    """One run at the previous default setting of ``scenario``'s family (an ISO road on its
    previous 2 cm grid, a bump on its previous heightfield)."""
    if scenario.name == "bump":
        o = scenario.options
        scenario = qc.make_scenario("bump", speed=o["speed"], height=o["height"], length=o["length"],
                                    representation="heightfield")
    if scenario.name == "iso_road":
        o = scenario.options
        scenario = qc.make_scenario("iso_road", speed=o["speed"], road_class=o["road_class"], seed=o["seed"],
                                    duration=scenario.duration, spacing=ISO_GRID)
    return measure(vehicle, scenario, params, "RK4", PREVIOUS_STEP[scenario.name])


# ----------------------------------------------------------------------------- the map

def log_uniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw_cells(seed: int, *, n_pothole: int, n_bump: int, n_iso: int, n_road: int, n_spacing: int,
               road_file: str, n_bump2: int = 0, n_iso2: int = 0) -> list[dict]:
    """The stratified draw: cells as plain dicts, each with its 'split' ('tune' or 'check',
    alternating within a family in draw order)."""
    rng = np.random.default_rng(seed)
    cells: list[dict] = []
    speed_bins = np.geomspace(0.3, 30.0, n_pothole + 1)  # one speed per stratum
    for i in range(n_pothole):
        length = log_uniform(rng, 0.05, 2.0)
        ramp = float(rng.uniform(0.05, 0.5) * length) if i % 3 == 2 else 0.0
        cells.append(dict(family="pothole", vehicle=("ice", "ev")[i % 2],
                          speed=log_uniform(rng, speed_bins[i], speed_bins[i + 1]),
                          depth=log_uniform(rng, 0.005, 0.145), length=length, ramp=ramp, stops=(i % 4 == 1)))
    rng.shuffle(cells)
    bumps = []
    speed_bins = np.geomspace(0.3, 30.0, n_bump + 1)
    for i in range(n_bump):
        bumps.append(dict(family="bump", vehicle=("ev", "ice")[i % 2],
                          speed=log_uniform(rng, speed_bins[i], speed_bins[i + 1]),
                          height=log_uniform(rng, 0.01, 0.1), length=log_uniform(rng, 0.3, 3.7),
                          stops=(i % 4 == 3)))
    rng.shuffle(bumps)
    isos = []
    classes = "ABCDE"
    for i in range(n_iso):
        isos.append(dict(family="iso_road", vehicle=("ev", "ice")[(i // 5) % 2], road_class=classes[i % 5],
                         seed=(i // 5) % 2, speed=float(rng.uniform(10.0, 30.0)), stops=(i % 7 == 6)))
    rng.shuffle(isos)
    roads = [dict(family="road", vehicle=("ev", "ice")[i % 2], road=road_file,
                  speed=float((10.0, 20.0, 30.0, 15.0)[i % 4]), spacing=0.01, representation="heightfield")
             for i in range(n_road)]
    spacing = []
    for i in range(n_spacing):  # the ISO road's profile as a road file at another spacing / representation
        base = dict(vehicle=("ev", "ice")[i % 2], road_class="CDEBA"[i % 5], seed=i % 2,
                    speed=(20.0, 30.0, 10.0)[i % 3])
        for sp, rep in ((0.05, "heightfield"), (0.1, "heightfield")) + (((0.02, "boxes"),) if i < 2 else ()):
            spacing.append(dict(family=f"iso_{'hf' if rep == 'heightfield' else rep}_{sp * 100:g}cm", spacing=sp,
                                representation=rep, **base))
    for group in (cells, bumps, isos, roads, spacing):
        for i, c in enumerate(group):
            c["split"] = "tune" if i % 2 == 0 else "check"
    out = cells + bumps + isos + roads + spacing
    out.append(dict(ISSUE_CELL, stops=False, split="check", issue=True))
    # A fresh check set for the families whose first rule failed its check half (bumps,
    # sampled roads): drawn from a second generator, so that the draw above is unchanged.
    rng2 = np.random.default_rng(seed + 1)
    for i in range(n_bump2):
        out.append(dict(family="bump", vehicle=("ev", "ice")[i % 2], speed=log_uniform(rng2, 0.3, 30.0),
                        height=log_uniform(rng2, 0.01, 0.1), length=log_uniform(rng2, 0.3, 3.7),
                        stops=(i % 4 == 3), split="check2"))
    for i in range(n_iso2):
        out.append(dict(family="iso_road", vehicle=("ice", "ev")[i % 2], road_class="ABCDE"[(i + 2) % 5],
                        seed=1 - (i // 5) % 2, speed=float(rng2.uniform(10.0, 30.0)), stops=(i % 5 == 4),
                        split="check2"))
    for i, c in enumerate(out):
        c["id"] = i
    return out


def quick_cells(road_file: str) -> list[dict]:
    cells = [dict(ISSUE_CELL, stops=False, issue=True, split="check"),
             dict(family="pothole", vehicle="ev", speed=5.0, depth=0.1, length=0.6, ramp=0.0, stops=False,
                  split="tune"),
             dict(family="pothole", vehicle="ice", speed=20.0, depth=0.03, length=0.3, ramp=0.05, stops=True,
                  split="tune"),
             dict(family="bump", vehicle="ev", speed=5.0, height=0.05, length=1.0, stops=False, split="tune"),
             dict(family="iso_road", vehicle="ev", road_class="C", seed=0, speed=20.0, stops=False, split="tune"),
             dict(family="road", vehicle="ice", road=road_file, speed=20.0, spacing=0.01,
                  representation="heightfield", split="tune"),
             dict(family="iso_hf_10cm", vehicle="ev", road_class="C", seed=0, speed=20.0, spacing=0.1,
                  representation="heightfield", split="tune")]
    for i, c in enumerate(cells):
        c["id"] = i
    return cells


def write_road_file(path: Path) -> str:
    """A measured-like road: 80 m on a 1 cm grid, a class B-C roughness (ISO 8608 slope -2
    displacement spectrum, random phases), a repaired patch (a 2 cm dip 1.5 m long), an
    expansion joint (a 1 cm ridge 0.1 m wide) and sensor noise of 0.2 mm. Heights from 0."""
    rng = np.random.default_rng(8608)
    dx, length = 0.01, 80.0
    x = np.arange(0.0, length + dx / 2, dx)
    n = np.arange(1, int(length / dx / 2)) / length  # cycle/m
    band = (n >= 0.011) & (n <= 2.83)
    gd = 128e-6 * (n / 0.1) ** -2  # m^3, between classes B and C
    amp = np.where(band, np.sqrt(2 * gd / length), 0.0)
    phase = rng.uniform(0, 2 * np.pi, n.size)
    z = (amp[:, None] * np.cos(2 * np.pi * n[:, None] * x[None, :] + phase[:, None])).sum(axis=0)
    z += -0.02 * np.clip(1 - np.abs(x - 30.0) / 0.75, 0, None) ** 0.5 * (np.abs(x - 30.0) < 0.75)
    z += 0.01 * (np.abs(x - 55.0) < 0.05)
    z += rng.normal(0.0, 2e-4, x.size)
    taper = np.clip(x / 3.0, 0, 1)  # starts level with the lead-in
    z = (z - z[0]) * taper
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([x, z]), delimiter=",", header="distance_m,height_m", fmt="%.6f")
    return str(path)


def spacing_file(cell: dict, folder: Path) -> str:
    """The cell's ISO road (qc.make_scenario's own profile, from x = 0 where its roughness
    starts to fade in) written as a road file at the cell's spacing."""
    path = folder / f"iso_{cell['road_class']}{cell['seed']}_{cell['speed']:g}_{cell['spacing']:g}.csv"
    if not path.exists():
        sc = qc.make_scenario("iso_road", speed=cell["speed"], road_class=cell["road_class"], seed=cell["seed"],
                              duration=ISO_DURATION_S, spacing=ISO_GRID)
        x, z = sc.profile.x, sc.profile.z
        keep = x >= -1e-9
        x, z = x[keep], z[keep]
        k = max(1, int(round(cell["spacing"] / float(x[1] - x[0]))))
        np.savetxt(path, np.column_stack([x[::k] - x[0], z[::k]]), delimiter=",", header="distance_m,height_m",
                   fmt="%.9g")
    return str(path)


def scenario_of(cell: dict, folder: Path):
    """The cell's qc Scenario (qc.make_scenario), and the params overrides of its stops."""
    f = cell["family"]
    if f == "pothole":
        sc = qc.make_scenario("pothole", speed=cell["speed"], depth=cell["depth"], length=cell["length"],
                              ramp=cell["ramp"])
    elif f == "bump":
        sc = qc.make_scenario("bump", speed=cell["speed"], height=cell["height"], length=cell["length"])
    elif f == "iso_road":
        sc = qc.make_scenario("iso_road", speed=cell["speed"], road_class=cell["road_class"], seed=cell["seed"],
                              duration=ISO_DURATION_S)
    elif f == "road":
        sc = qc.make_scenario("road", road=cell["road"], speed=cell["speed"], duration=ROAD_DURATION_S,
                              representation=cell["representation"])
    else:
        sc = qc.make_scenario("road", road=spacing_file(cell, folder), speed=cell["speed"], duration=ISO_DURATION_S,
                              representation=cell["representation"])
    return sc, (dict(STOPS) if cell.get("stops") else None)


def transit_time(cell: dict) -> float:
    """T [s]: the shortest feature's length over the speed (pothole, bump: its length; a
    sampled road: its spacing, iso_road's default grid for iso_road)."""
    if cell["family"] in ("pothole", "bump"):
        return cell["length"] / cell["speed"]
    return (ISO_SPACING if cell["family"] == "iso_road" else cell["spacing"]) / cell["speed"]


def feature_height(cell: dict, scenario=None) -> float:
    """h [m]: the height the wheel centre can follow into or over the feature (a pothole:
    its depth, or, where the wheel bridges it, how far a wheel of the vehicle's radius
    sinks into a gap of its length, R - sqrt(R^2 - (L/2)^2); a bump: its height; a sampled
    road: the standard deviation of its heights past the lead-in)."""
    f = cell["family"]
    if f == "pothole":
        r = (qc.EV if cell["vehicle"] == "ev" else qc.ICE).wheel_radius
        half = cell["length"] / 2
        return min(cell["depth"], r - math.sqrt(r * r - half * half) if half < r else r)
    if f == "bump":
        return cell["height"]
    if "h" not in cell:
        z = np.asarray(scenario.profile.z)[np.asarray(scenario.profile.x) >= 0.0]
        cell["h"] = float(np.std(z))
    return cell["h"]


def label(cell: dict) -> str:
    f, v = cell["family"], cell["vehicle"]
    s = f"{v} {f} {cell['speed']:.3g} m/s"
    if f == "pothole":
        s += f" {cell['depth']:.3g} x {cell['length']:.3g} m" + (f" ramp {cell['ramp']:.3g}" if cell["ramp"] else "")
    elif f == "bump":
        s += f" {cell['height']:.3g} x {cell['length']:.3g} m"
    elif f == "iso_road":
        s += f" class {cell['road_class']} seed {cell['seed']}"
    elif f == "road":
        s += " road file"
    else:
        s += f" class {cell['road_class']} seed {cell['seed']} {cell['representation']} {cell['spacing']:g} m"
    return s + (" stops" if cell.get("stops") else "")


# ----------------------------------------------------------------------------- measuring

def measure(vehicle, scenario, params, integrator=None, timestep=None) -> dict:
    """One qc.run, reduced to a row: worst displacement NRMSE, flights missed, costs."""
    start = time.perf_counter()
    try:
        r = qc.run(vehicle, scenario, params=params, integrator=integrator, timestep=timestep, cache=False,
                   advice=False)
    except qc.QcError as exc:
        return {"status": "refused", "why": str(exc)[:160]}
    except Exception as exc:  # noqa: BLE001 - a diverged or failed run is a measurement too
        return {"status": "error", "why": f"{type(exc).__name__}: {str(exc)[:140]}"}
    wall = time.perf_counter() - start
    c = r.comparison
    worst = max(float(c.channels[n].nrmse) for n in DISPLACEMENTS)
    # "missed": flights the engine gets wrong by the verdict's own rule (grading.flights): missed,
    # spurious, or a lift-off / landing later than its time tolerance (a late event counts once).
    f = c.flights
    missed = 0 if f is None else len(f.missed_flights) + len(f.spurious_flights) + len(f.late_events)
    nref = len(f.reference_flights) if f is not None else 0
    return {"status": "ok", "integrator": r.integrator, "timestep": float(r.timestep), "nrmse": worst,
            "missed": missed, "flights": nref, "verdict": r.verdict,
            "engine_s": float(r.engine.wall_time_s), "duration": float(r.scenario.duration),
            "cost": float(r.engine.wall_time_s) / float(r.scenario.duration), "wall_s": wall,
            "stop_contacts": len(getattr(r.reference, "stop_contacts", ()) or ()),
            "late": [] if f is None else [[what, err, bound] for what, _, err, bound in f.late_events]}


def passes(row: dict) -> bool:
    return row.get("status") == "ok" and row["nrmse"] <= TARGET and row["missed"] == 0


def ladder_rows(cell: dict, scenario, params, integrators, log) -> list[dict]:
    """The cell's ladder: per integrator, coarse to fine, pruned (see the module docstring)."""
    rows, cheapest = [], math.inf
    for integ in integrators:
        last_engine = None
        for dt in LADDER:
            if last_engine is not None:
                predicted = 2.0 * last_engine
                if predicted > COST_CAP_S or predicted / scenario.duration > CELL_MARGIN * cheapest:
                    rows.append(dict(cell=cell["id"], integrator=integ, timestep=dt, status="skipped",
                                     why=f"predicted {predicted:.2g} s of MuJoCo"))
                    continue
            row = dict(cell=cell["id"], integrator=integ, timestep=dt)
            row.update(measure(cell["vehicle"], scenario, params, integ, dt))
            rows.append(row)
            log(row)
            if row["status"] != "ok":
                continue
            last_engine = row["engine_s"]
            if passes(row):
                cheapest = min(cheapest, row["cost"])
            if row["nrmse"] <= COMFORT and row["missed"] == 0:
                break  # the finer rungs are taken to pass (second order at worst, measured)
    return rows


# ----------------------------------------------------------------------------- the rule

H_REF, T_REF, V_REF = 0.01, 0.01, 10.0  # m, s, m/s: the rule's units (1 cm, 10 ms, 10 m/s)


def rule_step(rule: dict, cell: dict) -> float:
    """dt = clamp(k (h / 1 cm)^a (T / 10 ms)^b (v / 10 m/s)^-c, dt_min, dt_max) [s], to 3 digits."""
    h, T, v = feature_height(cell), transit_time(cell), cell["speed"]
    dt = rule["k"] * (h / H_REF) ** rule["a"] * (T / T_REF) ** rule["b"] * (v / V_REF) ** -rule["c"]
    return float(f"{min(max(dt, rule['dt_min']), rule['dt_max']):.3g}")


class Table:
    """The measured ladders, looked up by (cell, integrator, step): measured, inferred pass
    (finer than a comfortable pass), or unknown; costs estimated where not measured from the
    family's median MuJoCo cost per step of that integrator."""

    def __init__(self, cells, rows):
        self.cells = {c["id"]: c for c in cells}
        self.rows = {}
        for r in rows:
            if "integrator" in r and "timestep" in r and r.get("phase", "ladder") == "ladder":
                self.rows[(r["cell"], r["integrator"], _key(r["timestep"]))] = r
        self.per_step = {}
        for r in self.rows.values():
            if r.get("status") == "ok":
                fam = self.cells[r["cell"]]["family"]
                self.per_step.setdefault((fam, r["integrator"]), []).append(r["cost"] * r["timestep"])
        self.per_step = {k: float(np.median(v)) for k, v in self.per_step.items()}

    def status_at(self, cid, integ, dt):
        """At any step dt (not only the ladder's): a pass where the next ladder step at or
        above dt passes (measured or inferred; errors grow with the step, measured second
        order), a fail where the ladder step at or below dt fails, else unknown; the cost
        from the nearest measured rung, per step. (passes, nrmse of that rung, cost)."""
        above = [s for s in LADDER if s >= dt * (1 - 1e-9)]
        below = [s for s in LADDER if s <= dt * (1 + 1e-9)]
        cost = None
        for s in sorted(LADDER, key=lambda s: abs(math.log(s / dt))):
            r = self.rows.get((cid, integ, _key(s)))
            if r is not None and r.get("status") == "ok":
                cost = r["cost"] * s / dt
                break
        if above:
            p, nr, _ = self.status(cid, integ, above[-1])
            if p:
                return True, nr, cost
        if below:
            p, nr, _ = self.status(cid, integ, below[0])
            if p is False:
                return False, nr, cost
            # Between a passing rung and a failing one: the NRMSE interpolated on the power
            # law through the two (log-log), a pass within INTERP_MARGIN of the target where
            # the failing rung missed no flight (flights are not interpolated).
            fine = self.rows.get((cid, integ, _key(below[0])))
            coarse = self.rows.get((cid, integ, _key(above[-1]))) if above else None
            if (p and fine is not None and coarse is not None and fine.get("status") == "ok"
                    and coarse.get("status") == "ok" and coarse["missed"] == 0 and fine["nrmse"] > 0):
                order = math.log(coarse["nrmse"] / fine["nrmse"]) / math.log(above[-1] / below[0])
                e = fine["nrmse"] * (dt / below[0]) ** order
                return e <= INTERP_MARGIN * TARGET, e, cost
            if above and self.status(cid, integ, above[-1])[0] is False:
                return False, nr, cost
        return None, None, cost

    def status(self, cid, integ, dt):
        """(passes: bool | None, nrmse or None, cost [s/s] or None)."""
        r = self.rows.get((cid, integ, _key(dt)))
        if r is not None and r.get("status") == "ok":
            return passes(r), r["nrmse"], r["cost"]
        for coarser in LADDER:
            if coarser <= dt * (1 + 1e-9):
                break
            q = self.rows.get((cid, integ, _key(coarser)))
            if q is not None and q.get("status") == "ok" and q["nrmse"] <= COMFORT and q["missed"] == 0:
                fam = self.cells[cid]["family"]
                est = q["cost"] * coarser / dt  # as the measured rung, per step
                return True, None, est
        return None, None, None


def _key(dt: float) -> int:
    return int(round(dt * 1e9))  # ns


def required_step(table: Table, cid: int, integ: str) -> float | None:
    """The step [s] at which the cell's worst NRMSE would be TARGET, from a power law
    fitted to its measured rungs (no flight missed, NRMSE between 0.01% and 30%)."""
    pts = [(s, r["nrmse"]) for s in LADDER for r in [table.rows.get((cid, integ, _key(s)))]
           if r is not None and r.get("status") == "ok" and r["missed"] == 0 and 1e-4 < r["nrmse"] < 0.3]
    if len(pts) < 2:
        return None
    slope, icpt = np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)
    return math.exp((math.log(TARGET) - icpt) / slope) if slope > 0.3 else None


def fit_rule(table: Table, cells: list[dict], integrators) -> dict | None:
    """The cheapest rule (integrator, exponents a, b, scale k, clamps) whose every cell of
    ``cells`` passes. The exponents: a least-squares fit of ln(required step) on ln h and
    ln T over ``cells``, and the plain forms constant (0, 0), T / N (0, 1), sqrt(h) (0.5, 0);
    k on a grid of quarter octaves; dt_min, dt_max on the ladder."""
    best = None
    ks = [LADDER[-1] * 2 ** (j / 4) for j in range(0, 4 * 12)]
    for integ in integrators:
        forms = {(0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.5, 0.0, 0.0), (0.5, 0.0, 0.5), (0.4, 0.0, 0.5)}
        pts = [(feature_height(c), transit_time(c), c["speed"], required_step(table, c["id"], integ)) for c in cells]
        pts = [p for p in pts if p[3] is not None]
        for cols in ((0, 1), (0, 2), (0, 1, 2)):  # regressions on (h, T), (h, v), (h, T, v)
            if len(pts) < 3 * len(cols):
                continue
            logs = [np.log([p[0] / H_REF for p in pts]), np.log([p[1] / T_REF for p in pts]),
                    -np.log([p[2] / V_REF for p in pts])]
            x = np.column_stack([np.ones(len(pts))] + [logs[i] for i in cols])
            coef = np.linalg.lstsq(x, np.log([p[3] for p in pts]), rcond=None)[0]
            e = [0.0, 0.0, 0.0]
            for i, co in zip(cols, coef[1:]):
                e[i] = round(float(co), 2)
            forms.add(tuple(e))
        for a, b, cc in sorted(forms):
            for hi in LADDER:
                for lo in LADDER:
                    if lo > hi:
                        continue
                    for k in ks:
                        rule = dict(integrator=integ, a=a, b=b, c=cc, k=k, dt_min=lo, dt_max=hi)
                        total, ok = 0.0, True
                        for c in cells:
                            p, _, cost = table.status_at(c["id"], integ, rule_step(rule, c))
                            if not p:
                                ok = False
                                break
                            total += cost
                        if not ok:
                            break  # a larger k only makes steps larger
                        if best is None or total < best["cost"] - 1e-12:
                            best = dict(rule, cost=total)
    return best


def check_rule(table: Table, rule: dict, cells: list[dict]) -> tuple[int, int, int, list[str]]:
    """(passing, failing, unknown, failing labels) of ``rule`` on ``cells``, from the ladders."""
    good = bad = unknown = 0
    fails = []
    for c in cells:
        dt = rule_step(rule, c)
        p, nr, _ = table.status_at(c["id"], rule["integrator"], dt)
        if p is None:
            unknown += 1
        elif p:
            good += 1
        else:
            bad += 1
            s = [s for s in LADDER if s <= dt * (1 + 1e-9)][0]
            r = table.rows.get((c["id"], rule["integrator"], _key(s)), {})
            fails.append(f"{label(c)} at {dt * 1e6:g} us: the ladder's {s * 1e6:g} us fails, NRMSE "
                         f"{100 * r.get('nrmse', math.nan):.3g}%, {r.get('missed', '?')} flight(s) missed")
    return good, bad, unknown, fails


def describe(rule: dict) -> str:
    return (f"{rule['integrator']}, dt = clamp({rule['k'] * 1e6:.3g} us x (h / 1 cm)^{rule['a']:g} x "
            f"(T / 10 ms)^{rule['b']:g} x (v / 10 m/s)^{-rule['c']:g}, {rule['dt_min'] * 1e6:g} us, "
            f"{rule['dt_max'] * 1e6:g} us)")


def rule_families(cells):
    """Rule family of each map family: sampled roads share one."""
    out = {"pothole": "pothole", "bump": "bump", "iso_road": "iso_road", "road": "sampled"}
    for c in cells:  # another spacing or representation of the ISO road: its own rule, not a default
        if c["family"].startswith("iso_") and c["family"] != "iso_road":
            out[c["family"]] = "coarse_grid" if c["representation"] == "heightfield" else c["family"]
    return out


DEFAULT_RULES = ("pothole", "bump", "iso_road", "sampled")  # the rule families whose rules are the defaults'
# The rules this script found on the full map (seed 17, 108 cells; mujoco 4.1.0, 2 shared
# cores): what --quick runs on its cells (a rule fitted on its two cells would mean nothing).
MEASURED_RULES = {
    "pothole": dict(integrator="Euler", k=105e-6, a=0.32, b=0.38, c=-0.01, dt_min=62.5e-6, dt_max=1e-3),
    "bump": dict(integrator="Euler", k=105e-6, a=0.4, b=0.0, c=0.5, dt_min=62.5e-6, dt_max=1e-3),
    "sampled": dict(integrator="Euler", k=105e-6, a=0.37, b=0.29, c=-0.34, dt_min=125e-6, dt_max=2e-3),
    # iso_road on its 10 cm grid, capped by flight times at 100 us (benchmarks/iso_road_grid.py)
    "iso_road": dict(integrator="Euler", k=229e-6, a=0.1, b=0.5, c=-0.15, dt_min=62.5e-6, dt_max=1e-4),
}


def representation_error(cell: dict, folder: Path) -> float:
    """Worst displacement NRMSE of the exact reference on the cell's road file (its spacing,
    its representation) against the reference on the ISO road's own 2 cm grid, both on a
    1 ms grid (the engine's setting does not enter the reference), each from its start."""
    fine = qc.run(cell["vehicle"], "iso_road", speed=cell["speed"], road_class=cell["road_class"],
                  seed=cell["seed"], duration=ISO_DURATION_S, spacing=ISO_GRID, integrator="Euler", timestep=1e-3, cache=False)
    sc, _ = scenario_of(cell, folder)
    coarse = qc.run(cell["vehicle"], sc, integrator="Euler", timestep=1e-3, cache=False)
    worst = 0.0
    for n in DISPLACEMENTS:
        a = np.asarray(fine.reference[n]) - np.asarray(fine.reference[n])[0]
        b = np.asarray(coarse.reference[n]) - np.asarray(coarse.reference[n])[0]
        m = min(a.size, b.size)
        worst = max(worst, float(np.sqrt(np.mean((a[:m] - b[:m]) ** 2)) / np.ptp(a[:m])))
    return worst


# ----------------------------------------------------------------------------- reports

def print_front(table: Table, cells: list[dict], integrators, out):
    """Per family, every setting measured: worst NRMSE over the cells measured at it, cells
    measured / passing (inferred passes counted), flights missed, median cost; '*' on the
    speed-accuracy front (cheaper than every setting at least as accurate)."""
    fams = {}
    for c in cells:
        fams.setdefault(c["family"], []).append(c)
    for fam, members in fams.items():
        out(f"\n{fam}: {len(members)} cells; worst displacement NRMSE over the cells measured at each setting")
        out(f"  {'setting':<22} {'measured':>8} {'pass':>9} {'worst NRMSE':>11} {'missed':>6} "
            f"{'cost s/s':>9}  front")
        lines = []
        for integ in integrators:
            for dt in LADDER:
                measured = passing = missed = 0
                worst, costs = 0.0, []
                for c in members:
                    r = table.rows.get((c["id"], integ, _key(dt)))
                    p, nr, cost = table.status(c["id"], integ, dt)
                    if r is not None and r.get("status") == "ok":
                        measured += 1
                        worst = max(worst, r["nrmse"])
                        missed += r["missed"]
                    if p:
                        passing += 1
                    if cost is not None:
                        costs.append(cost)
                if measured == 0:
                    continue
                lines.append(dict(s=f"{integ} {dt * 1e6:g} us", measured=measured, passing=passing, worst=worst,
                                  missed=missed, cost=float(np.median(costs)) if costs else math.nan,
                                  all_pass=passing == len(members)))
        lines.sort(key=lambda d: d["cost"])
        best = math.inf
        for d in lines:
            front = d["worst"] < best and d["measured"] == len(members)
            if front:
                best = d["worst"]
            d["front"] = front
        for d in lines:
            out(f"  {d['s']:<22} {d['measured']:>4}/{len(members):<3} {d['passing']:>4}/{len(members):<4} "
                f"{100 * d['worst']:>10.3g}% {d['missed']:>6} {d['cost']:>9.3g}  "
                f"{'*' if d['front'] else ''}{' all pass' if d['all_pass'] else ''}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a handful of cells (< 2 minutes)")
    ap.add_argument("--out", default=os.environ.get("DEFAULTS_OUT", "out/defaults_map"), help="results folder")
    ap.add_argument("--from", dest="from_file", help="analyse these rows (JSON lines) instead of measuring")
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--integrators", default=",".join(INTEGRATORS))
    ap.add_argument("--no-verify", action="store_true", help="stop after the rules (no new runs)")
    ap.add_argument("--resume", action="store_true", help="keep the rows measured in --out, measure the rest")
    args = ap.parse_args(argv)
    integrators = tuple(args.integrators.split(","))
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    road_file = write_road_file(folder / "measured_like_road.csv")
    if args.quick:
        global COST_CAP_S, ISO_DURATION_S, ROAD_DURATION_S
        COST_CAP_S, ISO_DURATION_S, ROAD_DURATION_S = 1.5, 1.0, 1.0
        cells = quick_cells(road_file)
    else:
        cells = draw_cells(args.seed, road_file=road_file, **MAP_SIZES)

    rows_path = folder / ("rows_quick.jsonl" if args.quick else "rows.jsonl")
    if args.from_file:
        rows = [json.loads(line) for line in Path(args.from_file).read_text().splitlines() if line.strip()]
        cells = rows[0]["cells"]
        rows = rows[1:]
    else:
        rows, done = [], set()
        if args.resume and rows_path.exists():
            rows = [json.loads(line) for line in rows_path.read_text().splitlines()[1:] if line.strip()]
            rows = [r for r in rows if r.get("phase", "ladder") == "ladder"]
            done = {r["cell"] for r in rows}
        with rows_path.open("w") as fh:
            fh.write(json.dumps({"cells": cells}) + "\n")
            for r in rows:
                fh.write(json.dumps(r) + "\n")

            def log(row):
                fh.write(json.dumps(row) + "\n")
                fh.flush()

            for c in cells:
                if c["id"] in done:
                    continue
                t0 = time.perf_counter()
                try:
                    sc, params = scenario_of(c, folder)
                except qc.QcError as exc:
                    c["refused"] = str(exc)[:160]
                    print(f"cell {c['id']:3d} {label(c)}: refused ({exc})", flush=True)
                    continue
                got = ladder_rows(c, sc, params, integrators, log)
                rows += got
                ok = [r for r in got if r.get("status") == "ok"]
                best = min((r for r in ok if passes(r)), key=lambda r: r["cost"], default=None)
                print(f"cell {c['id']:3d} [{c['split']}] {label(c)}: {len(ok)} runs, {time.perf_counter() - t0:.1f} s;"
                      f" cheapest pass " + (f"{best['integrator']} {best['timestep'] * 1e6:g} us "
                                             f"{100 * best['nrmse']:.2f}% {best['cost']:.3g} s/s" if best else "none"),
                      flush=True)
    cells = [c for c in cells if "refused" not in c]
    for c in cells:  # a sampled road's height measure comes from its profile
        if c["family"] not in ("pothole", "bump") and "h" not in c:
            feature_height(c, scenario_of(c, folder)[0])
    table = Table(cells, rows)
    print_front(table, cells, integrators, print)

    fam_of = rule_families(cells)
    rules, lines = {}, []
    print("\nrules (fitted on the tune half, checked on the check half):")
    for rf in dict.fromkeys(fam_of.values()):
        members = [c for c in cells if fam_of[c["family"]] == rf]
        if not members:
            continue
        tune = [c for c in members if c["split"] == "tune"]
        check = [c for c in members if c["split"] == "check"]
        check2 = [c for c in members if c["split"] == "check2"]
        rounds = [(tune, check, "check")] + ([(tune + check, check2, "fresh check")] if check2 else [])
        last_failed = False
        for k, (fit_on, held, what) in enumerate(rounds):
            rule = fit_rule(table, fit_on, integrators)
            if rule is None:
                print(f"  {rf}: no rule passes every one of the {len(fit_on)} cells fitted on")
                continue
            rules[rf] = rule  # the last round's rule is the family's
            g, b, u, fails = check_rule(table, rule, held)
            gt, bt, ut, _ = check_rule(table, rule, fit_on)
            print(f"  {rf}{' (round 2: fitted on tune + check)' if k else ''}: {describe(rule)}; "
                  f"fitted on {len(fit_on)}: {gt} pass; {what} {g} pass, {b} fail, {u} unknown of {len(held)}")
            for f in fails:
                print(f"      {what} fail: {f}")
            last_failed = b > 0
        if rounds and last_failed and len(rounds) > 1:
            rule = fit_rule(table, members, integrators)
            if rule is not None:
                rules[rf] = rule
                print(f"  {rf} (round 3, the family's rule: fitted on all {len(members)} cells, none held out; "
                      f"the runs below check it at its own steps): {describe(rule)}")

    spaced = [c for c in cells if fam_of[c["family"]] not in DEFAULT_RULES]
    if spaced:
        print("\nsampled roads at another spacing / representation (the ISO road written to a road file):")
        for c in spaced:
            rule = rules.get(fam_of[c["family"]])
            extra = ""
            if rule is not None:
                dt = rule_step(rule, c)
                p, nr, cost = table.status_at(c["id"], rule["integrator"], dt)
                extra = (f"; its rule's {rule['integrator']} {dt * 1e6:g} us: "
                         f"{'pass' if p else 'fail' if p is not None else 'unknown'}"
                         + (f" {100 * nr:.3g}%" if nr is not None else "") + (f" {cost:.3g} s/s" if cost else ""))
            try:
                rep = f"{100 * representation_error(c, folder):.3g}%"
            except Exception as exc:  # noqa: BLE001
                rep = f"not measured ({type(exc).__name__})"
            print(f"  [{c['split']}] {label(c)}: reference vs the 2 cm road's {rep}{extra}", flush=True)

    if args.no_verify:
        return 0
    if args.quick:
        rules = dict(rules, **MEASURED_RULES)
        print("\n--quick: the rules run below are the full map's (MEASURED_RULES), not those fitted above")
    # The new defaults beside today's, run now on every cell (both measured in this process).
    print("\nthe new defaults beside today's, every cell run at both:")
    ver = []
    for c in cells:
        rule = rules.get(fam_of[c["family"]])
        if rule is None or fam_of[c["family"]] not in DEFAULT_RULES:
            continue
        sc, params = scenario_of(c, folder)
        dt = sc.timestep  # the shipped rule's step (qc_mujoco/scenario/defaults.py), run as qc.run's default
        new = measure(c["vehicle"], sc, params)
        old = previous(c["vehicle"], sc, params)
        ver.append((c, new, old))
        if new.get("status") == "ok" and old.get("status") == "ok":
            wrong = [f" {r['missed']} flight(s) wrong" if r["missed"] else "" for r in (new, old)]
            print(f"  [{c['split']}] {label(c)}: new {new['integrator']} {dt * 1e6:g} us {100 * new['nrmse']:.3g}% "
                  f"{new['cost']:.3g} s/s{wrong[0]} | today {old['integrator']} {old['timestep'] * 1e6:g} us "
                  f"{100 * old['nrmse']:.3g}% {old['cost']:.3g} s/s{wrong[1]}", flush=True)
        else:
            print(f"  {label(c)}: new {new.get('status')} {new.get('why', '')} | today {old.get('status')}")
    # Appended to the rows measured here; with --from, written beside (the input is not touched).
    with (rows_path if not args.from_file else folder / "verify.jsonl").open("a" if not args.from_file else "w") as fh:
        for c, new, old in ver:
            fh.write(json.dumps(dict(cell=c["id"], phase="verify", new=new, old=old)) + "\n")

    ok = [(c, n, o) for c, n, o in ver if n.get("status") == "ok" and o.get("status") == "ok"]
    worst_new = max((n["nrmse"] for _, n, _ in ok), default=math.nan)
    missed_new = sum(n["missed"] for _, n, _ in ok)
    worst_old = max((o["nrmse"] for _, _, o in ok), default=math.nan)
    eng_new = sum(n["engine_s"] for _, n, _ in ok)
    eng_old = sum(o["engine_s"] for _, _, o in ok)
    print("\ntargets:")
    print(f"  new defaults over the map ({len(ok)} cells): worst displacement NRMSE {100 * worst_new:.3g}% "
          f"(<= 1%: {'yes' if worst_new <= TARGET else 'NO'}), flights wrong (missed, spurious or late) {missed_new} "
          f"(0: {'yes' if missed_new == 0 else 'NO'}); today's worst {100 * worst_old:.3g}%")
    print(f"  MuJoCo cost over the map: new {eng_new:.2f} s, today {eng_old:.2f} s, ratio {eng_new / eng_old:.3f} "
          f"(<= 1/3: {'yes' if eng_new <= eng_old / 3 else 'NO'})")
    for fam in dict.fromkeys(c["family"] for c, _, _ in ok):
        fam_ok = [(n, o) for c, n, o in ok if c["family"] == fam]
        a, b = sum(n["engine_s"] for n, _ in fam_ok), sum(o["engine_s"] for _, o in fam_ok)
        print(f"    {fam:<12} {len(fam_ok):3d} cells: new {a:7.2f} s, today {b:7.2f} s, ratio {a / b:.3f}; "
              f"worst NRMSE new {100 * max(n['nrmse'] for n, _ in fam_ok):.3g}%, "
              f"today {100 * max(o['nrmse'] for _, o in fam_ok):.3g}%")
    issue = [(c, n, o) for c, n, o in ok if c.get("issue")]
    for c, n, o in issue:
        print(f"  the issue's pothole ({label(c)}): new {n['integrator']} {n['timestep'] * 1e6:g} us "
              f"{100 * n['nrmse']:.3g}% {n['verdict']} (<= 1%: {'yes' if n['nrmse'] <= TARGET else 'NO'}); "
              f"today {100 * o['nrmse']:.3g}% {o['verdict']}")
    if "iso_road" in rules and "pothole" in rules:
        iso = dict(family="iso_road", vehicle="ev", road_class="C", seed=0, speed=20.0)
        pot = dict(family="pothole", vehicle="ev", speed=5.0, depth=0.1, length=0.6, ramp=0.0)
        got = {}
        for name, c in (("iso_road", iso), ("pothole", pot)):
            rule = rules[fam_of[c["family"]]]
            sc, _ = scenario_of(c, folder)
            feature_height(c, sc)
            got[name] = measure("ev", sc, None)  # the shipped default
        sc, _ = scenario_of(pot, folder)
        got["pothole_today"] = previous("ev", sc, None)
        i, p, q = got["iso_road"], got["pothole"], got["pothole_today"]
        if i.get("status") == "ok" and q.get("status") == "ok":
            print(f"  (today's pothole default, RK4 {q['timestep'] * 1e6:g} us: {q['cost']:.3g} s/s; the ISO road's "
                  f"new default costs {i['cost'] / q['cost']:.2f}x that)")
        if i.get("status") == "ok" and p.get("status") == "ok":
            print(f"  ISO road (EV, class C, 20 m/s) at its default {i['integrator']} {i['timestep'] * 1e6:g} us: "
                  f"{i['cost']:.3g} s/s; pothole (EV, 5 m/s) at its default {p['integrator']} "
                  f"{p['timestep'] * 1e6:g} us: {p['cost']:.3g} s/s; ratio {i['cost'] / p['cost']:.2f} "
                  f"(<= 3: {'yes' if i['cost'] <= 3 * p['cost'] else 'NO'})")
    print(f"\nrows: {rows_path}; {time.perf_counter() - t_start:.0f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
