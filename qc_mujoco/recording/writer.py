"""Recording files: where they go, checked before any work, written atomically.

The recording is encoded by Rerun into memory (a binary stream, ~6 MB per 10,000
samples, at most 10) and written by this process with :func:`qc_mujoco.fileio.files.atomic_file`:
a hidden temporary in the target folder, fsync, then a rename. Rerun's own file sink is not
used: on a full disk it blocked in its writer thread, and the process hung unkillable by
Ctrl-C; here a full disk is one QcError, and nothing is left behind.

A write that fails or is interrupted (Ctrl-C, SIGTERM) discards what the stream holds:
Rerun warns "Dropping data in BinaryStreamStorage" on stderr when a stream that still
holds bytes is freed, a line that would follow the command's one-line "interrupted".
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from qc_mujoco.fileio import files

__all__ = ["DEFAULT_OUT_DIR", "FLUSH_TIMEOUT_S", "check_destination", "check_path", "default_path", "save"]

DEFAULT_OUT_DIR = "out/recordings"
# Rerun encodes in its own threads; a flush that takes longer than this is a bug or a
# machine out of memory, not a slow disk (nothing is written to disk while it waits).
FLUSH_TIMEOUT_S = 600.0


def default_path(result, out_dir: str | os.PathLike = DEFAULT_OUT_DIR, *, now: float | None = None) -> Path:
    """``out_dir/<vehicle>_<scenario>_<YYYYmmdd-HHMMSS>.rrd``, local time ``now`` (default:
    now). :func:`save` without a path writes there, or to ``..._<stamp>-2.rrd``, ``-3``, ...
    where the name is taken: two runs in the same second never write the same file."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    return Path(out_dir) / f"{result.vehicle}_{result.scenario.name}_{stamp}.rrd"


def _numbered(path: Path, k: int) -> Path:
    return path.with_name(f"{path.stem}-{k}{path.suffix}")


def check_path(path: str | os.PathLike) -> Path:
    """Make sure a recording can be written at ``path`` (creating its folder), before any
    work is done; returns it as a Path. Nothing may be there but a regular file: a folder,
    device, FIFO, socket or symbolic link is refused (a link is never replaced nor
    written through). Raises QcError naming the problem."""
    return files.check_file_target(path, what="recording")


def check_destination(path: str | os.PathLike | None, *, out_dir: str | os.PathLike = DEFAULT_OUT_DIR) -> Path:
    """Before any work: :func:`check_path` for a given ``path``; for None (the default
    name, see :func:`default_path`) make sure ``out_dir`` exists or can be made and files
    can be created in it. Returns the path or the folder; raises QcError naming the problem."""
    if path is not None:
        return check_path(path)
    return files.probe_folder(out_dir, what=f"recordings to {str(out_dir)!r}")


def save(result, path: str | os.PathLike | None = None, *, out_dir: str | os.PathLike = DEFAULT_OUT_DIR) -> Path:
    """Write the run to the ``.rrd`` file ``path`` (parent folders created); return the
    path written. ``path`` None: a new file named by :func:`default_path` in ``out_dir``,
    never one that exists.

    Written under a hidden temporary name in the same folder and moved into place once
    complete: a failed or interrupted write (a full disk, Ctrl-C, SIGTERM) leaves nothing
    at ``path`` and no temporary, and an existing file there is replaced only on success.
    Raises QcError where the target is refused (see :func:`check_path`) or the file
    cannot be written.
    """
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
                               alternatives=(lambda k: _numbered(target, k)) if exclusive else None) as out:
            log_run(rec, result)
            rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            rec.disconnect()  # ends the stream with its footer
            # Read once: each read of a binary stream is a stream of its own (with header
            # and footer), so reading it in parts gives a file Rerun rejects.
            out.write(stream.read(flush=False) or b"")
    finally:
        rec.disconnect()
        _discard(stream)
    return out.final


def _discard(stream) -> None:
    """Read and drop what ``stream`` still holds (nothing after a complete write), so that
    freeing it later prints no warning."""
    stream.read(flush=False)
