"""The public Python API: one scenario, end to end, in a single call.

    >>> import qc_mujoco as qc
    >>> result = qc.run("ev", "pothole", speed=2.0)
    >>> result.verdict, result.comparison.channels["body_disp"].nrmse

Names match the command line's (``qc-mujoco run --vehicle ev --scenario pothole --speed 2``).
A bad argument raises a one-line :class:`qc_mujoco.QcError` naming it, before any work.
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
from qc_mujoco.sim import engines, model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.fileio import summary
from qc_mujoco.errors import QcError
from qc_mujoco.pipeline import cache as run_cache

__all__ = ["RunResult", "find_settings", "make_scenario", "run"]

# qc.run's own arguments (its scenario options are scenarios.OPTIONS).
RUN_ARGUMENTS = ("vehicle", "scenario", "params", "integrator", "timestep", "duration", "tolerance", "threads",
                 "cache", "advice", "engine", "precision", "on_result")


@dataclasses.dataclass(frozen=True)
class RunResult(runner.RunResult):
    """A runner.RunResult with methods and ``settings_advice`` (an advice.Ladder, if asked for)."""

    settings_advice: advice_of.Ladder | None = None

    def to_dict(self) -> dict:
        """What ``qc-mujoco run --json`` prints."""
        return summary.to_dict(self)

    def summary(self) -> str:
        """The table that ``qc-mujoco run`` prints."""
        return summary.format_run(self)

    def save_recording(self, path) -> Path:
        """Write the run's Rerun recording to ``path`` (.rrd, atomically); returns the path."""
        from qc_mujoco import recording  # Rerun's import (~0.5 s): only when a recording is asked for

        return recording.save(self, path)


def make_scenario(name: str, **options) -> scenarios.Scenario:
    """The scenario ``name`` (scenarios.SCENARIOS), options in SI units (``speed`` [m/s], ...)."""
    _check_keywords(options, scenarios.OPTIONS, "qc.make_scenario takes the options", suggest=scenarios.OPTIONS)
    return scenarios.make(name, **options)


def run(vehicle: str = "ev", scenario: str | scenarios.Scenario = "pothole", *,
        params: QuarterCarParams | Mapping[str, float] | None = None, integrator: str | None = None,
        timestep: float | None = None, duration: float | None = None, tolerance: float | None = None,
        threads: int = 1, cache: bool | str | os.PathLike | None = None, advice: bool = False,
        engine: str = engines.DEFAULT, precision: str | None = None, on_result=None, **scenario_options) -> RunResult:
    """Run one scenario in an engine and in the exact reference, and compare them.

    Args:
      vehicle: 'ice' or 'ev' (the paper's Table 2 parameter sets).
      scenario: a name, or a Scenario from :func:`make_scenario` (then no scenario options).
      params: a QuarterCarParams, or a mapping field -> value [SI] over the preset (``--set``).
      integrator, timestep [s], duration [s], tolerance (displacement NRMSE): the scenario's.
      threads: CPU threads for MuJoCo C (at most 2 used; keep 1 when running many at once).
      cache: None or False (default), none; True, the user's cache folder; a folder path. A run
        asked for again is read back, identical but for ``cached`` and timing.
      advice: also grade a few other settings (``settings_advice``; costs several runs).
      engine: 'mujoco' (C), 'mjx' or 'warp' (the latter two are extras).
      precision: 'float64' or 'float32'; None: the engine's default (float32 for warp only).
      on_result: called with the graded run (a runner.RunResult) before it is stored in the cache:
        ``qc-mujoco run`` hands it to its recording's writer first (storing takes ~35 ms).
      **scenario_options: the scenario's own options (speed, depth, length, height, ...).
    """
    _check_keywords(scenario_options, tuple(o for o in scenarios.OPTIONS if o not in RUN_ARGUMENTS),
                    f"qc.run takes {', '.join(RUN_ARGUMENTS)} and the scenario options",
                    suggest=RUN_ARGUMENTS + scenarios.OPTIONS)
    resolved = runner.resolve_params(vehicle, params)  # the vehicle's name checked first
    integrator = None if integrator is None else arguments.name("integrator", integrator, model.INTEGRATORS)
    timestep = None if timestep is None else runner.check_timestep(timestep)
    threads = arguments.whole("threads", threads, lo=1)
    engines.get(engine, precision)
    run_cache.folder_of(cache)
    if type(advice) is not bool:
        raise QcError(f"advice must be True or False, got {arguments.describe(advice)}")
    if on_result is not None and not callable(on_result):
        raise QcError(f"on_result must be None or a function of the RunResult, got {arguments.describe(on_result)}")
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
    how = {"engine": engine, "precision": precision}
    key = None if store is None else run_cache.run_key(vehicle, sc, prepared, **how)
    result = (store and store.get(key)) or runner.execute(vehicle, sc, prepared, threads=threads, **how)
    if on_result is not None:
        on_result(result)
    if store is not None and not result.cached:
        store.put(key, result)
    fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(runner.RunResult)}
    return RunResult(**fields, settings_advice=advice_of.advise(result, cache=cache) if advice else None)


def find_settings(vehicle: str = "ev", scenario: str | scenarios.Scenario = "pothole", *,
                  workers: int | None = None, **run_arguments) -> advice_of.Ladder:
    """The advice.Ladder of settings on one scenario (``run --find-settings``): :func:`run`, then each
    integrator of advice.INTEGRATORS at twice, once and half its step, refined, ``workers`` at once."""
    if "advice" in run_arguments:
        raise QcError("find_settings grades the settings itself: it takes qc.run's arguments but advice")
    workers = None if workers is None else arguments.whole("workers", workers, lo=1)
    result = run(vehicle, scenario, **run_arguments)
    return advice_of.find_settings(result, cache=run_arguments.get("cache"), workers=workers)


def _check_keywords(given: dict, allowed: tuple, what: str, *, suggest: tuple) -> None:
    """QcError for a keyword not in ``allowed``, listing them and the closest of ``suggest``."""
    for key in (k for k in given if k not in allowed):
        close = difflib.get_close_matches(str(key), suggest, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise QcError(f"unknown option {key!r}{hint}; {what}: {', '.join(allowed)}")
