"""``qc-mujoco run``: one scenario in MuJoCo and in the linear reference, compared."""

from __future__ import annotations

import argparse
import json

from linear_ref import QuarterCarParams
from qc_mujoco import model, recording, runner, scenarios, summary
from qc_mujoco.errors import QcError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run", help="run one scenario in MuJoCo and in the linear reference and compare them",
        description="Run one scenario in MuJoCo and in the exact linear reference on the same input and time "
                    "grid, and print engine vs reference per channel, contact diagnostics and a verdict "
                    "(pass / fail / nonlinear). Writes a Rerun recording (see --rrd).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--vehicle", default="ev", choices=model.VEHICLES, help="parameter set (Table 2 of the paper)")
    p.add_argument("--scenario", default="pothole", metavar="NAME",
                   help=f"one of: {', '.join(scenarios.SCENARIOS)}")
    p.add_argument("--speed", type=float, metavar="M_PER_S",
                   help="forward speed, terrain scenarios [pothole, bump 0.5; iso_road 20]")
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
    p.add_argument("--terrain", dest="representation", metavar="KIND",
                   help="terrain geometry: boxes or heightfield [pothole: boxes, bump: heightfield]")
    p.add_argument("--integrator", default=runner.DEFAULT_INTEGRATOR, metavar="NAME",
                   help=f"one of: {', '.join(model.INTEGRATORS)}")
    p.add_argument("--timestep", type=float, metavar="S",
                   help="MuJoCo timestep [default: 0.001, iso_road 0.0002]")
    p.add_argument("--duration", type=float, metavar="S", help="simulated time [default: per scenario]")
    p.add_argument("--tolerance", type=float, metavar="NRMSE",
                   help="displacement NRMSE bound for a pass [kinematic 0.01, terrain 0.02]")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE",
                   help=f"override a parameter, repeatable; fields: {', '.join(QuarterCarParams.field_names())}")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    rec = p.add_mutually_exclusive_group()
    rec.add_argument("--rrd", metavar="PATH", help="write the Rerun recording here [default: out/recordings/<name>.rrd]")
    rec.add_argument("--spawn", action="store_true", help="stream the recording live to a Rerun viewer instead")
    rec.add_argument("--no-recording", action="store_true", help="write no recording")
    p.set_defaults(func=run)


def parse_overrides(items: list[str]) -> dict:
    """['m_wheel=60', 'k_susp=5e4'] -> {'m_wheel': 60.0, 'k_susp': 50000.0}."""
    fields = QuarterCarParams.field_names()
    out = {}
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
    params = runner.resolve_params(args.vehicle, parse_overrides(args.overrides))
    scenario = scenarios.make(
        args.scenario, speed=args.speed, depth=args.depth, length=args.length, height=args.height,
        target=args.target, force=args.force, frequency=args.frequency, duration=args.duration, ramp=args.ramp,
        tolerance=args.tolerance, representation=args.representation, road_class=args.road_class, seed=args.seed)
    if args.rrd:
        recording.check_path(args.rrd)  # before the run, not after it
    if args.spawn:
        recording.check_viewer()
    result = runner.run(args.vehicle, scenario, params=params, integrator=args.integrator, timestep=args.timestep)

    recorded = _record(result, args)
    if args.json:
        out = summary.to_dict(result)
        if recorded:
            out["recording"] = recorded
        print(json.dumps(out, indent=2))
    else:
        print(summary.format_run(result))
        if recorded:
            print(f"\nrecording: {recorded}\n  open it with: qc-mujoco replay {recorded}")
    return 0


def _record(result, args) -> str | None:
    """Write or stream the Rerun recording as asked; returns the file written, if any."""
    if args.no_recording:
        return None
    if args.spawn:
        recording.spawn(result)
        return None
    path = recording.save(result, args.rrd or recording.default_path(result))
    return str(path)
