"""What a run will need before it starts: peak memory and recording size from its number of
steps, refused above a limit (``qc-mujoco run --max-memory GB``).

Calibrated by peak RSS (resource.getrusage, EV, mujoco 4.1) of iso_road --speed 8: without a
recording 200,000 and 500,000 steps peaked at 739 and 969 MB (590 MB + 0.77 kB a step); with
the float64 recording --duration 10 wrote 27.7 MB (554 B a step) at 485 MB, --duration 40
109.8 MB at 925 MB, --duration 100 273.9 MB (548 B a step) at 1509 MB: 0.93-1.08 kB a step
while the recording is built. road_step --duration 20 wrote 7.6 MB (381 B a step); 3,000,000
steps recorded peaked at 5.3 GB. The constants round each up: the estimate errs high."""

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

# The interpreter with MuJoCo, Rerun, NumPy, SciPy imported (590 MB measured, above).
BASE_BYTES = 600e6
RUN_BYTES_PER_STEP = 1000.0  # measured ~0.8 kB
RECORDING_MEMORY_PER_STEP = 1200.0  # measured 0.93-1.08 kB while the recording is built and written
RECORDING_FILE_PER_STEP = 1000.0  # measured 549-612 B (terrain), 381-474 B (kinematic); the budget: 10 MB / 10,000
DEFAULT_LIMIT_GB = 2.0  # GB: the limit; above it a run needs the user's say-so
GB = 1e9
# A road file's memory, per byte while it is read (the bytes, NumPy's parsed copy) and per
# sample while the run holds it (profile copies, MjSpec's list, MuJoCo's float32 copies).
# Measured through runner.prepare on a 1 mm CSV grid: 212,501 samples 134 MB, 2,012,501 404 MB
# (150 B a sample; 250 leaves room for the recording's copy); reading alone peaked at 111 and
# 220 MB for the two files (4 MB, 42 MB).
ROAD_READ_BYTES_PER_FILE_BYTE = 3.0
ROAD_BYTES_PER_SAMPLE = 250.0
_LIMIT_GB = contextvars.ContextVar("road_memory_limit_gb", default=DEFAULT_LIMIT_GB)


@dataclass(frozen=True)
class Estimate:
    """Simulated steps, peak resident memory [B], size of the .rrd file [B] (0 without one)."""

    steps: int
    peak_bytes: float
    recording_bytes: float


def estimate(scenario, timestep: float, *, recording: bool = True) -> Estimate:
    """The estimate for ``scenario`` at ``timestep`` [s] (a road file's samples included)."""
    steps = scenario.steps(timestep)  # checks the timestep and the step cap first
    peak = BASE_BYTES + steps * (RUN_BYTES_PER_STEP + (RECORDING_MEMORY_PER_STEP if recording else 0.0))
    if scenario.name == "road":  # the road's samples are held for the whole run, on top of its steps
        peak += ROAD_BYTES_PER_SAMPLE * scenario.profile.x.size
    return Estimate(steps=steps, peak_bytes=peak, recording_bytes=steps * RECORDING_FILE_PER_STEP if recording else 0.0)


def check(est: Estimate, *, limit_gb: float = DEFAULT_LIMIT_GB, recording_dir: str | os.PathLike | None = None) -> None:
    """QcError, naming --max-memory, when ``est`` needs more than ``limit_gb`` [GB]; with
    ``recording_dir``, also when the recording would not fit on its disk."""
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
    """``path`` itself or its nearest ancestor that exists (where new files would go); a name too
    long or a loop of links counts as absent (os.path.exists)."""
    chain = (Path(path), *Path(path).parents)
    return next((p for p in chain if os.path.exists(p)), chain[-1])


def check_free_space(path: str | os.PathLike, need_bytes: float, *, what: str, hint: str) -> None:
    """QcError "WHAT needs about N MB, more than the M MB free in FOLDER: HINT" where fewer
    than ``need_bytes`` [B] are free on the disk of ``path`` (or its nearest existing folder);
    a disk that cannot be asked is let through (the writer's own checks report it)."""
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
    """While active, road files are read within ``limit_gb`` [GB], else DEFAULT_LIMIT_GB."""
    token = _LIMIT_GB.set(float(limit_gb))
    try:
        yield
    finally:
        _LIMIT_GB.reset(token)


def road_limit_bytes() -> float:
    """The memory budget road files are read within now [B]."""
    return _LIMIT_GB.get() * GB


def check_road_memory(name: str, *, file_bytes: int, samples: int | None = None) -> float:
    """The memory [B] over the interpreter's that reading ``file_bytes`` of road file ``name``
    (and holding ``samples``, when known) needs; QcError, naming --max-memory, above the budget."""
    need = BASE_BYTES + ROAD_READ_BYTES_PER_FILE_BYTE * file_bytes + ROAD_BYTES_PER_SAMPLE * (samples or 0)
    limit = road_limit_bytes()
    if need > limit:
        held = f" and its {samples:,} samples" if samples else ""
        raise QcError(f"road file {name!r} is {file_bytes / 1e6:.4g} MB: reading it{held} needs about "
                      f"{need / GB:.2g} GB of memory, more than the {limit / GB:g} GB allowed: "
                      f"raise --max-memory, or give a shorter road")
    return need - BASE_BYTES
