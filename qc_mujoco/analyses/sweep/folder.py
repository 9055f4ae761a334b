"""A sweep folder's own files: which of them the testbed may replace, and the temporaries
a killed run left behind.

- :func:`check_name`: a folder name the system can take (a 300-character name is one
  line, "the name is too long", not a traceback).
- :func:`remove_stale_temporaries`: the hidden temporaries of files.atomic_path /
  atomic_file (``.NAME.<pid>-<8 hex>.part``) of the files this package writes in a sweep
  folder, left by a ``kill -9``, are removed by the next run on the folder: only those
  names, only regular files, and only where the process that made them is gone.
- :func:`check_owned` / :func:`write_owned`: a file beside the results that the testbed
  writes (``results.csv``) is replaced only where the folder's manifest (MANIFEST) says
  the testbed wrote it, with those very bytes (its SHA-256): a user's own file of that
  name, or ours changed since, is never overwritten.
"""

from __future__ import annotations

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
# The names files.temp_name gives the temporaries of the files written in a sweep folder:
# in DIR/results/ the parts, in DIR/ the spec, the CSV export and the manifest.
_PID = r"(?P<pid>\d+)-[0-9a-f]{8}\.part"
TEMPORARIES = {
    "results": re.compile(rf"^\.part-[0-9a-f]{{16}}\.parquet\.{_PID}$"),
    "": re.compile(rf"^\.(spec\.toml|results\.csv|{re.escape(MANIFEST)})\.{_PID}$"),
}
_HASH_BLOCK = 1 << 20


def check_name(path: str | os.PathLike, *, what: str) -> Path:
    """``path`` as a Path, QcError "WHAT 'PATH': the name is too long" where a component
    (or the whole) is longer than the system takes, or the path cannot be looked up."""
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
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # it exists, another user's
        return True
    return True


def remove_stale_temporaries(out: str | os.PathLike) -> list[Path]:
    """Remove the testbed's temporaries in the sweep folder ``out`` (TEMPORARIES) whose
    process is gone; returns the paths removed. Nothing else is touched."""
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
            try:
                if not os.path.isfile(path) or os.path.islink(path):
                    continue
                os.unlink(path)
                removed.append(path)
            except OSError:
                continue
    return removed


def sha256_of(path: str | os.PathLike) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(_HASH_BLOCK):
            digest.update(block)
    return digest.hexdigest()


def _manifest(out: Path) -> dict:
    """name -> [sha256, ...] of the files the testbed wrote in ``out`` ({} without a manifest)."""
    try:
        data = json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError):
        return {}
    listed = data.get("files") if isinstance(data, dict) and data.get("written_by") == "qc-mujoco" else None
    if not isinstance(listed, dict):
        return {}
    return {k: [h for h in v if isinstance(h, str)] for k, v in listed.items() if isinstance(v, list)}


def _write_manifest(out: Path, listed: dict) -> None:
    data = json.dumps({"written_by": "qc-mujoco", "files": listed}, indent=1, sort_keys=True) + "\n"
    with files.atomic_file(out / MANIFEST, what="the sweep folder's manifest") as f:
        f.write(data.encode())


def check_owned(out: str | os.PathLike, name: str) -> Path:
    """The path of ``name`` in ``out``, QcError unless the testbed may write it: nothing is
    there, or a regular file whose bytes the manifest lists as written by the testbed."""
    out = Path(out)
    path = out / name
    if not os.path.lexists(path):
        return path
    if os.path.islink(path) or not path.is_file():
        raise QcError(f"refusing to replace {path}: it is not a regular file the testbed wrote; "
                      f"move it, then run the report again")
    try:
        ours = sha256_of(path) in _manifest(out).get(name, [])
    except OSError as exc:
        raise QcError(f"cannot read {path}: {exc.strerror or exc}") from None
    if not ours:
        raise QcError(f"refusing to replace {path}: the testbed did not write it (or it was changed since); "
                      f"move it, then run the report again")
    return path


def write_owned(out: str | os.PathLike, name: str, write) -> Path:
    """Write ``name`` in ``out`` atomically, ``write(tmp_path)`` writing its content, and
    record its SHA-256 in the manifest (check_owned first). The manifest lists the new
    bytes before they replace the old ones, so that a kill at any moment leaves a file the
    next report may replace."""
    out = Path(out)
    path = check_owned(out, name)
    listed = _manifest(out)
    old = listed.get(name, [])
    with files.atomic_path(path, what=name) as tmp:
        write(tmp)
        try:
            new = sha256_of(tmp)
        except OSError as exc:
            raise QcError(f"cannot write {path}: {exc.strerror or exc}") from None
        _write_manifest(out, {**listed, name: sorted({*old, new})})
    _write_manifest(out, {**listed, name: [new]})
    return path
