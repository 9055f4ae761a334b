"""A recording, logged in one sequence for a file and a viewer, under an id hashed from its
content. Nothing depends on when it was written: ``rerun rrd compare`` finds two runs' equal."""

from __future__ import annotations

import hashlib
import json
import uuid

import numpy as np
import rerun as rr

from qc_mujoco.recording.layout import blueprint
from qc_mujoco.recording.entities import APPLICATION_ID, REPORT
from qc_mujoco.recording.panel import report_markdown
from qc_mujoco.recording.scene import log_scene
from qc_mujoco.recording.series import log_series, series_columns

__all__ = ["log_run", "new_stream", "recording_id"]


def recording_id(result) -> str:
    """A UUID hashed from the run's configuration, provenance and every recorded series."""
    config = {"vehicle": result.vehicle, "integrator": result.integrator, "timestep": result.timestep,
              "scenario": [result.scenario.name, result.scenario.kind, result.scenario.duration,
                           result.scenario.options, result.scenario.representation],
              "params": result.params.to_dict(), "provenance": result.provenance}
    digest = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode())
    for path, fields in series_columns(result).items():
        for field, values in fields.items():
            digest.update(f"{path}:{field}".encode())
            digest.update(np.ascontiguousarray(values).tobytes())
    return str(uuid.UUID(bytes=digest.digest()[:16], version=4))


def new_stream(result) -> rr.RecordingStream:
    """A stream: no default properties (the start time); batcher NEVER: chunks in program order."""
    return rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(result), send_properties=False,
                              batcher_config=rr.ChunkBatcherConfig.NEVER())


def log_run(rec: rr.RecordingStream, result) -> None:
    """Log the run; the blueprint last (a view made before the car exists starts its camera wrong)."""
    rec.send_recording_name(f"{result.vehicle} {result.scenario.name}")
    rec.send_property("run", rr.AnyValues(vehicle=result.vehicle, scenario=result.scenario.name,
                                          integrator=result.integrator, timestep=result.timestep,
                                          verdict=result.comparison.verdict))
    rec.log(REPORT, rr.TextDocument(report_markdown(result), media_type=rr.MediaType.MARKDOWN),
            static=True, strict=True)
    log_scene(rec, result)
    log_series(rec, result)
    rec.send_blueprint(blueprint(result), make_active=True, make_default=True)
