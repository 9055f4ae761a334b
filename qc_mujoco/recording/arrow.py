"""Rerun's arrays without pandas: a command that writes one recording and exits skips pandas' import.

Rerun converts every value it logs with ``pyarrow.array``, whose first call asks pyarrow's
pandas shim whether pandas is installed, which imports pandas (0.3-0.5 s measured here, a
third of a default ``qc-mujoco run``) only to learn that none of the values are pandas
objects. While :func:`pandas_hidden` is in force, pandas cannot be imported, so the shim
records it as absent and the arrays are built from the same numpy arrays and lists, byte for
byte the same (``rerun rrd compare`` finds the recordings equal).

For a process that goes on, and may use pandas with pyarrow, this is not free: the shim keeps
"absent" until a pyarrow call that needs pandas (``Table.from_pandas``, ``to_pandas``) imports
it, and until then ``pyarrow.array`` of a pandas Series reads it as a plain sequence. So only
the command line uses it (cli/run.py); the API's ``save`` leaves pandas alone. Where pandas is
already imported, nothing changes.
"""

from __future__ import annotations

import contextlib
import sys

__all__ = ["pandas_hidden"]


class _NoPandas:
    """A meta path finder that refuses pandas (ModuleNotFoundError, as if not installed)."""

    @staticmethod
    def find_spec(name, path=None, target=None):
        if name == "pandas" or name.startswith("pandas."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


@contextlib.contextmanager
def pandas_hidden():
    """While in force, ``import pandas`` fails, unless pandas is already imported; afterwards
    it imports as usual."""
    if "pandas" in sys.modules:
        yield
        return
    sys.meta_path.insert(0, _NoPandas)
    try:
        yield
    finally:
        sys.meta_path.remove(_NoPandas)
