"""``qc-mujoco run``: one scenario in an engine and in the exact reference, compared: everything
checkable is checked before any simulation, then qc_mujoco.api runs it."""

from __future__ import annotations

import dataclasses
import json
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

# MuJoCo's bindings load an OpenGL backend (glfw: 0.1-0.3 s of a 2 s run, measured here) when
# imported, unless MUJOCO_GL disables it; a run renders nothing. Set only while the imports
# below run (the environment is as it was afterwards); a MUJOCO_GL of the user's is kept.
_GL_UNSET = "MUJOCO_GL" not in os.environ
if _GL_UNSET:
    os.environ["MUJOCO_GL"] = "disable"
try:
    from linear_ref import QuarterCarParams
    from qc_mujoco.analyses import advice
    from qc_mujoco import api, recording
    from qc_mujoco.recording import background
    from qc_mujoco.fileio import files, paramfile, resources, summary
    from qc_mujoco.sim import engines, model
    from qc_mujoco.scenario import scenarios
    from qc_mujoco.pipeline import runner
    from qc_mujoco.cli import Formatter, add_cache_options, cache_option
    from qc_mujoco.errors import DivergenceError, QcError
finally:
    if _GL_UNSET:
        del os.environ["MUJOCO_GL"]

EXIT_PASS, EXIT_FAIL, EXIT_ERROR = 0, 1, 2
# The scenario options, as argparse names them (api.make_scenario's keywords).
SCENARIO_OPTIONS = ("speed", "depth", "length", "height", "target", "force", "frequency", "duration", "ramp",
                    "tolerance", "representation", "road_class", "seed", "spacing", "road", "road_offset")
SETTINGS_DIR = "out/settings"  # the settings front's PNG where there is no recording to put it beside

EPILOG = f"""\
exit status:
  {EXIT_PASS}  the verdict is pass
  {EXIT_FAIL}  the verdict is anything else: fail
  {EXIT_ERROR}  bad input (one line on stderr, before any simulation where it can be
     known before) or a runtime error (MuJoCo diverged, output or recording not written)

examples:
  qc-mujoco run --scenario road --road profile.csv --speed 10
  qc-mujoco params --vehicle ev > my_ev.toml; qc-mujoco run --params my_ev.toml --set m_wheel=60
"""


def register(add_parser) -> None:
    p = add_parser(
        description="Run one scenario in MuJoCo and in the exact reference on the same input and time grid "
                    "(terrain: the piecewise-linear model whose tyre can leave the road; kinematic roads and "
                    "forces: the linear model), and print engine vs reference per channel, flights, the linear "
                    "model's own error, and a verdict (pass / fail). Writes a Rerun recording (see --rrd).",
        epilog=EPILOG, formatter_class=Formatter,
    )
    p.add_argument("--vehicle", default="ev", choices=model.VEHICLES, help="parameter set (Table 2 of the paper)")
    p.add_argument("--scenario", default="pothole", metavar="NAME",
                   help=f"one of: {', '.join(scenarios.SCENARIOS)}")
    p.add_argument("--speed", type=float, metavar="M_PER_S",
                   help="forward speed, terrain scenarios [pothole, bump 0.5; iso_road, road 20]")
    p.add_argument("--depth", type=float, metavar="M", help="pothole depth [default 0.1]")
    p.add_argument("--length", type=float, metavar="M", help="pothole opening [0.6] or bump length [3.7]")
    p.add_argument("--ramp", type=float, metavar="M", help="horizontal run of each pothole edge [default 0: sharp]")
    p.add_argument("--height", type=float, metavar="M",
                   help="road_step height (negative: down) [0.1], sine/chirp amplitude [0.02/0.01], bump height [0.08]")
    p.add_argument("--frequency", type=float, metavar="HZ", help="sine frequency [default 1.5]")
    p.add_argument("--target", metavar="MASS", help="force_step target: seat, body or wheel [default body]")
    p.add_argument("--force", type=float, metavar="N", help="force_step force, upward positive [default -1000]")
    p.add_argument("--road-class", metavar="A-H", help="iso_road: ISO 8608 class [default C]")
    p.add_argument("--seed", type=int, metavar="N", help="iso_road: seed of the random road [default 0]")
    p.add_argument("--spacing", type=float, metavar="M",
                   help="iso_road: the heightfield's grid, 0.02-0.17 [default 0.1]")
    p.add_argument("--road", metavar="FILE",
                   help="road: the road profile, CSV (distance [m], height [m]) or OpenCRG (.crg); heights "
                        "are taken relative to its start, where the car comes off a flat lead-in")
    p.add_argument("--road-offset", type=float, metavar="M",
                   help="road, OpenCRG only: long section this far left of the reference line [default 0]")
    p.add_argument("--terrain", dest="representation", metavar="KIND",
                   help="terrain geometry: boxes or heightfield [pothole, bump: boxes; iso_road: heightfield; "
                        "road: heightfield on a uniform grid, else boxes]")
    p.add_argument("--integrator", metavar="NAME",
                   help=f"one of: {', '.join(model.INTEGRATORS)} [default: terrain Euler, kinematic and force RK4]")
    p.add_argument("--timestep", type=float, metavar="S",
                   help="MuJoCo timestep [default: terrain: from the feature's height, length and speed, "
                        "62.5 us to 1 ms (README: Defaults); kinematic and force scenarios 0.001]")
    p.add_argument("--duration", type=float, metavar="S",
                   help="simulated time [default: per scenario; road: to the end of the file]")
    p.add_argument("--tolerance", type=float, metavar="NRMSE",
                   help="displacement NRMSE bound for a pass [kinematic 0.01, terrain 0.02]")
    p.add_argument("--engine", default="mujoco", metavar="NAME",
                   help="the engine under test: mujoco (C), mjx or warp (pip install -e '.[mjx,warp]')")
    p.add_argument("--precision", metavar="NAME",
                   help="float64 or float32 [default: the engine's: float64, warp float32]")
    p.add_argument("--params", metavar="FILE.toml",
                   help="parameters from a TOML file (any subset of the fields; start from `qc-mujoco params`)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE",
                   help=f"override a parameter, repeatable, on top of --params; fields: "
                        f"{', '.join(QuarterCarParams.field_names())}")
    p.add_argument("--max-memory", type=float, default=resources.DEFAULT_LIMIT_GB, metavar="GB",
                   help="refuse runs estimated to need more memory than this")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    advised = p.add_mutually_exclusive_group()
    advised.add_argument("--no-advice", action="store_true",
                         help="grade no other settings: by default a failing run is followed by a short ladder of "
                              "(integrator, timestep) settings graded on its scenario, and the cheapest that passes is "
                              "named (settings_advice in --json); a passing run by the cheaper settings that may "
                              "still pass, up to the first that does")
    advised.add_argument("--find-settings", action="store_true",
                         help="grade every integrator at twice, once and half the timestep and at the step its fitted "
                              "order predicts (two at a time where a core is left beside them), and print the "
                              "speed-accuracy front (and a PNG of it beside the recording, or under out/settings/)")
    add_cache_options(p, cache_help="run cache folder: a run asked for again is read back, identical but for its "
                                    "timing", no_cache_help="compute the run; read and store nothing in the cache")
    rec = p.add_mutually_exclusive_group()
    rec.add_argument("--rrd", metavar="PATH", help="write the Rerun recording here [default: out/recordings/<name>.rrd]")
    rec.add_argument("--spawn", action="store_true", help="stream the recording live to a Rerun viewer instead")
    rec.add_argument("--no-recording", action="store_true", help="write no recording")
    p.set_defaults(func=run)


def parse_overrides(items: list[str]) -> dict:
    """['m_wheel=60', 'k_susp=5e4'] -> {'m_wheel': 60.0, 'k_susp': 50000.0}."""
    fields, out = QuarterCarParams.field_names(), {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise QcError(f"--set expects FIELD=VALUE, got {item!r}")
        if name not in fields:
            raise QcError(f"unknown parameter {name!r} in --set; available: {', '.join(fields)}")
        try:
            out[name] = float(value)
        except ValueError:
            raise QcError(f"--set {name}: {value!r} is not a number") from None
    return out


def run(args) -> int:
    engines.get(args.engine, args.precision)  # an unknown engine or precision, a missing extra: first
    overrides = paramfile.load(args.params) if args.params is not None else {}
    overrides.update(parse_overrides(args.overrides))
    params = runner.resolve_params(args.vehicle, overrides)
    resources.check(resources.Estimate(0, 0.0, 0.0), limit_gb=args.max_memory)  # the limit itself, first
    with resources.memory_limit(args.max_memory):  # a road file is sized, and refused, before it is read
        scenario = api.make_scenario(args.scenario, **{k: getattr(args, k) for k in SCENARIO_OPTIONS})
    timestep = scenario.timestep if args.timestep is None else args.timestep
    # Everything that can be known before the run, cheapest first.
    if args.rrd == "":
        raise QcError("--rrd needs a file name ending in .rrd, got an empty string")
    if not (args.no_recording or args.spawn):
        recording.check_destination(args.rrd)  # the default folder too: fail before simulating
    if args.spawn:
        recording.check_viewer()
    estimate = resources.estimate(scenario, timestep, recording=not args.no_recording)
    folder = (None if args.no_recording or args.spawn
              else Path(args.rrd).parent if args.rrd else Path(recording.DEFAULT_OUT_DIR))
    resources.check(estimate, limit_gb=args.max_memory, recording_dir=folder)
    cache = cache_option(args)
    # The file: written by a forked process beside the run (recording.background); the viewer: Rerun's
    # import on a thread beside the GIL-free rollouts.
    recorder = None if args.no_recording or args.spawn else background.Recorder(args.rrd)
    pool = ThreadPoolExecutor(1, thread_name_prefix="qc-run") if args.spawn else None
    rerun = pool.submit(__import__, "qc_mujoco.recording.stream") if pool is not None else None
    try:
        with files.terminate_as_interrupt():
            try:  # runner.prepare checks the wheel and tyre geometry before simulating
                # The recording shows no settings advice: written while it is found, from before the
                # run is stored in the cache.
                result = api.run(args.vehicle, scenario, params=params, integrator=args.integrator,
                                 timestep=args.timestep, threads=runner.single_run_threads(), cache=cache,
                                 engine=args.engine, precision=args.precision,
                                 on_result=None if recorder is None else recorder.send)
                if not args.no_advice:  # the rungs use the run's cache, one after another as the run was
                    ladder = (advice.find_settings if args.find_settings else advice.advise)(result, cache=cache)
                    result = dataclasses.replace(result, settings_advice=ladder)
            except DivergenceError as exc:
                raise QcError(_checked_divergence_hint(exc, args, scenario, params, timestep)) from None
            recorded = plot = None
            if recorder is not None:  # --rrd None: a new default name, never one that exists
                recorded = str(recorder.wait())
            elif rerun is not None:
                rerun.result()  # the import's error, if any, raised here
                with recording.pandas_hidden():  # Rerun's arrays need no pandas; its import is a third of a run
                    recording.spawn(result)
            if args.find_settings:  # the front's PNG: <recording>.settings.png, or in SETTINGS_DIR
                path = (Path(recorded).with_suffix(".settings.png") if recorded
                        else recording.default_path(result, SETTINGS_DIR).with_suffix(".png"))
                plot = str(result.settings_advice.save_plot(path))
    finally:
        if recorder is not None:
            recorder.close()  # the writing process ended, whatever happened
        if pool is not None:
            pool.shutdown()  # the import thread joined, whatever happened
    if args.json:
        out = summary.to_dict(result)
        out.update({k: v for k, v in (("recording", recorded), ("settings_plot", plot)) if v})
        print(json.dumps(out, indent=2))
    else:
        print(summary.format_run(result))
        if plot:
            print(f"\nsettings plot: {plot}")
        if recorded:
            print(f"\nrecording: {recorded}\n  open it with: qc-mujoco replay {recorded}")
    return EXIT_PASS if result.verdict == "pass" else EXIT_FAIL


# A smaller timestep is suggested only once it has been seen to run: halving up to this many
# times (1/64 of the step), within this many steps of work per try.
DIVERGENCE_TRIES = 6
DIVERGENCE_MAX_STEPS = 2_000_000


def _checked_divergence_hint(exc, args, scenario, params, timestep) -> str:
    """The divergence message with a timestep that was run and did not diverge (or says none was found)."""
    engine, precision = engines.resolve(args.engine, args.precision)
    message, dt = str(exc), timestep
    for _ in range(DIVERGENCE_TRIES):
        dt /= 2
        if scenario.duration / dt > DIVERGENCE_MAX_STEPS:
            break
        try:
            run = runner.prepare(args.vehicle, scenario, params=params, integrator=args.integrator, timestep=dt)
            engine.run_batch([run], precision=precision, nthread=1)
        except DivergenceError:
            continue
        return f"{message}; --timestep {dt:g} runs without diverging (tried)"
    return f"{message}; no timestep down to {dt:g} s was found that runs: try another --integrator"
