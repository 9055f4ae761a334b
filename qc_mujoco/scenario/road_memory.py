"""The memory budget road files are read within (``--max-memory``), shared by the CSV
reader (qc_mujoco.scenario.roadfile) and the OpenCRG one (qc_mujoco.scenario.road_crg)."""

from __future__ import annotations

import contextlib
import contextvars

from qc_mujoco.fileio import resources
from qc_mujoco.errors import QcError

WHAT = "road file"

# Memory a road costs, per byte of file while it is read (the bytes, NumPy's parsed copy)
# and per sample for as long as the run holds it (profile copies: file, relative heights,
# moved, lead-in; the heightfield's list handed to MjSpec, 2 Python floats a sample;
# MuJoCo's float32 copies). Measured (peak RSS, ru_maxrss) through runner.prepare on a
# 1 mm CSV grid with the 12.5 m lead-in of 20 m/s: 212,501 samples 134 MB, 2,012,501
# samples 404 MB, so 150 B a sample; 250 leaves room for the recording's copy of the road.
# Reading alone (roadfile.load and the scenario, no model) peaked at 111 MB and 220 MB for
# the two files (4 MB, 42 MB): the bytes, counted 3 times here, and the samples together
# stay within these two bounds.
READ_BYTES_PER_FILE_BYTE = 3.0
BYTES_PER_SAMPLE = 250.0
_LIMIT_GB = contextvars.ContextVar("road_memory_limit_gb", default=resources.DEFAULT_LIMIT_GB)


@contextlib.contextmanager
def memory_limit(limit_gb: float):
    """While active, road files are read within ``limit_gb`` [GB] (``--max-memory``);
    outside it, within resources.DEFAULT_LIMIT_GB."""
    token = _LIMIT_GB.set(float(limit_gb))
    try:
        yield
    finally:
        _LIMIT_GB.reset(token)


def limit_bytes() -> float:
    """The memory budget road files are read within now [B]."""
    return _LIMIT_GB.get() * resources.GB


def check_memory(name: str, *, file_bytes: int, samples: int | None = None) -> float:
    """The memory [B] reading ``file_bytes`` of road file ``name`` (and holding ``samples``
    samples, when known; else the file's bytes alone are counted) needs over the
    interpreter's base; QcError, naming --max-memory, when it exceeds the budget."""
    need = resources.BASE_BYTES + READ_BYTES_PER_FILE_BYTE * file_bytes + BYTES_PER_SAMPLE * (samples or 0)
    limit = limit_bytes()
    if need > limit:
        held = f" and its {samples:,} samples" if samples else ""
        raise QcError(f"{WHAT} {name!r} is {file_bytes / 1e6:.4g} MB: reading it{held} needs about "
                      f"{need / resources.GB:.2g} GB of memory, more than the {limit / resources.GB:g} GB allowed: "
                      f"raise --max-memory, or give a shorter road")
    return need - resources.BASE_BYTES
