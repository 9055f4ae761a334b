"""MuJoCo itself, for the layers above sim/ (the only layer that imports mujoco): its version
and its printed warnings."""

from __future__ import annotations

import mujoco


def version() -> str:
    """The MuJoCo bindings' version, e.g. '3.3.0' (a run's provenance)."""
    return mujoco.__version__


def quiet_warnings() -> None:
    """Stop MuJoCo printing its warnings to stderr and appending them to MUJOCO_LOG.TXT in the
    working folder: the engine reads the same warnings from mjData.warning and turns a
    divergence into a one-line error, so the printed copies only repeat it."""
    mujoco.set_mju_user_warning(lambda message: None)

