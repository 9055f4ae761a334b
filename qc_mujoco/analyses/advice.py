"""What would pass: a ladder of (integrator, timestep) settings, each graded in full on the run's
own scenario (through the run cache where the run used it), its cost the rollout's measured wall
time per simulated second [s/s]; a predicted step is reported only once run. :func:`advise`, on a
fail: half the step and the other integrators, then the step that the order fitted to the two
NRMSEs (e(dt) / e(dt/2) = 2^p) predicts for half the tolerance, then halving while nothing passes;
on a pass: the settings that should cost less (STEP_COST), cheapest first, up to the first pass.
:func:`find_settings`: every integrator at 2 dt, dt, dt / 2, its predicted step and halving, two
rungs at a time in threads where a core is spare (the rollout releases the GIL)."""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from qc_mujoco.pipeline import runner
from qc_mujoco.errors import DivergenceError, QcError
from qc_mujoco.fileio import files
from qc_mujoco.fileio.formatting import nan_to_zero, percent, quantity
from qc_mujoco.pipeline import cache as run_cache

__all__ = ["INTEGRATORS", "Ladder", "Rung", "advise", "find_settings", "fitted_order", "predicted_step"]

INTEGRATORS = ("RK4", "Euler", "implicitfast", "implicit")  # the ladder's; discrete is implicit's older twin
TARGET_FRACTION = 0.5  # a predicted step aims at half the tolerance: the fitted order is only asymptotic
REFINE_ROUNDS = 3  # rounds of predicted, then halved, steps after the first grid
MIN_FRACTION = 1 / 64  # no rung below 1/64 of the run's step...
MAX_FACTOR = 4.0  # ...nor a predicted one above 4x it
MAX_STEPS = 2_000_000  # nor one with more steps than this (as the divergence hint's)
PASS_TRIES = 3  # after a pass: the cheapest-looking settings tried, up to the first that passes
# MuJoCo's cost per step relative to Euler's (measured on the default pothole, rungs run one
# after another: RK4 0.076, Euler 0.021, implicitfast 0.023, implicit 0.029 s per simulated
# second at 0.25 ms): the order in which a pass's cheaper settings are tried, never a cost reported.
STEP_COST = {"RK4": 3.6, "Euler": 1.0, "implicitfast": 1.1, "implicit": 1.4, "discrete": 1.4}
ORDER_RANGE = (0.5, 8.0)  # a fitted order is clipped to this: two noisy NRMSEs can give anything
MARKERS = {"RK4": "o", "Euler": "s", "implicitfast": "^", "implicit": "v", "discrete": "D"}  # the plot's


@dataclass(frozen=True)
class Rung:
    """One setting graded: timestep [s]; role: why it was run; verdict 'pass', 'fail', 'diverged'
    or 'refused' (before simulating, ``note`` says why); nrmse: the worst displacement NRMSE, on
    ``worst``; flights_agree None for kinematic runs; cost: rollout wall time per simulated
    second [s/s] (a cached run's own). nan/''/None unless run."""

    integrator: str
    timestep: float
    role: str
    verdict: str
    nrmse: float = math.nan
    worst: str = ""
    flights_agree: bool | None = None
    cost: float = math.nan
    cached: bool = False
    note: str = ""

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"


@dataclass(frozen=True)
class Ladder:
    """The rungs graded on one scenario (duration [s]), the run's first, in the order run; target:
    the NRMSE a predicted step aims at; full: find_settings'; predicted: integrator -> step [s]."""

    vehicle: str
    scenario: str
    options: dict
    duration: float
    tolerance: float
    target: float
    full: bool
    rungs: tuple
    orders: dict = field(default_factory=dict)
    predicted: dict = field(default_factory=dict)

    @property
    def run(self) -> Rung:
        return self.rungs[0]

    @property
    def cheapest_pass(self) -> Rung | None:
        return min((r for r in self.rungs if r.passed and not math.isnan(r.cost)), key=lambda r: r.cost,
                   default=None)

    @property
    def cheaper_pass(self) -> Rung | None:
        best = self.cheapest_pass
        return best if best is not None and best is not self.run and best.cost < self.run.cost else None

    @property
    def front(self) -> tuple:
        """The speed-accuracy front: rungs run, by cost, each more accurate than every cheaper one."""
        out, best = [], math.inf
        for r in sorted((r for r in self.rungs if not math.isnan(r.cost)), key=lambda r: r.cost):
            if nan_to_zero(r.nrmse) < best:
                out.append(r)
                best = nan_to_zero(r.nrmse)
        return tuple(out)

    def save_plot(self, path: str | os.PathLike) -> Path:
        """The speed-accuracy front as the PNG ``path`` (atomically): every rung run, cost [s/s]
        against worst NRMSE, a marker per integrator, the front and the tolerance; returns it."""
        from matplotlib.figure import Figure  # matplotlib only when drawing

        path = Path(path)
        files.check_file_target(path, what="the settings plot")
        run = [r for r in self.rungs if not math.isnan(r.cost) and r.nrmse > 0]
        fig = Figure(figsize=(7, 4.5))
        ax = fig.subplots()
        for integrator in dict.fromkeys(r.integrator for r in run):
            mine = [r for r in run if r.integrator == integrator]
            ax.scatter([r.cost for r in mine], [r.nrmse for r in mine], marker=MARKERS.get(integrator, "o"),
                       label=integrator, facecolors=["C2" if r.passed else "C3" for r in mine],
                       edgecolors="k")
            for r in mine:
                ax.annotate(quantity(r.timestep, "ms", "g"), (r.cost, r.nrmse), fontsize=7, xytext=(4, 3),
                            textcoords="offset points")
        front = [r for r in self.front if r.nrmse > 0]
        ax.plot([r.cost for r in front], [r.nrmse for r in front], "k--", lw=0.8, label="front")
        ax.axhline(self.tolerance, color="C3", lw=0.8, label=f"tolerance {percent(self.tolerance, 'g')}")
        ax.set(xscale="log", yscale="log", xlabel="cost: MuJoCo seconds per simulated second (measured)",
               ylabel="worst displacement NRMSE",
               title=f"{self.vehicle.upper()} {self.scenario}: settings (green: pass, red: fail)")
        ax.legend(fontsize=8)
        with files.atomic_path(path, what="the settings plot") as tmp:
            fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
        return path


def fitted_order(coarse: float, fine: float, ratio: float = 2.0) -> float:
    """The order p of an error e ~ C dt^p from its values at dt and dt / ratio (nan: it does not fall)."""
    if not (coarse > 0 and fine > 0 and math.isfinite(coarse) and math.isfinite(fine)) or fine >= coarse:
        return math.nan
    return math.log(coarse / fine) / math.log(ratio)


def predicted_step(timestep: float, error: float, order: float, target: float) -> float:
    """The timestep [s] at which ``error`` at ``timestep`` falling at ``order`` reaches
    ``target``, rounded down to two significant digits (nan without an order)."""
    if math.isnan(order) or not error > 0:
        return math.nan
    order = min(max(order, ORDER_RANGE[0]), ORDER_RANGE[1])
    step = timestep * (target / error) ** (1 / order)
    scale = 10.0 ** (math.floor(math.log10(step)) - 1)
    return float(f"{math.floor(step / scale + 1e-9) * scale:.2g}")


def advise(result, *, cache=None, workers: int = 1) -> Ladder:
    """The short ladder after ``result`` (a runner.RunResult); ``workers`` 1: one rung after another
    as the run was, so that costs compare (two at once on a busy 2-core machine cost up to twice)."""
    grader = _Grader(result, cache, workers)
    dt, own = result.timestep, result.integrator
    if result.verdict == "pass":
        cost = {(i, f * dt): STEP_COST[i] / (f * dt) for i in dict.fromkeys((own, *INTEGRATORS))
                for f in (2.0, 1.0)}
        cheaper = sorted((a for a in cost if cost[a] < STEP_COST[own] / dt), key=cost.get)
        for integrator, step in cheaper[:PASS_TRIES]:
            grader.grade([(integrator, step, "twice the step" if integrator == own else
                           "another integrator" + (" at twice the step" if step > dt else " at the run's step"))])
            if grader.rungs[-1].passed:
                break
        return grader.ladder(full=False)
    grader.grade([(own, dt / 2, "half the step")]
                 + [(i, dt, "another integrator at the run's step") for i in INTEGRATORS if i != own])
    step = grader.prediction(own, dt)  # None: nothing to learn from it, as half the step passes
    passed = [r.timestep for r in grader.of(own) if r.passed]
    if step is not None or passed:
        step = max(passed) if step is None else step
        how = "predicted" if own in grader.predicted else "passing" if step in passed else "halved"
        grader.grade([(i, step, f"another integrator at {own}'s {how} step" if i != own else
                       "predicted by the fitted order" if how == "predicted" else "half the smallest failing step")
                      for i in INTEGRATORS])
    for _ in range(REFINE_ROUNDS - 1):
        if any(r.passed for r in grader.rungs) or (step := grader.halved(own)) is None:
            break
        grader.grade([(own, step, "half the smallest failing step")])
    return grader.ladder(full=False)


def find_settings(result, *, cache=None, workers: int | None = None) -> Ladder:
    """The full ladder after ``result`` (a runner.RunResult)."""
    grader = _Grader(result, cache, workers)
    dt = result.timestep
    grader.grade([(i, f * dt, role) for i in INTEGRATORS
                  for f, role in ((2.0, "twice the step"), (1.0, "the run's step"), (0.5, "half the step"))])
    grader.grade([(i, step, "predicted by the fitted order") for i in INTEGRATORS
                  for step in [grader.prediction(i, dt)] if step is not None])
    for _ in range(REFINE_ROUNDS - 1):
        asks = [(i, step, "half the smallest failing step") for i in INTEGRATORS
                if not any(r.passed for r in grader.of(i)) for step in [grader.halved(i)] if step is not None]
        if not asks:
            break
        grader.grade(asks)
    return grader.ladder(full=True)


class _Grader:
    """The rungs of one ladder, graded as asked."""

    def __init__(self, result, cache, workers):
        self.result, self.scenario = result, result.scenario
        self.store = run_cache.open_cache(cache)
        # None: min(2, CPUs - 1), at least 1: on a loaded 2-core machine two at once took longer than
        # one after another (the narrow pothole's 12 rungs: 4.8 s against 3.8 s) and doubled each cost.
        self.workers = max(1, min(2, (os.cpu_count() or 1) - 1)) if workers is None else max(1, int(workers))
        self.rungs = [_rung(result, "the run")]
        self.orders, self.predicted = {}, {}
        self.target = TARGET_FRACTION * self.scenario.tolerance

    def of(self, integrator: str) -> list:
        return [r for r in self.rungs if r.integrator == integrator]

    def find(self, integrator: str, timestep: float) -> Rung | None:
        return next((r for r in self.of(integrator) if math.isclose(r.timestep, timestep, rel_tol=1e-9)), None)

    def grade(self, asks) -> None:
        """Grade the (integrator, timestep, role) asked that are new and in range."""
        new, seen = [], set()
        for integrator, timestep, role in asks:
            key = (integrator, float(f"{timestep:.12g}"))
            if key in seen or self.find(*key) is not None or not self._in_range(key[1]):
                continue
            seen.add(key)
            new.append((*key, role))
        if self.workers == 1 or len(new) <= 1:
            self.rungs += [self._grade_one(*a) for a in new]
            return
        with ThreadPoolExecutor(min(self.workers, len(new))) as pool:
            self.rungs += list(pool.map(lambda a: self._grade_one(*a), new))

    def prediction(self, integrator: str, dt: float) -> float | None:
        """The step that ``integrator``'s order fitted at dt and dt / 2 predicts (None: nothing new)."""
        coarse, fine = self.find(integrator, dt), self.find(integrator, dt / 2)
        if coarse is None or fine is None:
            return None
        order = fitted_order(coarse.nrmse, fine.nrmse)
        self.orders[integrator] = order
        step = predicted_step(dt, coarse.nrmse, order, self.target)
        if math.isnan(step):
            return self.halved(integrator)
        step = self._useful(integrator, step)
        if step is not None:
            self.predicted[integrator] = step
        return step

    def halved(self, integrator: str) -> float | None:
        """Half the smallest step at which ``integrator`` failed (None: nothing to learn)."""
        failed = [r.timestep for r in self.of(integrator) if not r.passed]
        return self._useful(integrator, min(failed) / 2) if failed else None

    def _useful(self, integrator: str, step: float) -> float | None:
        """``step`` below every failing step (else half the smallest), above every passing one, not run."""
        rungs = self.of(integrator)
        failed = [r.timestep for r in rungs if not r.passed]
        if failed and step >= min(failed) * (1 - 1e-9):
            step = min(failed) / 2
        passed_above = any(r.passed and r.timestep >= step * (1 - 1e-9) for r in rungs)
        return None if passed_above or self.find(integrator, step) else step

    def _in_range(self, timestep: float) -> bool:
        dt = self.result.timestep
        return (MIN_FRACTION * dt * (1 - 1e-9) <= timestep <= MAX_FACTOR * dt * (1 + 1e-9)
                and self.scenario.duration / timestep <= MAX_STEPS)

    def _grade_one(self, integrator: str, timestep: float, role: str) -> Rung:
        r = self.result
        try:
            prepared = runner.prepare(r.vehicle, self.scenario, params=r.params, integrator=integrator,
                                      timestep=timestep)
            how = {"engine": r.provenance.get("engine", "mujoco"), "precision": r.provenance.get("precision")}
            if self.store is None:
                return _rung(runner.execute(r.vehicle, self.scenario, prepared, **how), role)
            key = run_cache.run_key(r.vehicle, self.scenario, prepared, **how)
            return _rung(self.store.get(key) or self.store.put(
                key, runner.execute(r.vehicle, self.scenario, prepared, **how)), role)
        except DivergenceError as exc:
            return Rung(integrator, timestep, role, "diverged", note=str(exc))
        except QcError as exc:
            return Rung(integrator, timestep, role, "refused", note=str(exc))

    def ladder(self, *, full: bool) -> Ladder:
        s = self.scenario
        return Ladder(vehicle=self.result.vehicle, scenario=s.name, options=dict(s.options), duration=s.duration,
                      tolerance=s.tolerance, target=self.target, full=full, rungs=tuple(self.rungs),
                      orders=dict(self.orders), predicted=dict(self.predicted))


def _rung(result, role: str) -> Rung:
    c, worst = result.comparison, result.comparison.worst_displacement
    return Rung(result.integrator, float(result.timestep), role, c.verdict, nrmse=c.channels[worst].nrmse,
                worst=worst, flights_agree=None if c.flights is None else bool(c.flights.agree),
                cost=result.engine.wall_time_s / result.scenario.duration, cached=bool(result.cached))
