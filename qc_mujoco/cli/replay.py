"""``qc-mujoco replay PATH``: ``python -m rerun PATH`` with this interpreter (``-m rerun_cli`` drops
the exit status in 0.41); without a display, EXIT_NO_DISPLAY (a script tells it from a failure)."""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

EXIT_NO_DISPLAY = 3  # distinct from the viewer's own failures (1) and bad input (2)
EXIT_BAD_INPUT = 2  # as every qc-mujoco command (cli.EXIT_BAD_INPUT)

EPILOG = f"""exit status:
  0   the viewer was closed normally
  {EXIT_BAD_INPUT}   PATH is missing or not a Rerun recording
  {EXIT_NO_DISPLAY}   no display here (Linux with DISPLAY and WAYLAND_DISPLAY unset): nothing was opened
  other  the viewer's own exit status (it failed)"""


def register(add_parser) -> None:
    p = add_parser(
        description="Open a recording written by `qc-mujoco run` in the Rerun viewer, laid out by its "
                    "blueprint. Without a display (Linux, DISPLAY and WAYLAND_DISPLAY unset) it prints the "
                    f"command to run elsewhere and exits {EXIT_NO_DISPLAY}; a missing or unreadable file "
                    f"exits {EXIT_BAD_INPUT}.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("path", metavar="PATH", help="the .rrd file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from qc_mujoco.recording import viewer  # imports rerun: only when replaying

    path = Path(args.path)
    viewer.check_recording(path)
    if reason := viewer.no_display_reason():
        print(f"qc-mujoco replay: {reason}, so no viewer can open here; on a machine with a display run: "
              f"rerun {shlex.quote(str(path))}", file=sys.stderr)
        return EXIT_NO_DISPLAY
    return subprocess.call([sys.executable, "-m", "rerun", str(path)])
