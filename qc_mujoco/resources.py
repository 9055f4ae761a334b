"""What a run will need before it starts: peak memory and recording size, estimated from
its number of steps, and refused above a limit (``qc-mujoco run --max-memory GB``).

Calibrated by measurement (``/usr/bin/time -v qc-mujoco run ...``, maximum resident set
size, on this repository's defaults, EV, RK4):

  scenario                         steps   recording   peak RSS   .rrd file
  iso_road --speed 8 --duration 10  50,000   none        427 MB
  iso_road --speed 8 --duration 40 200,000   none        541 MB
  iso_road --speed 8 --duration 10  50,000   written     427 MB     19.3 MB
  iso_road --speed 8 --duration 40 200,000   written     634 MB     75.7 MB
  road_step --duration 20           20,000   written     297 MB      4.8 MB
  road_step --duration 80           80,000   written     384 MB     13.0 MB
  iso_road --speed 8 --duration 100 500,000  none        677 MB
  iso_road --speed 8 --duration 100 500,000  written    1246 MB    223.0 MB  (recording package of #10 item 4)

and, from the issue, iso_road --speed 8 --duration 600 (3,000,000 steps, recording
written) peaking at 5.3 GB with a 1.1 GB file. Per step that is ~0.8 kB for the run
(states, sensors, channels, the reference, a terrain run's kinematic twin) and ~0.6 kB more
while the recording is built, over ~0.4 GB of imported libraries; a terrain recording takes
380-450 B a step on disk (5 MB per 10,000 samples is the recording's own bound). The
constants below round each up, so that the estimate errs high (500,000 steps recorded:
estimated 1.30 GB, measured 1.25 GB).
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from qc_mujoco.errors import QcError

__all__ = ["Estimate", "estimate", "check", "DEFAULT_LIMIT_GB"]

BASE_BYTES = 450e6  # the interpreter with MuJoCo, Rerun, NumPy, SciPy imported (measured ~0.4 GB)
RUN_BYTES_PER_STEP = 1000.0  # measured ~0.8 kB
RECORDING_MEMORY_PER_STEP = 700.0  # measured ~0.6 kB while the recording is built and written
RECORDING_FILE_PER_STEP = 500.0  # measured 378-446 B (terrain), 140-240 B (kinematic); bound 500 B
DEFAULT_LIMIT_GB = 2.0  # GB: the limit; above it a run needs the user's say-so
GB = 1e9


@dataclass(frozen=True)
class Estimate:
    """What one run is expected to need.

    Attributes:
      steps: simulated steps (duration / timestep).
      peak_bytes: peak resident memory [B].
      recording_bytes: size of the .rrd file [B] (0 without a recording).
    """

    steps: int
    peak_bytes: float
    recording_bytes: float


def estimate(scenario, timestep: float, *, recording: bool = True) -> Estimate:
    """The estimate for ``scenario`` at ``timestep`` [s], with or without a recording."""
    steps = scenario.steps(timestep)  # checks the timestep and the step cap first
    peak = BASE_BYTES + steps * (RUN_BYTES_PER_STEP + (RECORDING_MEMORY_PER_STEP if recording else 0.0))
    return Estimate(steps=steps, peak_bytes=peak, recording_bytes=steps * RECORDING_FILE_PER_STEP if recording else 0.0)


def check(est: Estimate, *, limit_gb: float = DEFAULT_LIMIT_GB, recording_dir: str | os.PathLike | None = None) -> None:
    """Raise QcError, naming --max-memory, when ``est`` needs more than ``limit_gb`` [GB];
    with ``recording_dir``, also when the recording would not fit on its disk."""
    if not (isinstance(limit_gb, (int, float)) and limit_gb > 0 and limit_gb == limit_gb):
        raise QcError(f"--max-memory must be a number > 0 GB, got {limit_gb!r}")
    if est.peak_bytes > limit_gb * GB:
        rec = f" and a {est.recording_bytes / GB:.2g} GB recording" if est.recording_bytes else ""
        raise QcError(f"this run needs about {est.peak_bytes / GB:.2g} GB of memory{rec} ({est.steps:,} steps), "
                      f"more than the {limit_gb:g} GB allowed: raise it with --max-memory GB, or use a shorter "
                      f"--duration, a larger --timestep or --no-recording")
    if recording_dir is not None and est.recording_bytes:
        folder = Path(recording_dir)
        while not folder.exists() and folder != folder.parent:
            folder = folder.parent
        try:
            free = shutil.disk_usage(folder).free
        except OSError:
            return  # the recording's own checks report a folder that cannot be used
        if est.recording_bytes > free:
            raise QcError(f"the recording needs about {est.recording_bytes / GB:.2g} GB, more than the "
                          f"{free / GB:.2g} GB free in {str(folder)!r}: use --no-recording or another --rrd")
