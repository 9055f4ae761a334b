"""A live Rerun viewer: whether one can start here, the wheel's binary, streaming a run to it."""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import rerun as rr
from rerun.chunk import RrdReader

from qc_mujoco.errors import QcError
from qc_mujoco.fileio import files
from qc_mujoco.recording.stream import log_run, new_stream

__all__ = ["check_recording", "check_viewer", "no_display_reason", "spawn", "viewer_executable"]


def no_display_reason(environ=None, platform: str | None = None) -> str | None:
    """Why no viewer window can open here (on Linux: no DISPLAY or WAYLAND_DISPLAY), or None."""
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith("linux") and not (environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    return None


def check_viewer(environ=None, platform: str | None = None) -> None:
    if reason := no_display_reason(environ, platform):
        raise QcError(f"cannot start a viewer: {reason}; save the run with --rrd PATH and open it with "
                      f"`rerun PATH` on a machine with a display")


def viewer_executable() -> str | None:
    """The viewer binary of the rerun-sdk wheel (package rerun_cli), or None (``rerun`` from PATH)."""
    try:
        import rerun_cli
    except ImportError:
        return None
    base = Path(rerun_cli.__file__).parent
    names = ["Rerun.app/Contents/MacOS/Rerun", "rerun"] if sys.platform == "darwin" else ["rerun.exe", "rerun"]
    return next((str(base / name) for name in names if (base / name).is_file()), None)


def spawn(result, *, port: int = 9876) -> None:
    """Stream the run to a viewer on ``port``, starting the wheel's own unless one runs."""
    check_viewer()
    rec = new_stream(result)
    # rr.spawn alone would search PATH for `rerun`, missing it outside an activated venv.
    rr.spawn(port=port, executable_path=viewer_executable(), recording=rec)
    try:
        log_run(rec, result)
        rec.flush()
    finally:
        rec.disconnect()


def check_recording(path: Path) -> None:
    """QcError unless ``path`` is a readable recording (a FIFO, folder or device refused first)."""
    files.input_size(path, what="recording")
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
