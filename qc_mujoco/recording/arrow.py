"""Rerun's arrays without pandas: ``pyarrow.array``'s first call imports pandas (0.3-0.5 s, a third
of a default ``qc-mujoco run``). Under :func:`pandas_hidden` pyarrow records pandas absent (and
keeps it so: only the command line uses it); the arrays are byte for byte the same.
"""

from __future__ import annotations

import contextlib
import sys

__all__ = ["pandas_hidden"]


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
