"""What every study shares: its TOML file shipped in this package, sweep specs written as TOML
text (so that each sweep folder stores the spec it holds), its sweeps run as one batch on the
executor, each in its own folder DIR/sweeps/<name>/, and the printing of an error."""

from __future__ import annotations

import importlib.resources
import json
import math
import tomllib
from pathlib import Path

from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep import driver
from qc_mujoco.analyses.sweep.spec import SweepSpec, parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore
from qc_mujoco.fileio.formatting import percent

__all__ = ["load_study_file", "sweep_spec", "run_sweeps", "read_sweep", "pct"]

SWEEPS_DIR = "sweeps"


def load_study_file(filename: str) -> dict:
    """The parsed TOML study file ``filename`` shipped in qc_mujoco.analyses.studies."""
    return tomllib.loads(importlib.resources.files(__package__).joinpath(filename).read_text())


def sweep_spec(spec: dict, *, origin: str) -> SweepSpec:
    """The checked SweepSpec of a spec dict (scenario, description, extras, grid, fixed), written as
    TOML and parsed back: its values are strings, numbers, booleans and lists of them, written alike
    in JSON and TOML."""
    lines = [f"{k} = {json.dumps(spec[k])}" for k in ("scenario", "description", "extras") if k in spec]
    for table in ("grid", "fixed"):
        if spec.get(table):
            lines += ["", f"[{table}]"] + [f"{k} = {json.dumps(v)}" for k, v in spec[table].items()]
    return parse_spec("\n".join(lines) + "\n", origin=origin)


def run_sweeps(specs: dict, out: Path, *, progress: bool = True, **options) -> dict:
    """Run each {name: SweepSpec} in out/sweeps/<name>/ (resuming what is stored) as one batch;
    {name: SweepOutcome}. ``options``: driver.run_sweeps'."""
    outcomes = driver.run_sweeps([(spec, out / SWEEPS_DIR / name) for name, spec in specs.items()],
                                 progress=progress, **options)
    return dict(zip(specs, outcomes))


def read_sweep(out: Path, name: str):
    """(SweepSpec, pyarrow.Table of its rows) of the study's sweep ``name``."""
    store = ResultStore(out / SWEEPS_DIR / name)
    spec = parse_spec(store.spec_source(), origin=str(store.out / "spec.toml"))
    table = store.read()
    if table.num_rows == 0:
        raise QcError(f"{store.out}: no results stored")
    return spec, table


def pct(error: float) -> str:
    """An error [-] as a percentage, "failed" where it is not finite (a run failed)."""
    return percent(error, ".3g") if math.isfinite(error) else "failed"
