"""Speed and agreement of linear_ref.simulate against scipy.signal.lsim.

Run from the repository root:  python benchmarks/bench_linear.py

10 s at 1 kHz (10,001 samples) of the ICE car over a random road with a smoothed 100 mm
pothole, first-order hold on both sides. "single": one simulation, all 13 outputs. "batch":
1000 random perturbations of the ICE parameters in one simulate_batch call, returning the
states and the three outputs a ride study sweeps (seat acceleration, suspension travel,
dynamic tyre force; all 13 would add 1 GB of output per call); lsim gets the same three
output rows, has no batch form, and is timed on a subset, its time per simulation
extrapolated. Each time is the best of a few repeats (time.perf_counter). Exits 1 if a
target is missed.

BLAS threads: every matrix here is tiny (6 x 6 to 10,001 x 13), and waking OpenBLAS's threads
for each product made both sides 3-4x slower on a 2-core machine. Ours limits itself to one
thread (linear_ref.blas, whatever the import order); lsim is given the same limit here with
threadpoolctl, so that both sides run alike. No environment variable is involved.
"""

from __future__ import annotations

import pathlib
import sys
import time

import numpy as np
import scipy.signal
import threadpoolctl

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run without installing

from linear_ref import ICE, simulate, simulate_batch, state_space  # noqa: E402

DURATION, DT = 10.0, 1e-3  # [s] 10 s at 1 kHz
NBATCH = 1000  # parameter sets in the batch
NLSIM_SUBSET = 10  # batch members also run through lsim (about 50 ms each)
REPEATS = 3  # best of
SPEEDUP_TARGET = 10.0  # ours at least 10x faster per simulation
AGREEMENT_TARGET = 1e-9  # max |ours - lsim| / max |lsim|, per output
SPREAD = 0.3  # batch parameters: each Table 2 value times a uniform factor in [0.7, 1.3]
BATCH_OUTPUTS = ("seat_acc", "susp_defl", "tyre_force")  # comfort, rattle space, road holding
PERTURBED = ("m_seat", "m_body", "m_wheel", "k_seat", "k_susp", "k_tyre", "c_seat", "c_susp")


def make_road(t: np.ndarray) -> np.ndarray:
    """Road displacement (N,) [m]: smoothed random roughness plus a smoothed 100 mm pothole."""
    rng = np.random.default_rng(2017)  # fixed seed: the same road every run
    rough = np.convolve(rng.normal(0.0, 0.004, t.size), np.ones(25) / 25, mode="same")  # [m] ~25 ms features
    pothole = -0.1 * np.exp(-(((t - 2.0) / 0.05) ** 8))  # [m] 100 mm deep, ~0.1 s long, smooth edges
    return rough + pothole


def blas_threads() -> list[int]:
    """The thread counts of the loaded BLAS libraries (numpy's and scipy's OpenBLAS)."""
    return sorted({lib["num_threads"] for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"})


def best_time(fn, repeats: int = REPEATS):
    best, result = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def lsim_outputs(params, t: np.ndarray, road: np.ndarray, outputs=None) -> np.ndarray:
    """Outputs (N x p; default all 13) from scipy.signal.lsim with first-order hold (interp=True)."""
    # With c_tyre = 0 the road_vel input has zero columns in B and D, so lsim's linear
    # interpolation of it is the same as our piecewise-constant slope: the same input.
    assert params.c_tyre == 0.0
    ss = state_space(params)
    names = ss.output_names if outputs is None else outputs
    rows = [ss.index(name, kind="output") for name in names]
    u = np.zeros((t.size, len(ss.input_names)))
    u[:, ss.index("road_disp", kind="input")] = road
    with threadpoolctl.threadpool_limits(limits=1, user_api="blas"):  # as ours (see the docstring)
        _, y, _ = scipy.signal.lsim((ss.A, ss.B, ss.C[rows], ss.D[rows]), u, t, interp=True)
    return y


def max_rel_diff(ours: np.ndarray, ref: np.ndarray) -> float:
    """max over outputs of max |ours - ref| / max |ref| (relative to each output's peak)."""
    return float(np.max(np.abs(ours - ref).max(axis=0) / np.abs(ref).max(axis=0)))


def perturbed_params(n: int):
    rng = np.random.default_rng(1)  # fixed seed
    return [ICE.replace(**{name: getattr(ICE, name) * rng.uniform(1 - SPREAD, 1 + SPREAD)
                           for name in PERTURBED})
            for _ in range(n)]


def report(label: str, ours_s: float, lsim_s: float, diff: float, extra: str = "") -> bool:
    speedup = lsim_s / ours_s
    ok = speedup >= SPEEDUP_TARGET and diff <= AGREEMENT_TARGET
    print(f"{label}: ours {ours_s * 1e3:.3g} ms, lsim {lsim_s * 1e3:.3g} ms{extra}, speed-up {speedup:.1f}x, "
          f"max rel diff {diff:.1e} (target >= {SPEEDUP_TARGET:g}x, <= {AGREEMENT_TARGET:g})"
          f"{'' if ok else '  MISSED'}")
    return ok


def main() -> int:
    t = np.arange(round(DURATION / DT) + 1) * DT
    road = make_road(t)
    print(f"{DURATION:g} s at {1 / DT:g} Hz ({t.size} samples), first-order hold; best of {REPEATS}; "
          f"BLAS threads outside the timed calls {blas_threads()}, one inside")

    ours_s, single = best_time(lambda: simulate(ICE, t, road=road))
    lsim_s, ref = best_time(lambda: lsim_outputs(ICE, t, road))
    ok = report("single (13 outputs)", ours_s, lsim_s, max_rel_diff(single.outputs, ref))

    params = perturbed_params(NBATCH)
    batch_s, batch = best_time(lambda: simulate_batch(params, t, road=road, outputs=BATCH_OUTPUTS))
    subset = range(0, NBATCH, NBATCH // NLSIM_SUBSET)
    lsim_total, diffs = 0.0, []
    for i in subset:
        seconds, ref = best_time(lambda: lsim_outputs(params[i], t, road, BATCH_OUTPUTS))
        lsim_total += seconds
        diffs.append(max_rel_diff(batch.outputs[i], ref))
    label = f"batch ({NBATCH} sets, states + {len(BATCH_OUTPUTS)} outputs, per simulation)"
    note = f" (lsim timed on {len(subset)} sets and extrapolated; ours {batch_s:.2f} s for all {NBATCH})"
    ok &= report(label, batch_s / NBATCH, lsim_total / len(subset), max(diffs), note)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
