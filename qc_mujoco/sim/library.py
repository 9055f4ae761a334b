"""MuJoCo's version and printed warnings, for the layers above sim/ (which never import mujoco)."""

from __future__ import annotations

import mujoco


def version() -> str:
    """The MuJoCo bindings' version, e.g. '3.3.0' (a run's provenance)."""
    return mujoco.__version__


def quiet_warnings() -> None:
    """Stop MuJoCo printing its warnings and appending them to MUJOCO_LOG.TXT: the engine
    reads them from mjData.warning, so the printed copies only repeat it."""
    mujoco.set_mju_user_warning(lambda message: None)

