"""Recording files: where they go, checked before any work, written atomically.

Rerun encodes the recording into memory (~6 MB per 10,000 samples) and this process writes it
with :func:`qc_mujoco.fileio.files.atomic_file`. Rerun's own file sink is not used: on a full
disk it blocked in its writer thread, unkillable by Ctrl-C; here that is one QcError and
nothing is left behind. A failed or interrupted write discards what the stream holds (else
Rerun warns "Dropping data in BinaryStreamStorage" after the one-line "interrupted").
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from qc_mujoco.fileio import files

__all__ = ["DEFAULT_OUT_DIR", "FLUSH_TIMEOUT_S", "check_destination", "check_path", "default_path", "save"]

DEFAULT_OUT_DIR = "out/recordings"
# A flush longer than this is a bug or a machine out of memory (nothing is written meanwhile).
FLUSH_TIMEOUT_S = 600.0


def default_path(result, out_dir: str | os.PathLike = DEFAULT_OUT_DIR, *, now: float | None = None) -> Path:
    """``out_dir/<vehicle>_<scenario>_<YYYYmmdd-HHMMSS>.rrd``, local time ``now`` (default: now);
    :func:`save` writes ``..._<stamp>-2.rrd``, ``-3``, ... where the name is taken."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    return Path(out_dir) / f"{result.vehicle}_{result.scenario.name}_{stamp}.rrd"


def check_path(path: str | os.PathLike) -> Path:
    """``path`` checked before any work, its folder made: nothing there but a regular file."""
    return files.check_file_target(path, what="recording")


def check_destination(path: str | os.PathLike | None, *, out_dir: str | os.PathLike = DEFAULT_OUT_DIR) -> Path:
    """Before any work: :func:`check_path`, or for None that files can be made in ``out_dir``."""
    if path is not None:
        return check_path(path)
    return files.probe_folder(out_dir, what=f"recordings to {str(out_dir)!r}")


def save(result, path: str | os.PathLike | None = None, *, out_dir: str | os.PathLike = DEFAULT_OUT_DIR) -> Path:
    """Write the run to the ``.rrd`` file ``path`` (None: a new :func:`default_path` in
    ``out_dir``, never one that exists) atomically: a failed or interrupted write leaves
    ``path`` as it was and no temporary. Returns the path written."""
    if path is None:
        check_destination(None, out_dir=out_dir)
        target, exclusive = default_path(result, out_dir), True  # never replaces: a taken name is skipped
    else:
        target, exclusive = check_path(path), False
    from qc_mujoco.recording.stream import log_run, new_stream  # Rerun: only once a file is written

    rec = new_stream(result)
    stream = rec.binary_stream()
    try:
        with files.atomic_file(target, what="recording", exclusive=exclusive,
                               alternatives=lambda k: target.with_name(f"{target.stem}-{k}{target.suffix}")
                               ) as out:
            log_run(rec, result)
            rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            rec.disconnect()  # ends the stream with its footer
            # Read once: each read of a binary stream is a stream of its own (with header
            # and footer), so reading it in parts gives a file Rerun rejects.
            out.write(stream.read(flush=False) or b"")
    finally:
        rec.disconnect()
        stream.read(flush=False)  # drops what it still holds: freeing it then prints no warning
    return out.final

