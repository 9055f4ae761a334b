"""Writes a RunResult to Rerun, a ``.rrd`` file or a live viewer: one module per concern, and
:func:`stream.log_run` logs the whole content for both. Names are imported on first use (PEP
562): ``writer``'s checks import no Rerun, so a run without a recording never pays its ~0.4 s."""

from __future__ import annotations

import importlib as _importlib

# Public name -> the submodule it comes from.
_PUBLIC = {
    **dict.fromkeys((
        "AIRBORNE", "AIRBORNE_LABEL", "AIRBORNE_PLOT", "AIRBORNE_SERIES", "APPLICATION_ID", "BODY", "CAR",
        "CHANNEL_SERIES", "CONTACT", "ENGINE", "ERROR", "PLOTS", "REFERENCE", "REFERENCE_AIRBORNE",
        "REFERENCE_AIRBORNE_LABEL", "REPORT", "ROAD", "ROAD_FIELD", "ROAD_INPUT", "ROAD_INPUT_SERIES", "SCALARS",
        "SCENE_RATE_HZ", "SEAT", "SPRINGS", "STEP", "TERRAIN", "TIME", "TREAD_FIELD", "TYRE", "TYRE_LOAD",
        "TYRE_LOAD_SERIES", "WORLD", "plot_path"), "entities"),
    **dict.fromkeys(("DEFAULT_OUT_DIR", "check_destination", "check_path", "default_path", "save"), "writer"),
    **dict.fromkeys(("check_viewer", "no_display_reason", "spawn", "viewer_executable"), "viewer"),
    "blueprint": "layout", "report_markdown": "panel", "scene_rows": "scene", "series_columns": "series",
    "log_run": "stream", "recording_id": "stream", "pandas_hidden": "arrow",
}
_MODULES = ("arrow", "entities", "layout", "panel", "scene", "series", "stream", "viewer", "writer")
__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name in _MODULES:  # recording.series, ...: importing it makes it an attribute
        return _importlib.import_module(f"{__name__}.{name}")
    if name not in _PUBLIC:
        raise AttributeError(f"module 'qc_mujoco.recording' has no attribute {name!r}")
    value = globals()[name] = getattr(_importlib.import_module(f"{__name__}.{_PUBLIC[name]}"), name)
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC) | set(_MODULES))
