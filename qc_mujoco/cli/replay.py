"""``qc-mujoco replay PATH``: open a recording in the Rerun viewer.

The viewer is the ``rerun`` executable of the rerun-sdk wheel, started as
``python -m rerun PATH`` with this interpreter (not ``-m rerun_cli``, whose ``__main__``
drops the exit status in 0.41). Exit status: the viewer's (0 once it is closed normally,
1 or another code where it fails); 2 for a missing file or one that is not a Rerun
recording; EXIT_NO_DISPLAY (3) where no viewer can start here (Linux without a display):
one line says so and gives the command to run on a machine with one, so that a script
can tell "nothing to show on" from a failure.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
import warnings
from pathlib import Path

from qc_mujoco.fileio import files
from qc_mujoco.errors import QcError

EXIT_NO_DISPLAY = 3  # distinct from the viewer's own failures (1) and bad input (2)
EXIT_BAD_INPUT = 2  # as every qc-mujoco command (cli.EXIT_BAD_INPUT)

EPILOG = f"""exit status:
  0   the viewer was closed normally
  {EXIT_BAD_INPUT}   PATH is missing or not a Rerun recording
  {EXIT_NO_DISPLAY}   no display here (Linux with DISPLAY and WAYLAND_DISPLAY unset): nothing was opened
  other  the viewer's own exit status (it failed)"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "replay", help="open a recording (.rrd) in the Rerun viewer",
        description="Open a recording written by `qc-mujoco run` in the Rerun viewer, laid out by its "
                    "blueprint. Without a display (Linux, DISPLAY and WAYLAND_DISPLAY unset) it prints the "
                    f"command to run elsewhere and exits {EXIT_NO_DISPLAY}; a missing or unreadable file "
                    f"exits {EXIT_BAD_INPUT}.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("path", metavar="PATH", help="the .rrd file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    path = Path(args.path)
    check_recording(path)
    from qc_mujoco import recording  # imports rerun: only when replaying
    reason = recording.no_display_reason()
    if reason:
        print(f"qc-mujoco replay: {reason}, so no viewer can open here; on a machine with a display run: "
              f"{viewer_command_line(path)}", file=sys.stderr)
        return EXIT_NO_DISPLAY
    return subprocess.call(viewer_command(path))


def check_recording(path: Path) -> None:
    """Raise QcError unless ``path`` is a readable Rerun recording holding a recording store:
    a missing file, a name too long, a folder, FIFO or device are refused before Rerun's
    reader sees them (it would wait forever on a FIFO)."""
    files.input_size(path, what="recording")
    from rerun.chunk import RrdReader

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. "no footer": the error below says what matters
            stores = RrdReader(path).recordings()
    except Exception as exc:  # the reader raises plain Exceptions (ValueError, OSError, ...)
        detail = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        detail = detail.split(f"{path}: ", 1)[-1]  # "Failed to read RRD file at PATH: why"
        raise QcError(f"{str(path)!r} is not a readable Rerun recording (.rrd): {detail}") from None
    if not stores:
        raise QcError(f"{str(path)!r} holds no recording (only a blueprint?)")


def viewer_command(path: Path) -> list[str]:
    """The command that opens ``path`` in the viewer of the installed rerun-sdk."""
    return [sys.executable, "-m", "rerun", str(path)]


def viewer_command_line(path: Path) -> str:
    """What to type on another machine (with rerun-sdk 0.41 installed)."""
    return f"rerun {shlex.quote(str(path))}"
