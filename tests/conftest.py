"""Test-wide settings.

No BLAS thread setting here: numpy is imported first (by matplotlib), as in a notebook, and the
reference limits its own BLAS threads (linear_ref.blas; tests/test_blas_limit.py).
"""

import matplotlib

matplotlib.use("Agg")  # no display in CI

import mujoco  # noqa: E402

# The engine reads MuJoCo's warnings from mjData.warning; keep the printed copies (and
# MUJOCO_LOG.TXT in the working folder) out of the test run, as the command line does.
mujoco.set_mju_user_warning(lambda message: None)

import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _own_cache_folder(tmp_path_factory, monkeypatch):
    """The command line caches runs in the user's cache folder: every test gets an empty one
    (subprocesses inherit it), so that tests compute their runs and leave nothing in ~/.cache."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
