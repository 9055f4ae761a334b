"""Start-up: a run imports no more of SciPy than it uses, nor MuJoCo's OpenGL backend, and the
root search that replaced scipy.optimize.brentq (linear_ref.roots) returns scipy's very floats.

The import checks run in a fresh interpreter (this one has imported everything by now).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.optimize

from linear_ref.roots import RTOL, brentq

# What `qc-mujoco run` needs of SciPy is scipy.linalg (expm, matrix_balance); these it does not.
UNUSED = ("scipy.optimize", "scipy.signal", "scipy.sparse", "scipy.special", "scipy.fft")


def _imported_after(statement: str) -> set[str]:
    """The modules of UNUSED that a fresh interpreter holds after ``statement``."""
    code = f"import sys\n{statement}\nprint(' '.join(m for m in {UNUSED!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


@pytest.mark.parametrize("statement", [
    "import linear_ref",
    "import qc_mujoco.sim.model",
    "import qc_mujoco.cli.run",  # what `qc-mujoco run` imports before it simulates
], ids=["linear_ref", "model", "run_command"])
def test_a_run_imports_no_scipy_it_does_not_use(statement):
    assert _imported_after(statement) == set()


def _polynomial(c):
    def f(s):  # Horner, as linear_ref.switching evaluates its switching functions
        v = 0.0
        for ci in reversed(c):
            v = v * s + ci
        return v
    return f


def _cases():
    """(function, lo, hi, xtol, rtol) with a sign change on [lo, hi]: random polynomials of
    the switching functions' degrees (<= 15) and scales (1e-12 to 1e3), and smooth,
    steep and flat functions with their roots at awkward places."""
    rng = np.random.default_rng(20261217)
    cases = []
    while len(cases) < 400:
        deg = int(rng.integers(1, 16))
        f = _polynomial(list(rng.normal(size=deg + 1) * 10.0 ** rng.uniform(-12, 3, size=deg + 1)))
        lo, hi = sorted(rng.uniform(-2.0, 2.0, size=2))
        if f(lo) * f(hi) < 0:
            cases.append((f, float(lo), float(hi), float(10 ** rng.uniform(-16, -3)),
                          float(RTOL * 10 ** rng.uniform(0, 6))))
    cases += [
        (math.cos, 0.0, 3.0, 1e-16, RTOL),
        (lambda x: math.tanh(1e4 * (x - 1e-6)), 0.0, 1.0, 1e-15, 1e-14),  # a step: mostly bisection
        (lambda x: (x - 0.3) ** 9, 0.0, 1.0, 1e-10, RTOL),  # flat at its root
        (lambda x: math.exp(x) - 2.0, -50.0, 50.0, 2e-12, RTOL),
        (lambda x: x, 0.0, 1.0, 1e-12, RTOL),  # the root at the bracket's end
        (lambda x: 1e-300 * (x - 0.5), 0.0, 1.0, 1e-16, RTOL),  # values near underflow
    ]
    return cases


def test_brentq_gives_scipys_floats_bit_for_bit():
    for f, lo, hi, xtol, rtol in _cases():
        ours, theirs = brentq(f, lo, hi, xtol=xtol, rtol=rtol), scipy.optimize.brentq(f, lo, hi, xtol=xtol, rtol=rtol)
        assert ours == theirs, (lo, hi, xtol, rtol, ours, theirs)


@pytest.mark.parametrize("f, lo, hi, kwargs, error, match", [
    (lambda x: x * x + 1.0, -1.0, 1.0, {}, ValueError, "different signs"),
    (lambda x: math.nan, -1.0, 1.0, {}, ValueError, "NaN"),
    (lambda x: x, -1.0, 1.0, {"xtol": 0.0}, ValueError, "xtol"),
    (lambda x: x, -1.0, 1.0, {"rtol": 1e-17}, ValueError, "rtol"),
    (math.cos, 0.0, 3.0, {"xtol": 1e-16, "maxiter": 2}, RuntimeError, "converge"),
], ids=["no_sign_change", "nan", "xtol", "rtol", "maxiter"])
def test_brentq_refuses_what_scipy_refuses(f, lo, hi, kwargs, error, match):
    with pytest.raises(error, match=match):
        brentq(f, lo, hi, **kwargs)
    with pytest.raises(error):
        scipy.optimize.brentq(f, lo, hi, **kwargs)


def test_a_run_without_a_recording_imports_no_rerun(tmp_path):
    """`qc-mujoco run --no-recording` checks its folders, simulates and prints, never
    importing Rerun (what a recording needs, 0.3-0.5 s of start-up)."""
    code = ("import sys\nfrom qc_mujoco.cli import main\n"
            "code = main(['run', '--scenario', 'road_step', '--duration', '0.2', '--no-cache', '--no-recording'])\n"
            "print(code, 'rerun' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path)
    assert out.stdout.split()[-2:] == ["0", "False"], out.stdout + out.stderr
    assert not (tmp_path / "out").exists()  # and wrote nothing


@pytest.mark.parametrize("user_gl", [None, "egl"], ids=["unset", "users_own"])
def test_the_run_command_loads_no_opengl_backend_and_leaves_mujoco_gl_as_it_was(user_gl):
    """`qc-mujoco run` renders nothing: MuJoCo is imported with MUJOCO_GL=disable (no glfw,
    0.1-0.3 s), unless the user set MUJOCO_GL, and the variable is as it was afterwards."""
    code = ("import os, sys\nimport qc_mujoco.cli.run\n"
            "print('mujoco' in sys.modules, 'glfw' in sys.modules, os.environ.get('MUJOCO_GL', '-'))")
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    if user_gl is not None:
        env["MUJOCO_GL"] = user_gl
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    loaded, glfw, after = out.stdout.split()
    assert loaded == "True" and after == (user_gl or "-")
    if user_gl is None:
        assert glfw == "False"


# What the command's own process has of OpenBLAS once a run has loaded NumPy and SciPy: the pools'
# threads as threadpoolctl counts them, and the variable, without and with the user's own setting.
BLAS_AFTER_RUN = """\
import json, os, sys
import qc_mujoco.cli as cli
def report():
    import threadpoolctl
    pools = sorted({p["num_threads"] for p in threadpoolctl.threadpool_info() if p["internal_api"] == "openblas"})
    print(json.dumps({"pools": pools, "variable": os.environ.get("OPENBLAS_NUM_THREADS")}))
cli.main = lambda: (__import__("numpy"), __import__("scipy.linalg"), report(), 0)[-1]
sys.exit(cli.entry())
"""


@pytest.mark.parametrize("user", [None, "2"], ids=["unset", "users_own"])  # 2: not the 1 set otherwise
def test_the_command_gives_openblas_one_thread_unless_the_user_set_it(user):
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if user is not None:
        env["OPENBLAS_NUM_THREADS"] = user
    out = subprocess.run([sys.executable, "-c", BLAS_AFTER_RUN], capture_output=True, text=True, check=True, env=env)
    assert json.loads(out.stdout) == {"pools": [1 if user is None else int(user)], "variable": user or "1"}
