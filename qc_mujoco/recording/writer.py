"""Recording files, checked before any work, written atomically: Rerun encodes into memory (~6 MB
per 10,000 samples), files.atomic_file writes it (Rerun's file sink blocked on a full disk,
unkillable by Ctrl-C). A failed write discards what the stream holds (else Rerun warns).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from qc_mujoco.fileio import files

__all__ = ["DEFAULT_OUT_DIR", "FLUSH_TIMEOUT_S", "check_destination", "default_path", "save"]

DEFAULT_OUT_DIR = "out/recordings"
# A flush longer than this is a bug or a machine out of memory (nothing is written meanwhile).
FLUSH_TIMEOUT_S = 600.0


def default_path(result, out_dir: str | os.PathLike = DEFAULT_OUT_DIR, *, now: float | None = None) -> Path:
    """``out_dir/<vehicle>_<scenario>_<YYYYmmdd-HHMMSS>.rrd`` at local time ``now`` (default: now)."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    return Path(out_dir) / f"{result.vehicle}_{result.scenario.name}_{stamp}.rrd"


def check_destination(path: str | os.PathLike | None, *, out_dir: str | os.PathLike = DEFAULT_OUT_DIR) -> Path:
    """Before any work: ``path`` (a regular file or nothing), or for None that ``out_dir`` takes files."""
    if path is not None:
        return files.check_file_target(path, what="recording")
    return files.probe_folder(out_dir, what=f"recordings to {str(out_dir)!r}")


def save(result, path: str | os.PathLike | None = None, *, out_dir: str | os.PathLike = DEFAULT_OUT_DIR,
         layout=None) -> Path:
    """Write the run to ``path`` (None: a new :func:`default_path`, -2, -3, ... if taken) atomically;
    ``layout``: the car's parts at rest (scene.layout_of; None: computed, importing MuJoCo)."""
    target = check_destination(path, out_dir=out_dir)  # the file; for None the folder, then a new name in it
    target = target if path is not None else default_path(result, out_dir)
    from qc_mujoco.recording.stream import log_run, new_stream  # Rerun: only once a file is written

    rec = new_stream(result)
    stream = rec.binary_stream()
    try:
        with files.atomic_file(target, what="recording", exclusive=path is None,
                               alternatives=lambda k: target.with_name(f"{target.stem}-{k}{target.suffix}")
                               ) as out:
            log_run(rec, result, layout)
            rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            rec.disconnect()  # ends the stream with its footer
            # Read once: each read is a stream of its own (header, footer); parts make a bad file.
            out.write(stream.read(flush=False) or b"")
    finally:
        rec.disconnect()
        stream.read(flush=False)  # drops what it still holds: freeing it then prints no warning
    return out.final

