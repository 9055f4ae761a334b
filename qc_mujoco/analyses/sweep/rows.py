"""One sweep run as one table row (:class:`RunRecord`), read generically from the graded comparison."""

from __future__ import annotations

import dataclasses
import math
import socket
from dataclasses import dataclass, field

import numpy as np

from qc_mujoco.grading import compare
from qc_mujoco.analyses.sweep.points import RunConfig

__all__ = ["RunRecord", "record_from_result", "failed_record", "metrics_from_comparison", "STATUS_OK",
           "STATUS_FAILED", "CHANNEL_METRICS"]

STATUS_OK, STATUS_FAILED = "ok", "failed"
CHANNEL_METRICS = ("nrmse", "max_abs_error")  # per channel: <channel>_<metric>
_SKIP = {"channels", "findings"}  # Comparison fields that are not diagnostics: read as fixed here
MAX_DEPTH = 3  # nesting levels flattened (comparison -> diagnostics -> per-channel dict)


@dataclass(frozen=True)
class RunRecord:
    """The outcome of one run (what a worker sends back)."""

    run_id: str
    index: int
    status: str  # STATUS_OK or STATUS_FAILED
    error: str = ""  # where failed: the exception's type and message
    verdict: str = ""  # compare.VERDICTS; '' where failed
    metrics: dict = field(default_factory=dict)  # metrics_from_comparison's, flat
    wall_time_s: float = math.nan  # [s] the whole run on its worker: prepare, engine, grading
    engine_wall_time_s: float = math.nan  # [s] its share of the rollout
    worker: str = ""  # the host name
    provenance: dict = field(default_factory=dict)  # runner.provenance: column -> text

    def to_row(self, config: RunConfig) -> dict:
        """Column -> value: ``config``'s index (a cached record may be another sweep's), vectors as
        space-separated text, a road file's SHA-256 as prov_road_sha256."""
        row = {"run_id": self.run_id, "index": config.index,
               **{n: " ".join(f"{x:g}" for x in v) if isinstance(v, tuple) else v for n, v in config.axes},
               "status": self.status, "error": self.error, "verdict": self.verdict, **self.metrics,
               "wall_time_s": self.wall_time_s, "engine_wall_time_s": self.engine_wall_time_s,
               "worker": self.worker,
               **{f"prov_{k}": str(v) for k, v in self.provenance.items()}}
        if config.road_sha256:
            row["prov_road_sha256"] = config.road_sha256
        return row


def metrics_from_comparison(comparison) -> dict:
    """A compare.Comparison flat: ``<channel>_<metric>``, ``worst_displacement_nrmse``, every other
    field by name (dataclasses and dicts field by field: ``contact_lift_off``; sequences by length:
    ``flights_engine_flights_count``; arrays left out)."""
    out: dict = {}
    for name, m in comparison.channels.items():
        for metric in CHANNEL_METRICS:
            out[f"{name}_{metric}"] = float(getattr(m, metric))
    disp = [out[f"{n}_nrmse"] for n in compare.DISPLACEMENTS if f"{n}_nrmse" in out]
    out["worst_displacement_nrmse"] = float(np.nanmax(disp)) if disp and not np.all(np.isnan(disp)) else math.nan
    for f in dataclasses.fields(comparison):
        if f.name not in _SKIP:
            _flatten(out, f.name, getattr(comparison, f.name), depth=0)
    out.pop("verdict", None)  # its own column
    return out


def _flatten(out: dict, key: str, value, *, depth: int) -> None:
    if value is None:
        out[key] = math.nan
    elif isinstance(value, (bool, np.bool_)):
        out[key] = bool(value)
    elif isinstance(value, (int, float, np.integer, np.floating)):
        out[key] = float(value)
    elif isinstance(value, str):
        out[key] = value
    elif depth >= MAX_DEPTH:
        return
    elif dataclasses.is_dataclass(value):
        for g in dataclasses.fields(value):
            _flatten(out, f"{key}_{g.name}", getattr(value, g.name), depth=depth + 1)
    elif isinstance(value, dict):
        for k, v in value.items():
            _flatten(out, f"{key}_{k}", v, depth=depth + 1)
    elif isinstance(value, (tuple, list)):
        out[f"{key}_count"] = float(len(value))
    # arrays are not table cells: left out


def record_from_result(config: RunConfig, result, *, wall_time_s: float, extra: dict | None = None) -> RunRecord:
    """The record of a graded runner.RunResult: metrics, duration_s, timestep_s, nstep, ``extra``."""
    metrics = metrics_from_comparison(result.comparison)
    metrics.update(duration_s=float(result.scenario.duration), timestep_s=float(result.timestep),
                   nstep=float(result.t.size - 1))
    metrics.update(extra or {})
    return RunRecord(run_id=config.run_id, index=config.index, status=STATUS_OK, verdict=result.verdict,
                     metrics=metrics, wall_time_s=float(wall_time_s),
                     engine_wall_time_s=float(result.engine.wall_time_s), worker=socket.gethostname(),
                     provenance=dict(result.provenance))


def failed_record(config: RunConfig, exc: BaseException, *, wall_time_s: float) -> RunRecord:
    message = " ".join(str(exc).split()) or "(no message)"
    return RunRecord(run_id=config.run_id, index=config.index, status=STATUS_FAILED,
                     error=f"{type(exc).__name__}: {message}", wall_time_s=float(wall_time_s),
                     worker=socket.gethostname())
