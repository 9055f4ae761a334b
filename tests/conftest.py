"""Test-wide settings."""

import os

# Tiny matrices (6x6 to 16x16 expm) run ~100x slower with OpenBLAS's worker threads on a
# shared 2-core machine; one thread is also what qc_mujoco's command line uses.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")  # no display in CI

import mujoco  # noqa: E402

# The engine reads MuJoCo's warnings from mjData.warning; keep the printed copies (and
# MUJOCO_LOG.TXT in the working folder) out of the test run, as the command line does.
mujoco.set_mju_user_warning(lambda message: None)
