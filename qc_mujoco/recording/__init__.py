"""Writes a RunResult to a Rerun ``.rrd`` file or a live viewer (:func:`stream.log_run` for both).
Names are imported on first use (PEP 562): a run without a recording never pays Rerun's ~0.4 s.
:func:`pandas_hidden` keeps pandas out: ``pyarrow.array``'s first call imports it (0.3-0.5 s, a third
of a default ``qc-mujoco run``); under it pyarrow records pandas absent (and keeps it so: only the
command line uses it), and the arrays are byte for byte the same."""

from __future__ import annotations

import contextlib
import importlib as _importlib
import sys

# Public name -> the submodule it comes from (entity paths and colours: recording.entities).
_PUBLIC = {
    **dict.fromkeys(("DEFAULT_OUT_DIR", "check_destination", "default_path", "save"), "writer"),
    **dict.fromkeys(("check_viewer", "no_display_reason", "spawn", "viewer_executable"), "viewer"),
    **dict.fromkeys(("blueprint", "log_run", "recording_id", "report_markdown"), "stream"),
    "scene_rows": "scene", "series_columns": "series",
}
_MODULES = ("background", "entities", "scene", "series", "stream", "viewer", "writer")
__all__ = sorted([*_PUBLIC, "pandas_hidden"])


class _NoPandas:
    """A meta path finder that refuses pandas, as if not installed."""

    @staticmethod
    def find_spec(name, path=None, target=None):
        if name == "pandas" or name.startswith("pandas."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


@contextlib.contextmanager
def pandas_hidden():
    """While in force ``import pandas`` fails, unless pandas is already imported."""
    if "pandas" in sys.modules:
        yield
        return
    sys.meta_path.insert(0, _NoPandas)
    try:
        yield
    finally:
        sys.meta_path.remove(_NoPandas)


def __getattr__(name: str):
    if name in _MODULES:  # recording.series, ...: importing it makes it an attribute
        return _importlib.import_module(f"{__name__}.{name}")
    if name not in _PUBLIC:
        raise AttributeError(f"module 'qc_mujoco.recording' has no attribute {name!r}")
    globals()[name] = value = getattr(_importlib.import_module(f"{__name__}.{_PUBLIC[name]}"), name)
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC) | set(_MODULES))
