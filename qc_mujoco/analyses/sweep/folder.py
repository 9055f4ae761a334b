"""A sweep folder's own files: a name the system can take (:func:`check_name`), the hidden
temporaries (``.NAME.<pid>-<8 hex>.part``) a ``kill -9`` left, removed by the next run where
their process is gone (:func:`remove_stale_temporaries`), and ``results.csv``, replaced only
where the folder's manifest lists its very bytes as the testbed's (:func:`write_owned`): a
user's own file of that name, or ours changed since, is never overwritten.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import re
from pathlib import Path

from qc_mujoco.fileio import files
from qc_mujoco.errors import QcError

__all__ = ["MANIFEST", "check_name", "remove_stale_temporaries", "check_owned", "write_owned", "sha256_of"]

MANIFEST = ".qc-mujoco-sweep.json"  # {"written_by": "qc-mujoco", "files": {name: [sha256, ...]}}
NAME_MAX = 255  # bytes in one path component (Linux, macOS)
# files.temp_name's temporaries: of the parts in DIR/results/; the spec, CSV and manifest in DIR/.
_PID = r"(?P<pid>\d+)-[0-9a-f]{8}\.part"
TEMPORARIES = {
    "results": re.compile(rf"^\.part-[0-9a-f]{{16}}\.parquet\.{_PID}$"),
    "": re.compile(rf"^\.(spec\.toml|results\.csv|{re.escape(MANIFEST)})\.{_PID}$"),
}


def check_name(path: str | os.PathLike, *, what: str) -> Path:
    """``path`` as a Path; QcError "WHAT 'PATH': the name is too long" (one line, not a
    traceback) or why it cannot be looked up."""
    name = os.fspath(path)
    if any(len(os.fsencode(part)) > NAME_MAX for part in Path(name).parts):
        raise QcError(f"{what} {name!r}: the name is too long (at most {NAME_MAX} bytes per folder name)")
    try:
        os.lstat(name)
    except (FileNotFoundError, NotADirectoryError):
        pass
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            raise QcError(f"{what} {name!r}: the name is too long") from None
        raise QcError(f"{what} {name!r}: {exc.strerror or exc}") from None
    return Path(name)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # this process's own pid too
    except ProcessLookupError:
        return False
    except OSError:  # it exists, another user's
        pass
    return True


def remove_stale_temporaries(out: str | os.PathLike) -> list[Path]:
    """Remove the regular files named as TEMPORARIES in ``out`` whose process is gone; returns
    their paths."""
    removed = []
    for sub, pattern in TEMPORARIES.items():
        folder = Path(out) / sub
        try:
            names = os.listdir(folder)
        except OSError:
            continue
        for name in names:
            m = pattern.match(name)
            if m is None or _alive(int(m.group("pid"))):
                continue
            path = folder / name
            with contextlib.suppress(OSError):
                if os.path.isfile(path) and not os.path.islink(path):
                    os.unlink(path)
                    removed.append(path)
    return removed


def sha256_of(path: str | os.PathLike) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def _manifest(out: Path) -> dict:
    """name -> [sha256, ...] of the files the testbed wrote in ``out`` ({} without a manifest)."""
    try:
        data = json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError):
        return {}
    listed = data.get("files") if isinstance(data, dict) and data.get("written_by") == "qc-mujoco" else None
    return {k: [h for h in v if isinstance(h, str)] for k, v in listed.items()
            if isinstance(v, list)} if isinstance(listed, dict) else {}


def _write_manifest(out: Path, listed: dict) -> None:
    data = json.dumps({"written_by": "qc-mujoco", "files": listed}, indent=1, sort_keys=True) + "\n"
    with files.atomic_file(out / MANIFEST, what="the sweep folder's manifest") as f:
        f.write(data.encode())


def check_owned(out: str | os.PathLike, name: str) -> Path:
    """The path of ``name`` in ``out``; QcError unless nothing is there or a regular file whose
    bytes the manifest lists."""
    path = Path(out) / name
    if not os.path.lexists(path):
        return path
    if os.path.islink(path) or not path.is_file():
        raise QcError(f"refusing to replace {path}: it is not a regular file the testbed wrote; "
                      f"move it, then run the report again")
    try:
        ours = sha256_of(path) in _manifest(path.parent).get(name, [])
    except OSError as exc:
        raise QcError(f"cannot read {path}: {exc.strerror or exc}") from None
    if not ours:
        raise QcError(f"refusing to replace {path}: the testbed did not write it (or it was changed since); "
                      f"move it, then run the report again")
    return path


def write_owned(out: str | os.PathLike, name: str, write) -> Path:
    """Write ``name`` in ``out`` atomically (``write(tmp_path)``) after check_owned, its SHA-256
    in the manifest before the bytes replace the old ones: a kill at any moment leaves a
    file the next report may replace."""
    path = check_owned(out, name)
    listed = _manifest(path.parent)
    old = listed.get(name, [])
    with files.atomic_path(path, what=name) as tmp:
        write(tmp)
        try:
            new = sha256_of(tmp)
        except OSError as exc:
            raise QcError(f"cannot write {path}: {exc.strerror or exc}") from None
        _write_manifest(path.parent, {**listed, name: sorted({*old, new})})
    _write_manifest(path.parent, {**listed, name: [new]})
    return path
