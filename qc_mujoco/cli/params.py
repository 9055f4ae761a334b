"""``qc-mujoco params``: a vehicle's parameters as a TOML file to start from (``--params``)."""

from __future__ import annotations

from linear_ref import PRESETS
from qc_mujoco.sim import model
from qc_mujoco.fileio import paramfile


def register(add_parser) -> None:
    p = add_parser(
        description="Print the preset of a vehicle (Table 2 of the paper) as a TOML parameter file, "
                    "units as comments. Edit it and pass it to `qc-mujoco run --params FILE.toml`; "
                    "--set FIELD=VALUE applies on top of it.",
        epilog="example: qc-mujoco params --vehicle ev > my_ev.toml",
    )
    p.add_argument("--vehicle", default="ev", choices=model.VEHICLES, help="parameter set (default: ev)")
    p.set_defaults(func=run)


def run(args) -> int:
    print(paramfile.dumps(PRESETS[args.vehicle], title=f"qc-mujoco params --vehicle {args.vehicle}: "
                                                         f"the {args.vehicle.upper()} preset"), end="")
    return 0
