"""A sweep's results: ``DIR/spec.toml`` and ``DIR/results/part-*.parquet``, one row per run,
each part written atomically (a killed sweep leaves only whole parts), all with the same
columns (``pyarrow.dataset.dataset(DIR / "results")`` reads them). An unreadable part is
skipped with one line on stderr; the next sweep moves it aside and runs its runs again.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from qc_mujoco.fileio import files
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep import folder
from qc_mujoco.analyses.sweep.rows import STATUS_FAILED

__all__ = ["ResultStore"]

RESULTS = "results"
SPEC = "spec.toml"
UNREADABLE = ".unreadable"  # suffix of a part set aside: .part-<hash>.parquet.unreadable[-n]
_BAD = (pa.ArrowException, OSError)  # what reading a damaged Parquet file raises


def _warn(message: str) -> None:
    print(f"qc-mujoco sweep: warning: {message}", file=sys.stderr, flush=True)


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
    """The results folder of one sweep (``out``), created by :meth:`bind`; ``what`` names it in
    messages, ``warn`` takes each one-line warning (default: stderr)."""

    def __init__(self, out: str | os.PathLike, *, what: str = "--out", warn=None):
        self.out = folder.check_name(out, what=what)
        self.what = what
        self.results = self.out / RESULTS
        self._schema: pa.Schema | None = None  # the parts' common schema, once read
        self._warn = warn or _warn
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
        """Make ``out`` the folder of the spec ``spec_source`` (after :meth:`check`), and remove
        the temporaries a killed run left in it."""
        self.check(spec_source)
        stored = self.out / SPEC
        try:
            self.results.mkdir(parents=True, exist_ok=True)
            if not stored.is_file():
                _atomic_write(stored, lambda p: p.write_text(spec_source))
        except OSError as exc:
            raise QcError(f"{self.what} {self.out}: cannot write: {exc.strerror or exc}") from None
        folder.remove_stale_temporaries(self.out)

    def spec_source(self) -> str:
        """The text of the folder's spec.toml, else QcError."""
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

    def set_aside(self) -> list[Path]:
        """Move every unreadable part to a new hidden name beside it (``.NAME.unreadable``);
        returns the new names."""
        self.parts()
        moved = []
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
                moved.append(target)
                break
            del self._bad[part]
        self._schema = None
        return moved

    def write_part(self, rows: list[dict]) -> Path:
        """Write ``rows`` (column -> value) as one part named by a hash of its run_ids."""
        ids = "".join(sorted(r["run_id"] for r in rows))
        path = self.results / f"part-{hashlib.sha256(ids.encode()).hexdigest()[:16]}.parquet"
        table = pa.Table.from_pylist(rows)
        table = _conform(table, self._common_schema(table.schema))
        _atomic_write(path, lambda p: pq.write_table(table, p))
        return path

    def _common_schema(self, new: pa.Schema) -> pa.Schema:
        """The union of the parts' schemas and ``new``; parts lacking a column are rewritten."""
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
        except _BAD as exc:
            if part not in self._bad:
                self._bad[part] = " ".join(str(exc).split()) or type(exc).__name__
                self._warn(f"skipping {part}: not a readable Parquet file ({self._bad[part]}); "
                           f"its runs count as not stored (a sweep on this folder runs them again)")
            return None

    def _tables(self, columns=None):
        """(part, table) of every readable part."""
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
        table = pa.concat_tables(tables, promote_options="permissive")
        return table.sort_by("index")
