"""Engine benchmark: the project's runner (mujoco.rollout) against a plain Python mj_step
loop doing the same work, and the cost per step of the pothole against the road step.

Run: python benchmarks/bench_engine.py
Prints ratios measured side by side in this one run (best of several repeats), and exits
non-zero if a target is missed. Targets (issue 3): runner >= 1.5x the plain loop, measured
on a scenario matrix (one rollout call over all cores against the plain loops in turn; a
single RK4 run is physics-bound, its ratio is printed too); pothole step <= 3x the
road_step step. (Issue 4, when recording is available: writing the .rrd
adds <= 50% to the run's time, and a 10 s pothole run at 1 kHz gives a file <= 10 MB.)
(Issue 17: the error budget's integration share costs <= 10% of a default pothole run, and an
ISO road run at its default setting costs <= 3x the 5 m/s pothole's default per simulated second.)
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

import linear_ref
from qc_mujoco.sim import engine, model, twin
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios

REPEATS = 5
COLD = """
import tempfile, time
from qc_mujoco import recording
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
threads = runner.single_run_threads()  # as `qc-mujoco run` runs it
r = runner.run("ev", scenarios.make("pothole", duration=10.0), timestep=1e-3, threads=threads)
t0 = time.perf_counter(); r = runner.run("ev", r.scenario, timestep=1e-3, threads=threads); t1 = time.perf_counter()
with tempfile.TemporaryDirectory() as tmp:
    recording.save(r, tmp + "/cold.rrd")
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""
PANDAS = "import time, pyarrow; t = time.perf_counter(); import pandas; print(time.perf_counter() - t)"
DURATION = 10.0  # s of simulated time at 1 kHz: 10,000 steps


def best_of(fn, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def setup(name, **kwargs):
    sc = scenarios.make(name, duration=DURATION, **kwargs)
    r = runner.prepare("ev", sc, timestep=1e-3)
    return sc, r.built, r.inputs, r.x0


def plain_loop(built, inputs, x0, speed):
    """What a user would write without rollout: set the controls, mj_step, keep the state
    and the sensors, step by step."""
    m = built.model
    d = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = engine.initial_state(built, x0=x0, speed=speed)
    mujoco.mj_setState(m, d, state, spec)
    control, cspec = engine.controls(built, inputs, speed=speed)
    nstep = control.shape[0] - 1  # the last row only feeds the sensors at the final sample
    states = np.empty((nstep, state.size))
    sensors = np.empty((nstep, m.nsensordata))
    for k in range(nstep):
        mujoco.mj_setState(m, d, control[k], cspec)
        mujoco.mj_step(m, d)
        mujoco.mj_getState(m, d, states[k], spec)
        sensors[k] = d.sensordata
    return states, sensors


def budget_share() -> bool:
    """The error budget's integration share (its exact twin, the twin's check against MuJoCo's
    step, the twin's zero-order-hold reference) against the default pothole run it is part of."""
    sc = scenarios.make("pothole")  # the default run: EV, 0.5 m/s, RK4 at 0.25 ms
    prepared = runner.prepare("ev", sc)
    t_run = best_of(lambda: runner.run("ev", sc), repeats=3)
    t_check = best_of(lambda: (twin._matches_mujoco.cache_clear(), twin.exact_displacements(prepared)))
    t_map = best_of(lambda: twin.exact_displacements(prepared))  # the check cached, as for every later run
    t_zoh = best_of(lambda: linear_ref.simulate(prepared.built.params, prepared.inputs.t,
                                                road=twin.mid_step_road(prepared), hold="zoh"))
    t_rollout = best_of(lambda: engine.run_batch([twin.twin_run(prepared)], nthread=1), repeats=3)
    share = t_check + t_zoh  # a first run's: the check included
    print(f"error budget's integration share, default pothole run ({prepared.inputs.t.size - 1} steps): exact twin "
          f"{t_map * 1e3:.1f} ms (+{(t_check - t_map) * 1e3:.1f} ms check, once per model) + zoh reference "
          f"{t_zoh * 1e3:.1f} ms = {100 * share / t_run:.1f}% of the run: {t_run * 1e3:.0f} ms with it, "
          f"{(t_run - share) * 1e3:.0f} ms without (target <= 10%); the twin rollout it replaces "
          f"{t_rollout * 1e3:.0f} ms")
    return share <= 0.1 * t_run


def iso_road_cost(repeats: int = REPEATS) -> float:
    """MuJoCo seconds per simulated second of the default ISO road against the 5 m/s pothole at
    its default setting, through qc.run (no cache), alternately, best of ``repeats`` each; printed,
    and the ratio returned (also benchmarks/iso_road_grid.py's last line)."""
    import qc_mujoco as qc

    cases = {"iso_road": dict(scenario="iso_road"), "pothole 5 m/s": dict(scenario="pothole", speed=5.0)}
    best, setting = dict.fromkeys(cases, np.inf), {}
    for _ in range(repeats):
        for name, kw in cases.items():
            r = qc.run("ev", cache=False, advice=False, **kw)
            best[name] = min(best[name], r.engine.wall_time_s / r.scenario.duration)
            setting[name] = f"{r.integrator} {r.timestep * 1e6:.0f} us"
    for name in cases:
        print(f"  {name}: {setting[name]}, {best[name] * 1e3:.1f} ms of MuJoCo per simulated second")
    ratio = best["iso_road"] / best["pothole 5 m/s"]
    print(f"ISO road at its default against the 5 m/s pothole, per simulated second: {ratio:.2f}x (target <= 3x)")
    return ratio


def main() -> int:
    ok = budget_share()
    ok &= iso_road_cost() <= 3.0
    sc_p, built_p, in_p, x0_p = setup("pothole")
    sc_s, built_s, in_s, x0_s = setup("road_step")
    nstep = in_p.t.size - 1

    # Same answer first: the runner and the plain loop agree to round-off.
    res = engine.run(built_p, in_p, x0=x0_p, speed=sc_p.speed)
    states, _ = plain_loop(built_p, in_p, x0_p, sc_p.speed)
    qz = built_p.joint_qpos("body_z")
    diff = np.abs(res.channels["body_disp"][1:] - (states[:, 1 + qz] - built_p.qpos_eq[qz])).max()

    t_runner = best_of(lambda: engine.run(built_p, in_p, x0=x0_p, speed=sc_p.speed))
    t_loop = best_of(lambda: plain_loop(built_p, in_p, x0_p, sc_p.speed))
    speedup = t_loop / t_runner
    print(f"pothole, {DURATION:g} s at 1 kHz ({nstep} steps), EV:")
    print(f"  runner (engine.run, rollout): {t_runner * 1e3:8.1f} ms  = {nstep / t_runner:10.0f} steps/s")
    print(f"  plain Python mj_step loop:    {t_loop * 1e3:8.1f} ms  = {nstep / t_loop:10.0f} steps/s")
    print(f"  runner / loop speed ratio:    {speedup:8.2f}x   (single run; physics-bound, see below)   "
          f"max |diff| {diff:.1e} m")

    # A scenario matrix (what validate runs): 8 pothole runs, one rollout call, a thread per
    # core, against the same 8 plain loops one after another.
    batch = [setup("pothole", speed=v) for v in (0.5, 1, 2, 3, 5, 7, 10, 15)]
    runs = [engine.EngineRun(b, i, x, sc.speed) for sc, b, i, x in batch]
    steps = sum(i.t.size - 1 for _, _, i, _ in batch)
    t_batch = best_of(lambda: engine.run_batch(runs), repeats=3)
    t_loops = best_of(lambda: [plain_loop(r.built, r.inputs, r.x0, r.speed) for r in runs], repeats=3)
    print(f"matrix of 8 pothole runs ({steps} steps), run_batch on {os.cpu_count()} cores: "
          f"{steps / t_batch:.0f} steps/s, plain loops {steps / t_loops:.0f} steps/s, ratio {t_loops / t_batch:.2f}x "
          f"(target >= 1.5x)")
    ok &= t_loops / t_batch >= 1.5
    # Context: with a cheap integrator the loop's Python overhead dominates.
    _, built_e, in_e, x0_e = setup("pothole")
    built_e = model.build("ev", terrain=sc_p.profile, integrator="Euler")
    t_re = best_of(lambda: engine.run(built_e, in_p, x0=x0_p, speed=sc_p.speed))
    t_le = best_of(lambda: plain_loop(built_e, in_p, x0_p, sc_p.speed))
    print(f"  (for context, single pothole run with Euler: runner {nstep / t_re:.0f} steps/s, loop {nstep / t_le:.0f} "
          f"steps/s, ratio {t_le / t_re:.2f}x: the loop's Python overhead is ~{(t_le - t_re) / nstep * 1e6:.1f} us/step, "
          f"against RK4's {t_runner / nstep * 1e6:.1f} us/step of physics)")

    t_step = best_of(lambda: engine.run(built_s, in_s, x0=x0_s, speed=0.0))
    ratio = (t_runner / nstep) / (t_step / (in_s.t.size - 1))
    print(f"cost per step: pothole {t_runner / nstep * 1e6:.2f} us, road_step {t_step / (in_s.t.size - 1) * 1e6:.2f} us, "
          f"ratio {ratio:.2f}x   (target <= 3x)")
    ok &= ratio <= 3.0

    # The whole run (engine + reference + comparison) and the recording of it, the run with
    # the threads `qc-mujoco run` gives it (its kinematic twin on a second core), at 1 kHz:
    # the size budget is per 10,000 samples (the pothole's own default step is 0.25 ms).
    threads = runner.single_run_threads()
    t_run = best_of(lambda: runner.run("ev", sc_p, timestep=1e-3, threads=threads), repeats=3)
    result = runner.run("ev", sc_p, timestep=1e-3, threads=threads)
    try:
        from qc_mujoco import recording
    except ImportError:
        print("recording: qc_mujoco.recording not available, skipped")
    else:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "bench.rrd"
            t_rec = best_of(lambda: recording.save(result, path), repeats=3)
            size = path.stat().st_size
        share = t_rec / t_run
        print(f"recording: run {t_run * 1e3:.0f} ms, writing the .rrd {t_rec * 1e3:.0f} ms = {100 * share:.0f}% of the run "
              f"(target <= 50%); file {size / 1e6:.2f} MB (target <= 10 MB)")
        ok &= share <= 0.5 and size <= 10e6
        cold = subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True, check=True).stdout.split()
        run_s, save_s = map(float, cold)
        pandas_s = float(subprocess.run([sys.executable, "-c", PANDAS], capture_output=True, text=True,
                                        check=True).stdout)
        print(f"  in a fresh process (what one CLI call pays): run {run_s * 1e3:.0f} ms, first save {save_s * 1e3:.0f} ms, "
              f"of which {pandas_s * 1e3:.0f} ms is pyarrow importing pandas on its first conversion "
              f"(a once-per-process cost of Rerun's serialisation, not of the recording's size)")
    print("all targets met" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
