"""The public Python API: one scenario, end to end, in a single call.

    >>> import qc_mujoco as qc
    >>> result = qc.run("ev", "pothole", speed=2.0)
    >>> result.verdict, result.comparison.channels["body_disp"].nrmse

Names match the command line's (``qc-mujoco run --vehicle ev --scenario pothole --speed 2``):
``run`` builds the scenario with :func:`make_scenario`, resolves the parameters, runs MuJoCo
and the reference on the same input and time grid, and grades one against the other.

Every bad argument raises :class:`qc_mujoco.QcError` (types: qc_mujoco.arguments) naming the
argument and what it allows, before any work. :func:`run`'s :class:`RunResult` is the runner's
plain data with thin methods that call the renderers (fileio.summary, recording).
"""

from __future__ import annotations

import dataclasses
import difflib
import os
from collections.abc import Mapping
from pathlib import Path

from linear_ref import QuarterCarParams
from qc_mujoco.analyses import advice as advice_of
from qc_mujoco import arguments
from qc_mujoco.sim import model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.fileio import summary
from qc_mujoco.errors import QcError
from qc_mujoco.pipeline import cache as run_cache

__all__ = ["RunResult", "find_settings", "make_scenario", "run"]

# qc.run's own arguments (its scenario options are scenarios.OPTIONS).
RUN_ARGUMENTS = ("vehicle", "scenario", "params", "integrator", "timestep", "duration", "tolerance", "threads",
                 "cache", "advice")


@dataclasses.dataclass(frozen=True)
class RunResult(runner.RunResult):
    """What :func:`run` returns: a runner.RunResult (the same fields, see there) with
    ``to_dict()``, ``summary()`` and ``save_recording(path)``, and ``settings_advice``: the
    advice.Ladder of settings graded on its scenario (None unless ``run(..., advice=True)``)."""

    settings_advice: advice_of.Ladder | None = None

    def to_dict(self) -> dict:
        """The run as one JSON-safe dict: what ``qc-mujoco run --json`` prints (summary.to_dict)."""
        return summary.to_dict(self)

    def summary(self) -> str:
        """The plain-text table that ``qc-mujoco run`` prints (summary.format_run)."""
        return summary.format_run(self)

    def save_recording(self, path) -> Path:
        """Write the run's Rerun recording to ``path`` (.rrd, atomically; recording.save);
        returns the path."""
        from qc_mujoco import recording  # Rerun's import (~0.5 s): only when a recording is asked for

        return recording.save(self, path)


def _public(result: runner.RunResult, ladder: advice_of.Ladder | None = None) -> RunResult:
    """``result`` as a :class:`RunResult` (the same field values, not copies), with ``ladder``."""
    fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(runner.RunResult)}
    return RunResult(**fields, settings_advice=ladder)


def make_scenario(name: str, **options) -> scenarios.Scenario:
    """The scenario ``name`` (see ``qc_mujoco.scenario.scenarios.SCENARIOS``) with its options, in
    SI units as the command line's (``speed`` [m/s], ``depth`` [m], ``duration`` [s],
    ``tolerance`` [NRMSE fraction], ...). Unknown names, unknown options and options that
    do not apply raise :class:`qc_mujoco.QcError` naming what is allowed."""
    _check_keywords(options, scenarios.OPTIONS, "qc.make_scenario takes the options", suggest=scenarios.OPTIONS)
    return scenarios.make(name, **options)


def run(vehicle: str = "ev", scenario: str | scenarios.Scenario = "pothole", *,
        params: QuarterCarParams | Mapping[str, float] | None = None, integrator: str | None = None,
        timestep: float | None = None, duration: float | None = None, tolerance: float | None = None,
        threads: int = 1, cache: bool | str | os.PathLike | None = None, advice: bool = False,
        **scenario_options) -> RunResult:
    """Run one scenario in MuJoCo and in the reference, and compare them.

    Args:
      vehicle: 'ice' or 'ev' (the paper's Table 2 parameter sets).
      scenario: a scenario name, or a :class:`Scenario` from :func:`make_scenario` (then
        ``duration``, ``tolerance`` and ``scenario_options`` must not be given).
      params: a QuarterCarParams to simulate instead of the vehicle's preset, or a mapping of
        field -> value [SI] overriding some of the preset's fields (what ``--set`` does).
      integrator: MuJoCo integrator name (``qc_mujoco.sim.model.INTEGRATORS``; default: the
        scenario's, Euler on terrain and RK4 otherwise: ``qc_mujoco.scenario.defaults``).
      timestep: MuJoCo timestep [s] (default: the scenario's, measured per scenario family).
      duration: simulated time [s] (default: the scenario's).
      tolerance: displacement NRMSE bound for a pass (default: the scenario's).
      threads: CPU threads for MuJoCo (default 1, at most 2 used). The error budget's
        kinematic twin is computed from exact integrator maps (qc_mujoco.sim.twin); only where it
        must be rolled out (it reaches a suspension stop) does it roll out beside the run with
        2. The results are the same. Keep 1 when running many at once (a process pool).
      cache: the run cache (qc_mujoco.pipeline.cache). None or False (the default): none,
        the run is computed; True: the user's cache folder (``qc-mujoco cache info``
        names it); a folder path: that folder (created if new). A run asked for again is
        then read back, identical but for ``cached`` (True) and the timing it reports
        (the original run's engine time), and a new one is stored.
      advice: also grade a few other settings on this scenario (qc_mujoco.analyses.advice.advise:
        on a fail, the cheapest setting found to pass it; on a pass, a cheaper one that
        still passes), through the same cache; the result's ``settings_advice``. Off by
        default: on a fail it costs several runs (a few times the run's time).
      **scenario_options: the scenario's own options (speed, depth, length, height, ...).

    Returns:
      RunResult: ``.verdict``, ``.comparison``, ``.to_dict()`` (what ``--json`` prints),
      ``.summary()`` (the table) and ``.save_recording(path)`` (a Rerun file).

    Raises:
      QcError: for any bad argument (see the module docstring), before any simulation.
    """
    _check_keywords(scenario_options, tuple(o for o in scenarios.OPTIONS if o not in RUN_ARGUMENTS),
                    f"qc.run takes {', '.join(RUN_ARGUMENTS)} and the scenario options",
                    suggest=RUN_ARGUMENTS + scenarios.OPTIONS)
    vehicle = arguments.name("vehicle", vehicle, model.VEHICLES)
    resolved = runner.resolve_params(vehicle, params)
    integrator = None if integrator is None else arguments.name("integrator", integrator, model.INTEGRATORS)
    timestep = None if timestep is None else runner.check_timestep(timestep)
    threads = arguments.whole("threads", threads, lo=1)
    _check_cache(cache)
    if type(advice) is not bool:
        raise QcError(f"advice must be True or False, got {arguments.describe(advice)}")
    if isinstance(scenario, scenarios.Scenario):
        given = dict(scenario_options, duration=duration, tolerance=tolerance)
        extra = sorted(k for k, v in given.items() if v is not None)
        if extra:
            raise QcError(f"options {', '.join(extra)} apply to a scenario name, not to a built Scenario "
                          f"(pass them to make_scenario instead)")
        sc = scenario
    elif isinstance(scenario, str):
        sc = make_scenario(scenario, duration=duration, tolerance=tolerance, **scenario_options)
    else:
        raise QcError(f"scenario must be a scenario name ({', '.join(scenarios.SCENARIOS)}) or a Scenario from "
                      f"make_scenario, got {arguments.describe(scenario)}")
    prepared = runner.prepare(vehicle, sc, params=resolved, integrator=integrator, timestep=timestep)
    store = run_cache.open_cache(cache)  # after every other check: a bad run leaves no new folder
    if store is None:
        result = runner.execute(vehicle, sc, prepared, threads=threads)
    else:
        key = run_cache.run_key(vehicle, sc, prepared)
        result = store.get(key) or store.put(key, runner.execute(vehicle, sc, prepared, threads=threads))
    return _public(result, advice_of.advise(result, cache=cache) if advice else None)


def find_settings(vehicle: str = "ev", scenario: str | scenarios.Scenario = "pothole", *,
                  workers: int | None = None, **run_arguments) -> advice_of.Ladder:
    """The full ladder of settings on one scenario (qc_mujoco.analyses.advice.find_settings; what
    ``qc-mujoco run --find-settings`` prints): :func:`run` with ``run_arguments`` (its
    arguments but ``advice``; the integrator and timestep are the ladder's start), then
    every integrator of advice.INTEGRATORS at twice, once and half its step, each refined
    by its own fitted order. ``workers``: rungs run at once (default
    advice.default_workers(): two where a core is left beside them).

    Returns:
      advice.Ladder: ``.rungs`` (each an advice.Rung: integrator, timestep [s], verdict,
      NRMSE, flights, cost [MuJoCo s per simulated s]), ``.cheapest_pass``, ``.front``,
      ``.save_plot(path)``.
    """
    if "advice" in run_arguments:
        raise QcError("find_settings grades the settings itself: it takes qc.run's arguments but advice")
    if workers is not None:
        workers = arguments.whole("workers", workers, lo=1)
    result = run(vehicle, scenario, **run_arguments)
    return advice_of.find_settings(result, cache=run_arguments.get("cache"), workers=workers)


def _check_cache(cache) -> None:
    """QcError unless ``cache`` is None, a bool or a non-empty folder path (str or os.PathLike)."""
    if cache is None or type(cache) is bool:
        return
    if not isinstance(cache, (str, os.PathLike)) or isinstance(cache, bytes):
        raise QcError(f"cache must be None or False (no cache), True (the user's cache folder) or a folder path, "
                      f"got {arguments.describe(cache)}")
    if not os.fspath(cache):
        raise QcError("cache folder name is empty; give a folder, or no cache (cache=False, --no-cache)")


def _check_keywords(given: dict, allowed: tuple, what: str, *, suggest: tuple) -> None:
    """QcError for a keyword that is not in ``allowed``: it lists them (``what`` says whose
    they are) and the closest name of ``suggest``, if one is close."""
    for key in given:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), suggest, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise QcError(f"unknown option {key!r}{hint}; {what}: {', '.join(allowed)}")
