"""The run cache: a run's or a task's result stored under a hash of all that determines it.

    store = open_cache(True)  # the user's cache folder (a path: that folder; None/False: none)
    key = run_key(vehicle, scenario, prepared)  # prepared = runner.prepare(vehicle, scenario)
    result = store.get(key) or store.put(key, runner.execute(vehicle, scenario, prepared))

A run's key hashes the compiled model (MJB), its equilibrium, inputs, engine settings, Scenario,
vehicle, params, versions, :data:`GRADING_VERSION` (**bump it whenever what a run computes
changes**) and qc_mujoco's and linear_ref's source; a task's its function and arguments. An entry
is one ``run-<key>.npz`` written atomically; a corrupt one is recomputed. Only a new, empty or
``CACHEDIR.TAG``-marked folder is used; :func:`clear` removes only entries.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import re
import stat
from pathlib import Path

import numpy as np
import platformdirs
import scipy

import linear_ref
from qc_mujoco.sim import engine as sim_engine, engines
from qc_mujoco import arguments
from qc_mujoco.fileio import files
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.version import __version__
from qc_mujoco.errors import QcError
from qc_mujoco.pipeline import codec

__all__ = ["GRADING_VERSION", "MARKER", "CacheInfo", "RunCache", "clear", "default_folder", "digest",
           "folder_of", "info", "open_cache", "run_key", "source_sha256", "task_key"]

GRADING_VERSION = 2  # bump whenever what a run computes or grades changes (see the module docstring)
KEY_FORMAT = 2  # of what run_key hashes (2: the engine's name, version, device, precision)
MARKER = "CACHEDIR.TAG"
_SIGNATURE = "Signature: 8a477f597d28d172789f06886806bc55"  # the Cache Directory Tagging standard's
MARKER_TEXT = (f"{_SIGNATURE}\n# This file is a cache directory tag created by qc-mujoco: its run cache.\n"
               f"# qc-mujoco cache info|clear shows and empties it. See https://bford.info/cachedir/\n")
ENTRY = re.compile(r"run-[0-9a-f]{64}\.npz")
# Temporaries of this module's writes (files.temp_name) and of files.probe_folder.
_TEMPORARY = re.compile(r"\.(?:run-[0-9a-f]{64}\.npz|CACHEDIR\.TAG)\.\d+-[0-9a-f]{8}\.part"
                        r"|\.probe\.\d+-[0-9a-f]{8}\.probe")
_ENTRY_TEMPORARY = re.compile(r"\.run-[0-9a-f]{64}\.npz\.\d+-[0-9a-f]{8}\.part")
_KEY = re.compile(r"[0-9a-f]{64}")
MAX_ENTRY_BYTES = 512 * 2**20  # a result with more array data than this is not stored (held twice while written)


def default_folder() -> Path:  # ~/.cache/qc-mujoco on Linux
    return Path(platformdirs.user_cache_dir("qc-mujoco", appauthor=False))


@functools.lru_cache(maxsize=1)
def source_sha256() -> str:
    h = hashlib.sha256()
    for package in (Path(linear_ref.__file__).parent, Path(runner.__file__).parents[1]):  # linear_ref, qc_mujoco
        for path in sorted(package.rglob("*.py")):
            h.update(f"{package.name}/{path.relative_to(package).as_posix()}\0".encode())
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


def run_key(vehicle: str, scenario: scenarios.Scenario, prepared: sim_engine.EngineRun, *,
            engine: str = engines.DEFAULT, precision: str | None = None) -> str:
    """The key (64 hex digits) of the run :func:`runner.prepare` made, by ``engine`` at ``precision``."""
    built = prepared.built
    return digest({
        "what": "qc-mujoco run", "key_format": KEY_FORMAT, "grading_version": GRADING_VERSION,
        "entry_format": codec.FORMAT, "versions": {**runner.provenance(vehicle, built), "scipy": scipy.__version__},
        "source_sha256": source_sha256(), "vehicle": vehicle, "scenario": scenario, "params": built.params,
        "engine": {"integrator": built.integrator, "timestep": built.timestep, "kinematic": built.kinematic,
                   "model_mjb_sha256": built.model_hash, "qpos_eq": np.asarray(built.qpos_eq),
                   **engines.provenance(engine, precision)},
        "inputs": prepared.inputs, "x0": prepared.x0, "speed": prepared.speed,
    })


def task_key(function: str, args: tuple) -> str:
    """The key of a task (pipeline.executor): ``function`` ("module:qualname") of ``args``."""
    return digest({"what": "qc-mujoco task", "key_format": KEY_FORMAT, "grading_version": GRADING_VERSION,
                   "entry_format": codec.FORMAT, "qc_mujoco": __version__, "source_sha256": source_sha256(),
                   "function": function, "args": tuple(args)})


def digest(material) -> str:
    """SHA-256 of ``material``'s codec JSON structure and every array's dtype, shape and bytes."""
    structure, arrays = codec.encode(material)
    h = hashlib.sha256(json.dumps(structure, separators=(",", ":")).encode())
    for a in arrays:
        h.update(f"\0{a.dtype.str}{a.shape}\0".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


@dataclasses.dataclass(frozen=True)
class CacheInfo:
    """A cache folder: whether it is one yet, its entries, their size [bytes], entry temporaries."""

    folder: Path
    is_cache: bool
    entries: int = 0
    total_bytes: int = 0
    temporaries: int = 0


@dataclasses.dataclass(frozen=True)
class RunCache:
    """An open cache folder (:func:`open_cache`)."""

    folder: Path

    def path(self, key: str) -> Path:
        """The entry file of ``key`` (64 lowercase hex digits, else ValueError)."""
        if not isinstance(key, str) or not _KEY.fullmatch(key):
            raise ValueError(f"a run cache key is 64 lowercase hex digits, got {key!r}")
        return self.folder / f"run-{key}.npz"

    def get(self, key: str) -> runner.RunResult | None:
        """The cached result of ``key`` (``cached`` True), or None."""
        result = self.load(key)
        return dataclasses.replace(result, cached=True) if type(result) is runner.RunResult else None

    def put(self, key: str, result: runner.RunResult) -> runner.RunResult:
        if type(result) is not runner.RunResult:
            raise TypeError(f"RunCache.put takes a RunResult, got {type(result).__name__}")
        self.store(key, dataclasses.replace(result, cached=False))
        return result

    def load(self, key: str):
        """The value stored under ``key``, or None (none, or unreadable)."""
        try:
            return codec.loads(files.read_input(self.path(key), what="cache entry"), header=_header(key))
        except (QcError, codec.CodecError):
            return None

    def store(self, key: str, value) -> bool:
        """Store ``value`` atomically; False where the write fails or it exceeds MAX_ENTRY_BYTES."""
        path, (structure, arrays) = self.path(key), codec.encode(value)
        if sum(a.nbytes for a in arrays) > MAX_ENTRY_BYTES:
            return False
        data = codec.pack(structure, arrays, header=_header(key))
        try:
            # Not fsynced (durable=False): an entry is checked when read (the zip's CRCs, its header and
            # key), so one that a power cut empties or tears is a miss; fsync cost 13-19 ms a 3 MB entry here.
            with files.atomic_file(path, what="cache entry", durable=False) as out:
                out.write(data)
        except QcError:
            return False
        return True


def _header(key: str) -> dict:
    return {"key": key, "grading_version": GRADING_VERSION, "qc_mujoco": __version__}


def folder_of(cache) -> Path | None:
    """The folder ``cache`` names: None or False, none; True, :func:`default_folder`; a path."""
    if cache is None or cache is False:
        return None
    if cache is True:
        return default_folder()
    if not isinstance(cache, (str, os.PathLike)) or isinstance(cache, bytes):
        raise QcError(f"cache must be None or False (no cache), True (the user's cache folder) or a folder "
                      f"path, got {arguments.describe(cache)}")
    if not os.fspath(cache):
        raise QcError("cache folder name is empty; give a folder, or no cache (cache=False, --no-cache)")
    return Path(cache)


def open_cache(cache) -> RunCache | None:
    """The RunCache of ``cache``, created and marked if new; QcError where none can be written."""
    folder = folder_of(cache)
    if folder is None:
        return None
    _check_folder(folder, create=True)
    return RunCache(folder)


def _check_folder(folder: Path, *, create: bool) -> bool:
    """Whether ``folder`` is a cache (made when ``create``); QcError if not a folder or another's."""
    where = f"cache folder {str(folder)!r}"
    try:
        names = os.listdir(folder)
    except FileNotFoundError:
        if create:
            files.probe_folder(folder, what=where, create=True)
            _mark(folder)
        return create
    except NotADirectoryError:
        raise QcError(f"cannot use {where}: it is a file, not a folder; give a folder") from None
    except OSError as exc:
        raise QcError(f"cannot use {where}: {exc.strerror or exc}") from None
    if MARKER in names:
        if not _is_our_marker(folder / MARKER):
            raise QcError(f"{where} is another program's cache (its {MARKER} is not qc-mujoco's); "
                          f"give a folder of its own")
    elif all(_TEMPORARY.fullmatch(n) for n in names):
        # Empty, or a cache being created by another process (its probe, its marker's temporary).
        if not create:
            return False
    else:
        fix = "give a new or empty folder" if create else "nothing in it is touched"
        raise QcError(f"{where} is not a qc-mujoco cache (it has no {MARKER} written by qc-mujoco and holds "
                      f"other files); {fix}")
    if create:
        files.probe_folder(folder, what=where, create=False)
        if MARKER not in names:
            _mark(folder)
    return True


def _is_our_marker(path: Path) -> bool:
    try:
        text = files.read_input(path, what="cache marker", size=4096).decode("utf-8", "replace")
    except QcError:
        return False
    return text.startswith(_SIGNATURE) and "qc-mujoco" in text


def _mark(folder: Path) -> None:
    with files.atomic_file(folder / MARKER, what="cache marker") as out:
        out.write(MARKER_TEXT.encode())


def _scan(folder) -> tuple[Path, list[tuple[Path, int]] | None, list[Path]]:
    """The cache ``folder``, its entries (path, size; None: no cache yet) and entry temporaries."""
    folder = default_folder() if folder is None else Path(folder)
    if not _check_folder(folder, create=False):
        return folder, None, []
    entries, temporaries = [], []
    for name in sorted(os.listdir(folder)):
        is_entry = ENTRY.fullmatch(name)
        if not (is_entry or _ENTRY_TEMPORARY.fullmatch(name)):
            continue
        try:
            st = os.lstat(folder / name)
        except FileNotFoundError:
            continue  # written or removed meanwhile
        if stat.S_ISREG(st.st_mode):
            (entries.append((folder / name, st.st_size)) if is_entry else temporaries.append(folder / name))
    return folder, entries, temporaries


def info(folder: str | os.PathLike | None = None) -> CacheInfo:
    """What the cache ``folder`` holds; QcError where it is no cache."""
    folder, entries, temporaries = _scan(folder)
    if entries is None:
        return CacheInfo(folder, is_cache=False)
    return CacheInfo(folder, True, len(entries), sum(size for _, size in entries), len(temporaries))


def clear(folder: str | os.PathLike | None = None) -> CacheInfo:
    """Remove the cache's entries and entry temporaries (QcError first if no cache); what was removed."""
    folder, entries, temporaries = _scan(folder)
    if entries is None:
        return CacheInfo(folder, is_cache=False)
    removed, size, gone = 0, 0, 0
    for path, n in entries:
        try:
            os.unlink(path)
        except FileNotFoundError:
            continue  # another clear got there first
        except OSError as exc:
            raise QcError(f"cannot remove cache entry {str(path)!r}: {exc.strerror or exc}") from None
        removed, size = removed + 1, size + n
    for path in temporaries:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
            gone += 1
    return CacheInfo(folder, True, removed, size, gone)
