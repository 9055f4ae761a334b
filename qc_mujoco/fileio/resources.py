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
while the recording is built, over ~0.4 GB of imported libraries; a terrain recording took
380-450 B a step on disk (those figures, and the estimate of 1.30 GB against the 1.25 GB
measured for 500,000 steps recorded, are from the float32 recording of before issue 15).
The constants below round each up, so that the estimate errs high.

Recordings hold float64 Scalars since issue 15 (qc_mujoco.recording.series; the budget:
10 MB per 10,000 samples). Re-measured with them (resource.getrusage, same machine, mujoco
4.1): iso_road --speed 8 --duration 10 writes 27.7 MB (554 B a step) at a peak of 485 MB;
--duration 40 writes 109.8 MB (549 B a step) at 925 MB, 739 MB without a recording (the
float32 recording of before: 78.1 MB at 782 MB): ~0.93 kB a step while the recording is
built, the encoded stream and its copy read out; --duration 100 (500,000 steps) writes
273.9 MB (548 B a step) at 1509 MB, 969 MB without: ~1.08 kB a step (estimated 1.55 GB).
road_step --duration 20 writes 7.6 MB (381 B a step); 10,000 samples of the pothole at
1 kHz 5.6 MB, of iso_road at 5 kHz 6.1 MB.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from qc_mujoco.errors import QcError

__all__ = ["Estimate", "estimate", "check", "check_free_space", "existing_folder", "DEFAULT_LIMIT_GB",
           "memory_limit", "road_limit_bytes", "check_road_memory", "ROAD_BYTES_PER_SAMPLE"]

# The interpreter with MuJoCo, Rerun, NumPy, SciPy imported: on mujoco 4.1 the runs without a
# recording (200,000 and 500,000 steps: 739 and 969 MB) fit 590 MB + 0.77 kB a step.
BASE_BYTES = 600e6
RUN_BYTES_PER_STEP = 1000.0  # measured ~0.8 kB
RECORDING_MEMORY_PER_STEP = 1200.0  # measured 0.93-1.08 kB while the float64 recording is built and written
RECORDING_FILE_PER_STEP = 1000.0  # measured 549-612 B (terrain), 381-474 B (kinematic); the budget: 10 MB / 10,000
DEFAULT_LIMIT_GB = 2.0  # GB: the limit; above it a run needs the user's say-so
GB = 1e9
# Memory a road file costs, per byte of file while it is read (the bytes, NumPy's parsed copy)
# and per sample for as long as the run holds it (profile copies: file, relative heights,
# moved, lead-in; the heightfield's list handed to MjSpec, 2 Python floats a sample;
# MuJoCo's float32 copies). Measured (peak RSS, ru_maxrss) through runner.prepare on a
# 1 mm CSV grid with the 12.5 m lead-in of 20 m/s: 212,501 samples 134 MB, 2,012,501
# samples 404 MB, so 150 B a sample; 250 leaves room for the recording's copy of the road.
# Reading alone (roadfile.load and the scenario, no model) peaked at 111 MB and 220 MB for
# the two files (4 MB, 42 MB): the bytes, counted 3 times here, and the samples together
# stay within these two bounds.
ROAD_READ_BYTES_PER_FILE_BYTE = 3.0
ROAD_BYTES_PER_SAMPLE = 250.0
_LIMIT_GB = contextvars.ContextVar("road_memory_limit_gb", default=DEFAULT_LIMIT_GB)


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
    """The estimate for ``scenario`` at ``timestep`` [s], with or without a recording (a road
    file's samples included)."""
    steps = scenario.steps(timestep)  # checks the timestep and the step cap first
    peak = BASE_BYTES + steps * (RUN_BYTES_PER_STEP + (RECORDING_MEMORY_PER_STEP if recording else 0.0))
    if scenario.name == "road":  # the road's samples are held for the whole run, on top of its steps
        peak += ROAD_BYTES_PER_SAMPLE * scenario.profile.x.size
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
        check_free_space(recording_dir, est.recording_bytes, what="the recording",
                         hint="use --no-recording or another --rrd")


def existing_folder(path: str | os.PathLike) -> Path:
    """``path`` itself or its nearest ancestor that exists (where new files would go)."""
    folder = Path(path)
    while folder != folder.parent:
        try:
            if folder.exists():
                break
        except OSError:  # a name too long, a loop of links: its parent is asked instead
            pass
        folder = folder.parent
    return folder


def check_free_space(path: str | os.PathLike, need_bytes: float, *, what: str, hint: str) -> None:
    """Raise QcError "WHAT needs about N MB, more than the M MB free in FOLDER: HINT" when
    fewer than ``need_bytes`` [B] are free on the disk that holds ``path`` (or the nearest
    existing folder above it). A folder whose disk cannot be asked is let through: the
    writer's own checks report a folder that cannot be used."""
    folder = existing_folder(path)
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return
    if need_bytes > free:
        raise QcError(f"{what} needs about {_size(need_bytes)}, more than the {_size(free)} free in "
                      f"{str(folder)!r}: {hint}")


def _size(nbytes: float) -> str:
    """A byte count in the unit that reads best: '1.2 GB', '35 MB', '512 kB'."""
    for unit, scale in (("GB", GB), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale or unit == "kB":
            value = nbytes / scale
            return f"{value:.2g} {unit}" if value < 100 else f"{value:.0f} {unit}"


@contextlib.contextmanager
def memory_limit(limit_gb: float):
    """While active, road files are read within ``limit_gb`` [GB] (``--max-memory``);
    outside it, within DEFAULT_LIMIT_GB."""
    token = _LIMIT_GB.set(float(limit_gb))
    try:
        yield
    finally:
        _LIMIT_GB.reset(token)


def road_limit_bytes() -> float:
    """The memory budget road files are read within now [B]."""
    return _LIMIT_GB.get() * GB


def check_road_memory(name: str, *, file_bytes: int, samples: int | None = None) -> float:
    """The memory [B] reading ``file_bytes`` of road file ``name`` (and holding ``samples``
    samples, when known; else the file's bytes alone are counted) needs over the
    interpreter's base; QcError, naming --max-memory, when it exceeds the budget."""
    need = BASE_BYTES + ROAD_READ_BYTES_PER_FILE_BYTE * file_bytes + ROAD_BYTES_PER_SAMPLE * (samples or 0)
    limit = road_limit_bytes()
    if need > limit:
        held = f" and its {samples:,} samples" if samples else ""
        raise QcError(f"road file {name!r} is {file_bytes / 1e6:.4g} MB: reading it{held} needs about "
                      f"{need / GB:.2g} GB of memory, more than the {limit / GB:g} GB allowed: "
                      f"raise --max-memory, or give a shorter road")
    return need - BASE_BYTES
