"""Writes a RunResult to a Rerun ``.rrd`` file or a live viewer (:func:`stream.log_run` for both).
Names are imported on first use (PEP 562): a run without a recording never pays Rerun's ~0.4 s."""

from __future__ import annotations

import importlib as _importlib

# Public name -> the submodule it comes from (entity paths and colours: recording.entities).
_PUBLIC = {
    **dict.fromkeys(("DEFAULT_OUT_DIR", "check_destination", "default_path", "save"), "writer"),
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
    globals()[name] = value = getattr(_importlib.import_module(f"{__name__}.{_PUBLIC[name]}"), name)
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC) | set(_MODULES))
