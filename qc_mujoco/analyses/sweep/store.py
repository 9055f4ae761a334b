"""A sweep's folder: ``DIR/spec.toml`` and ``DIR/results/part-*.parquet`` (one row per run, parts
written atomically, all with the same columns). An unreadable part is skipped with one line on
stderr, then set aside by the next sweep, which runs its runs again. A ``kill -9``'s temporaries are
removed; ``results.csv`` is replaced only where the manifest lists its very bytes (write_owned)."""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import re
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from qc_mujoco.fileio import files
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep.rows import STATUS_FAILED

__all__ = ["ResultStore", "MANIFEST", "check_name", "remove_stale_temporaries", "check_owned", "write_owned"]

RESULTS = "results"
SPEC = "spec.toml"
UNREADABLE = ".unreadable"  # suffix of a part set aside: .part-<hash>.parquet.unreadable[-n]
MANIFEST = ".qc-mujoco-sweep.json"  # {"written_by": "qc-mujoco", "files": {name: [sha256, ...]}}
NAME_MAX = 255  # bytes in one path component (Linux, macOS)
# files.temp_name's temporaries: of the parts in DIR/results/; the spec, CSV and manifest in DIR/.
_PID = r"(?P<pid>\d+)-[0-9a-f]{8}\.part"
TEMPORARIES = {
    "results": re.compile(rf"^\.part-[0-9a-f]{{16}}\.parquet\.{_PID}$"),
    "": re.compile(rf"^\.(spec\.toml|results\.csv|{re.escape(MANIFEST)})\.{_PID}$"),
}


def check_name(path: str | os.PathLike, *, what: str) -> Path:
    """``path`` as a Path; QcError where the name is too long or cannot be looked up."""
    name = os.fspath(path)
    if any(len(os.fsencode(part)) > NAME_MAX for part in Path(name).parts):
        raise QcError(f"{what} {name!r}: the name is too long (at most {NAME_MAX} bytes per folder name)")
    try:
        os.lstat(name)
    except (FileNotFoundError, NotADirectoryError):
        pass
    except OSError as exc:
        reason = "the name is too long" if exc.errno == errno.ENAMETOOLONG else exc.strerror or exc
        raise QcError(f"{what} {name!r}: {reason}") from None
    return Path(name)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # this process's own pid too
    except ProcessLookupError:
        return False
    except OSError:  # it exists, another user's
        pass
    return True


def remove_stale_temporaries(out: str | os.PathLike) -> None:
    """Remove the TEMPORARIES in ``out`` whose process is gone."""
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


def _sha256(path: str | os.PathLike) -> str:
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
    """``out / name``; QcError unless nothing is there or a regular file whose bytes the manifest lists."""
    path = Path(out) / name
    if not os.path.lexists(path):
        return path
    if os.path.islink(path) or not path.is_file():
        raise QcError(f"refusing to replace {path}: it is not a regular file the testbed wrote; "
                      f"move it, then run the report again")
    try:
        ours = _sha256(path) in _manifest(path.parent).get(name, [])
    except OSError as exc:
        raise QcError(f"cannot read {path}: {exc.strerror or exc}") from None
    if not ours:
        raise QcError(f"refusing to replace {path}: the testbed did not write it (or it was changed since); "
                      f"move it, then run the report again")
    return path


def write_owned(out: str | os.PathLike, name: str, write) -> None:
    """Write ``out / name`` atomically by ``write(tmp_path)``, its SHA-256 listed before the bytes
    replace the old ones (a kill leaves a file the next report may replace)."""
    path = check_owned(out, name)
    listed = _manifest(path.parent)
    old = listed.get(name, [])
    with files.atomic_path(path, what=name) as tmp:
        write(tmp)
        try:
            new = _sha256(tmp)
        except OSError as exc:
            raise QcError(f"cannot write {path}: {exc.strerror or exc}") from None
        _write_manifest(path.parent, {**listed, name: sorted({*old, new})})
    _write_manifest(path.parent, {**listed, name: [new]})


def _atomic_write(path: Path, write) -> None:
    with files.atomic_path(path, what="sweep results") as tmp:  # hidden: pyarrow's discovery skips it
        write(tmp)


def _conform(table: pa.Table, schema: pa.Schema) -> pa.Table:
    """``table`` with the columns of ``schema``, in its order and types (missing ones null)."""
    if table.schema.equals(schema):
        return table
    columns = [table.column(f.name).cast(f.type) if f.name in table.column_names else pa.nulls(table.num_rows, f.type)
               for f in schema]
    return pa.Table.from_arrays(columns, schema=schema)


class ResultStore:
    """One sweep's folder, created by :meth:`bind`; ``what`` names it in messages, ``warn`` prints."""

    def __init__(self, out: str | os.PathLike, *, what: str = "--out", warn=None):
        self.out = check_name(out, what=what)
        self.what = what
        self.results = self.out / RESULTS
        self._schema: pa.Schema | None = None  # the parts' common schema, once read
        self._warn = warn or (lambda message: print(f"qc-mujoco sweep: warning: {message}", file=sys.stderr,
                                                    flush=True))
        self._bad: dict[Path, str] = {}  # unreadable part -> why

    def check(self, spec_source: str) -> None:
        """QcError unless ``out`` can be (or is) the folder of the spec ``spec_source``."""
        if os.path.lexists(self.out) and not self.out.is_dir():
            raise QcError(f"{self.what} {self.out}: is a file, not a folder")
        stored = self.out / SPEC
        if stored.is_file():
            if self.spec_source() != spec_source:
                raise QcError(f"{self.what} {self.out}: holds the results of another spec ({stored} differs); "
                              f"give a new folder or the same spec")
        elif os.path.lexists(stored):
            raise QcError(f"{self.what} {self.out}: its {SPEC} is not a regular file; give a new folder")
        elif self.results.exists() and any(self.parts()):
            raise QcError(f"{self.what} {self.out}: holds results without their {SPEC}; give a new folder")
        if os.path.lexists(self.results) and not self.results.is_dir():
            raise QcError(f"{self.what} {self.out}: its {RESULTS} is not a folder; give a new folder")

    def bind(self, spec_source: str) -> None:
        """:meth:`check`, then make ``out`` the spec's folder (a killed run's temporaries removed)."""
        self.check(spec_source)
        stored = self.out / SPEC
        try:
            self.results.mkdir(parents=True, exist_ok=True)
            if not stored.is_file():
                _atomic_write(stored, lambda p: p.write_text(spec_source))
        except OSError as exc:
            raise QcError(f"{self.what} {self.out}: cannot write: {exc.strerror or exc}") from None
        remove_stale_temporaries(self.out)

    def spec_source(self) -> str:
        path = self.out / SPEC
        if not path.is_file():
            raise QcError(f"{self.out}: no sweep here (no {SPEC}); run `qc-mujoco sweep SPEC --out {self.out}` first")
        try:
            return path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise QcError(f"{self.what} {self.out}: cannot read its {SPEC}: {getattr(exc, 'strerror', None) or exc}") from None

    def parts(self) -> list[Path]:
        """The readable parts, sorted by name (an unreadable one warned about once)."""
        if not self.results.is_dir():
            return []
        found = sorted(p for p in self.results.glob("part-*.parquet") if not p.name.startswith("."))
        return [p for p in found if p not in self._bad and self._read(pq.read_metadata, p) is not None]

    def set_aside(self) -> None:
        """Move every unreadable part to a new hidden name (UNREADABLE)."""
        self.parts()
        for part in list(self._bad):
            for k in range(1, 1000):
                target = part.with_name(f".{part.name}{UNREADABLE}" + (f"-{k}" if k > 1 else ""))
                try:
                    os.link(part, target)
                except FileExistsError:
                    continue
                except OSError as exc:
                    raise QcError(f"cannot move the unreadable part {part} aside: {exc.strerror or exc}") from None
                os.unlink(part)
                break
            del self._bad[part]
        self._schema = None

    def write_part(self, rows: list[dict]) -> Path:
        """Write ``rows`` (column -> value) as one part named by a hash of its run_ids."""
        ids = "".join(sorted(r["run_id"] for r in rows))
        path = self.results / f"part-{hashlib.sha256(ids.encode()).hexdigest()[:16]}.parquet"
        table = pa.Table.from_pylist(rows)
        table = _conform(table, self._common_schema(table.schema))
        _atomic_write(path, lambda p: pq.write_table(table, p))
        return path

    def _common_schema(self, new: pa.Schema) -> pa.Schema:
        """The parts' and ``new``'s schemas united; parts lacking a column are rewritten."""
        if self._schema is None:
            schemas = [s for s in (self._read(pq.read_schema, p) for p in self.parts()) if s is not None]
            self._schema = pa.unify_schemas(schemas, promote_options="permissive") if schemas else new
        union = pa.unify_schemas([self._schema, new], promote_options="permissive")
        if not union.equals(self._schema):
            for part, table in self._tables():
                if not table.schema.equals(union):
                    padded = _conform(table, union)
                    _atomic_write(part, lambda p: pq.write_table(padded, p))
        self._schema = union
        return union

    def _read(self, reader, part: Path):
        """reader(part), or None (the part marked unreadable, warned once) when it fails."""
        try:
            return reader(part)
        except (pa.ArrowException, OSError) as exc:  # what reading a damaged Parquet file raises
            if part not in self._bad:
                self._bad[part] = " ".join(str(exc).split()) or type(exc).__name__
                self._warn(f"skipping {part}: not a readable Parquet file ({self._bad[part]}); "
                           f"its runs count as not stored (a sweep on this folder runs them again)")
            return None

    def _tables(self, columns=None):
        for part in self.parts():
            if (t := self._read(lambda p: pq.read_table(p, columns=columns), part)) is not None:
                yield part, t

    def stored(self) -> dict[str, str]:
        """run_id -> status of every stored run."""
        return {run_id: status for _, t in self._tables(["run_id", "status"])
                for run_id, status in zip(t.column("run_id").to_pylist(), t.column("status").to_pylist())}

    def drop_failed(self) -> int:
        """Remove the failed rows from every part (a part left empty is deleted); returns how many."""
        removed = 0
        for part, t in self._tables():
            kept = t.filter(pc.not_equal(t.column("status"), STATUS_FAILED))
            removed += t.num_rows - kept.num_rows
            if kept.num_rows == 0:
                part.unlink()
            elif kept.num_rows < t.num_rows:
                _atomic_write(part, lambda p: pq.write_table(kept, p))
        self._schema = None
        return removed

    def read(self) -> pa.Table:
        """Every stored row, one table sorted by index."""
        tables = [t for _, t in self._tables()]
        if not tables:
            return pa.table({"run_id": pa.array([], pa.string()), "index": pa.array([], pa.int64())})
        return pa.concat_tables(tables, promote_options="permissive").sort_by("index")
