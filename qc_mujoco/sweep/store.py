"""A sweep's results on disk: ``DIR/results/part-*.parquet``, one row per run, each part
written atomically (a hidden temporary file renamed into place), so that a sweep killed at
any moment leaves only whole parts; and ``DIR/spec.toml``, the spec the results belong to.

Every part has the same columns (the union of all rows'; a part written before a new column
appeared, e.g. one of failed runs only, is rewritten with it as nulls), so that
``pyarrow.dataset.dataset(DIR / "results")`` reads them all; :meth:`ResultStore.read` gives
one table sorted by run index.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from qc_mujoco import files
from qc_mujoco.errors import QcError
from qc_mujoco.sweep.rows import STATUS_FAILED

__all__ = ["ResultStore"]

RESULTS = "results"
SPEC = "spec.toml"


def _atomic_write(path: Path, write) -> None:
    """write(tmp_path) to a hidden temporary (skipped by pyarrow's dataset discovery), then
    flush and rename it to ``path`` (files.atomic_path)."""
    with files.atomic_path(path, what="sweep results") as tmp:
        write(tmp)


def _conform(table: pa.Table, schema: pa.Schema) -> pa.Table:
    """``table`` with the columns of ``schema``, in its order and types (missing ones null)."""
    if table.schema.equals(schema):
        return table
    columns = [table.column(f.name).cast(f.type) if f.name in table.column_names else pa.nulls(table.num_rows, f.type)
               for f in schema]
    return pa.Table.from_arrays(columns, schema=schema)


class ResultStore:
    """The results folder of one sweep (``out``), created on first use."""

    def __init__(self, out: str | os.PathLike):
        self.out = Path(out)
        self.results = self.out / RESULTS
        self._schema: pa.Schema | None = None  # the parts' common schema, once read

    def bind(self, spec_source: str) -> None:
        """Make ``out`` the folder of the spec whose text is ``spec_source``: written the
        first time, refused (QcError) if ``out`` holds another spec's results."""
        if self.out.exists() and not self.out.is_dir():
            raise QcError(f"--out {self.out}: is a file")
        stored = self.out / SPEC
        if stored.is_file():
            if stored.read_text() != spec_source:
                raise QcError(f"--out {self.out}: holds the results of another spec ({stored} differs); "
                              f"give a new folder or the same spec")
        elif self.results.exists() and any(self.parts()):
            raise QcError(f"--out {self.out}: holds results without their {SPEC}; give a new folder")
        try:
            self.results.mkdir(parents=True, exist_ok=True)
            if not stored.is_file():
                _atomic_write(stored, lambda p: p.write_text(spec_source))
        except OSError as exc:
            raise QcError(f"--out {self.out}: cannot write: {exc.strerror or exc}") from None

    def spec_source(self) -> str:
        path = self.out / SPEC
        if not path.is_file():
            raise QcError(f"{self.out}: no sweep here (no {SPEC}); run `qc-mujoco sweep SPEC --out {self.out}` first")
        return path.read_text()

    def parts(self) -> list[Path]:
        """The complete parts, sorted by name."""
        if not self.results.is_dir():
            return []
        return sorted(p for p in self.results.glob("part-*.parquet") if not p.name.startswith("."))

    def write_part(self, rows: list[dict]) -> Path:
        """Write ``rows`` (column -> value) as one new part, atomically; returns its path.
        The part's name hashes its run_ids, so the same runs always land in the same file."""
        ids = "".join(sorted(r["run_id"] for r in rows))
        path = self.results / f"part-{hashlib.sha256(ids.encode()).hexdigest()[:16]}.parquet"
        table = pa.Table.from_pylist(rows)
        schema = self._common_schema(table.schema)
        table = _conform(table, schema)
        _atomic_write(path, lambda p: pq.write_table(table, p))
        return path

    def _common_schema(self, new: pa.Schema) -> pa.Schema:
        """The union of the stored parts' schemas and ``new``; parts lacking a column of it
        are rewritten (atomically) with that column as nulls."""
        if self._schema is None:
            schemas = [pq.read_schema(p) for p in self.parts()]
            self._schema = pa.unify_schemas(schemas, promote_options="permissive") if schemas else new
        union = pa.unify_schemas([self._schema, new], promote_options="permissive")
        if not union.equals(self._schema):
            for part in self.parts():
                if not pq.read_schema(part).equals(union):
                    padded = _conform(pq.read_table(part), union)
                    _atomic_write(part, lambda p: pq.write_table(padded, p))
        self._schema = union
        return union

    def stored(self) -> dict[str, str]:
        """run_id -> status of every stored run."""
        out = {}
        for part in self.parts():
            t = pq.read_table(part, columns=["run_id", "status"])
            out.update(zip(t.column("run_id").to_pylist(), t.column("status").to_pylist()))
        return out

    def drop_failed(self) -> int:
        """Remove the failed rows from every part (each part rewritten atomically, or
        deleted when nothing is left); returns how many were removed."""
        removed = 0
        for part in self.parts():
            t = pq.read_table(part)
            keep = pc.not_equal(t.column("status"), STATUS_FAILED)
            n_keep = pc.sum(keep.cast(pa.int64())).as_py() or 0
            if n_keep == t.num_rows:
                continue
            removed += t.num_rows - n_keep
            if n_keep == 0:
                part.unlink()
            else:
                kept = t.filter(keep)
                _atomic_write(part, lambda p: pq.write_table(kept, p))
        self._schema = None
        return removed

    def read(self) -> pa.Table:
        """Every stored row, one table sorted by index (columns unified across parts)."""
        tables = [pq.read_table(p) for p in self.parts()]
        if not tables:
            return pa.table({"run_id": pa.array([], pa.string()), "index": pa.array([], pa.int64())})
        table = pa.concat_tables(tables, promote_options="permissive")
        return table.sort_by("index")
