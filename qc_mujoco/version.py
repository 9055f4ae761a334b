"""``__version__``: the installed distribution's, else pyproject.toml's beside the package, else
"0+unknown"."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"

try:
    __version__ = importlib.metadata.version("qc-mujoco")
except importlib.metadata.PackageNotFoundError:
    import tomllib  # only without metadata

    try:
        with open(PYPROJECT, "rb") as f:
            __version__ = str(tomllib.load(f)["project"]["version"])
    except (OSError, KeyError, TypeError, tomllib.TOMLDecodeError):
        __version__ = "0+unknown"  # a PEP 440 local version, below every release
