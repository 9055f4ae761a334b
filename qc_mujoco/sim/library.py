"""MuJoCo's version and printed warnings (for the layers above sim/, which never import mujoco),
and whether an optional engine's modules are installed."""

from __future__ import annotations

import functools
import importlib.util

import mujoco


def version() -> str:
    return mujoco.__version__


def quiet_warnings() -> None:
    """Stop MuJoCo printing warnings to MUJOCO_LOG.TXT (the engine reads mjData.warning)."""
    mujoco.set_mju_user_warning(lambda message: None)


@functools.cache
def installed(*modules: str) -> bool:
    """Whether every one of ``modules`` is importable (once per process: a sweep asks per run)."""
    return all(importlib.util.find_spec(m) is not None for m in modules)
