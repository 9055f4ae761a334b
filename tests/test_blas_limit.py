"""The reference limits BLAS to one thread while it runs, whatever the import order
(linear_ref.blas), and importing the package changes nothing in the environment.

Each import-order check runs in a fresh interpreter (the test process has imported numpy and
qc_mujoco long ago), with OPENBLAS_NUM_THREADS and OMP_NUM_THREADS removed from its
environment and numpy imported first, as in a notebook. There the BLAS pools are first set to
2 threads (threadpoolctl), so that the checks do not depend on how many cores the machine
has: a call that did not limit the threads would find 2 in force.
"""

from __future__ import annotations

import importlib
import json
import os
import pathlib
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest
import threadpoolctl

import linear_ref
from linear_ref import EV, blas

ROOT = pathlib.Path(linear_ref.__file__).resolve().parents[1]  # the code under test
HANG_GUARD_S = 120  # a fresh interpreter importing numpy, scipy and mujoco takes seconds
USER_THREADS = 2  # what the "user" sets before calling the reference


def _road(t: np.ndarray) -> np.ndarray:
    """A 5 cm drop at 0.5 s over one sample (the EV tyre lifts off) plus a 1 cm ripple [m]."""
    return np.where(t < 0.5, 0.0, -0.05) + 0.01 * np.sin(40.0 * t)


def _fresh_python(code: str) -> dict:
    """Run ``code`` (which prints one JSON line last) in a fresh interpreter; its result."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in [env.get("PYTHONPATH")] if p])
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env=env, timeout=HANG_GUARD_S)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_importing_the_package_leaves_the_environment_unchanged():
    result = _fresh_python("""
        import json, os
        import numpy
        before = dict(os.environ)
        import qc_mujoco
        qc_mujoco.run, qc_mujoco.make_scenario  # the lazily imported API as well
        import linear_ref, qc_mujoco.cli
        after = dict(os.environ)
        changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
        print(json.dumps({"changed": changed}))
    """)
    assert result["changed"] == []


SPY = """
    import json, os
    import numpy as np
    import threadpoolctl
    assert "OPENBLAS_NUM_THREADS" not in os.environ
    threadpoolctl.threadpool_limits(limits={threads}, user_api="blas")  # the user's setting

    def blas_threads():
        return sorted({{lib["num_threads"] for lib in threadpoolctl.threadpool_info()
                        if lib["user_api"] == "blas"}})

    {imports}
    import importlib
    import linear_ref
    from linear_ref import EV
    # The modules (linear_ref.simulate the name is the function).
    contact, simulate, switching = (importlib.import_module(f"linear_ref.{{name}}")
                                    for name in ("contact", "simulate", "switching"))
    seen = {{}}

    def spy(module, name):  # records the BLAS threads in force when module.name is called
        real = getattr(module, name)

        def wrapper(*args, **kwargs):
            if len(seen.setdefault(name, [])) < 3:  # threadpool_info costs ~1 ms
                seen[name].append(blas_threads())
            return real(*args, **kwargs)
        setattr(module, name, wrapper)

    spy(contact, "forced_recurrence")  # the blocked recurrences of each phase
    spy(switching, "first_event")  # the switch search inside a step
    spy(simulate, "discretise")  # the linear simulate's matrix exponential
    spy(simulate, "forced_recurrence")  # and its recurrence
    t = np.arange(8001) * 0.25e-3
    road = np.where(t < 0.5, 0.0, -0.05) + 0.01 * np.sin(40.0 * t)
    before = blas_threads()
    response = linear_ref.simulate_contact(EV, t, road=road)
    after_contact = blas_threads()
    linear_ref.simulate(EV, t, road=road)
    print(json.dumps({{"before": before, "after_contact": after_contact, "after": blas_threads(),
                      "seen": seen, "flights": len(response.flights)}}))
"""


@pytest.mark.parametrize("imports", ["", "import qc_mujoco, qc_mujoco.api"],
                         ids=["numpy-then-linear_ref", "numpy-then-qc_mujoco"])
def test_reference_calls_run_with_one_blas_thread_when_numpy_came_first(imports):
    result = _fresh_python(SPY.format(threads=USER_THREADS, imports=imports))
    assert result["before"] == [USER_THREADS]  # the user's setting took (else the check is void)
    assert result["flights"] >= 1  # the drop makes the tyre lift off: switches were searched
    assert set(result["seen"]) == {"forced_recurrence", "first_event", "discretise"}
    for name, calls in result["seen"].items():
        assert calls and all(threads == [1] for threads in calls), (name, calls)
    assert result["after_contact"] == result["after"] == [USER_THREADS]  # the user's setting is back


def _blas_threads() -> list[int]:
    return sorted({lib["num_threads"] for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"})


def test_results_do_not_depend_on_the_limit(monkeypatch):
    """The same products in the same order: bit-identical with 2 threads and the limit off."""
    t = np.arange(8001) * 0.25e-3  # 2 s at the pothole's 0.25 ms
    road = _road(t)
    limited = linear_ref.simulate_contact(EV, t, road=road), linear_ref.simulate(EV, t, road=road)
    monkeypatch.setattr(blas, "_enter", lambda: None)
    monkeypatch.setattr(blas, "_leave", lambda: None)
    with threadpoolctl.threadpool_limits(limits=USER_THREADS, user_api="blas"):
        assert _blas_threads() == [USER_THREADS]
        free = linear_ref.simulate_contact(EV, t, road=road), linear_ref.simulate(EV, t, road=road)
    assert limited[0].flights and limited[0].flights == free[0].flights
    for a, b in zip(limited, free):
        np.testing.assert_array_equal(a.states, b.states)
        np.testing.assert_array_equal(a.outputs, b.outputs)


def test_concurrent_calls_from_worker_threads_are_limited_and_leave_no_limit_behind(monkeypatch):
    """Calls from several worker threads overlap while the main thread holds the user's
    setting (threadpoolctl >= 3.8 then ignores changes from other threads unless control is
    released): each call runs with one thread, the last one out (not necessarily the first
    one in) restores the user's count, and so does an error inside a call."""
    contact = importlib.import_module("linear_ref.contact")  # the module, not the function
    real, seen = contact.forced_recurrence, []

    def spy(*args, **kwargs):  # the BLAS threads in force inside simulate_contact
        seen.append(_blas_threads())
        return real(*args, **kwargs)

    monkeypatch.setattr(contact, "forced_recurrence", spy)
    t = np.arange(4001) * 0.25e-3
    road = _road(t)
    flights = []  # one entry per finished call
    start = threading.Barrier(3)

    def work():
        start.wait()  # all three begin together, so that their calls overlap
        for _ in range(2):
            flights.append(len(linear_ref.simulate_contact(EV, t, road=road).flights))

    with threadpoolctl.threadpool_limits(limits=USER_THREADS, user_api="blas"):
        workers = [threading.Thread(target=work) for _ in range(3)]
        for w in workers:
            w.start()
        for w in workers:
            w.join(timeout=HANG_GUARD_S)
        assert not any(w.is_alive() for w in workers)
        assert flights == [1] * 6
        assert seen and all(threads == [1] for threads in seen), seen
        assert _blas_threads() == [USER_THREADS]
        with pytest.raises(linear_ref.ParameterError, match="t must"):
            linear_ref.simulate_contact(EV, [0.0])  # fails inside the limited call
        assert _blas_threads() == [USER_THREADS]  # the limit ended with the failed call
