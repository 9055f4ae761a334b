"""``__version__``: the installed distribution's, ``importlib.metadata.version("qc-mujoco")``
(pyproject.toml's version when it was installed, ``pip install -e .`` included). A source
checkout that was never installed, only put on ``sys.path``, has no metadata: the version
is then read from the pyproject.toml beside the package (tomllib), "0+unknown" without one.
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def _version() -> str:
    try:
        return importlib.metadata.version("qc-mujoco")
    except importlib.metadata.PackageNotFoundError:
        import tomllib  # only without metadata

        try:
            with open(PYPROJECT, "rb") as f:
                return str(tomllib.load(f)["project"]["version"])
        except (OSError, KeyError, TypeError, tomllib.TOMLDecodeError):
            return "0+unknown"  # a PEP 440 local version, below every release


__version__ = _version()
