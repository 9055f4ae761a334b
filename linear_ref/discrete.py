"""Exact discretisation of x' = A x + B u for held inputs, and a fast linear recurrence.
Leading dimensions of A, B, phi, gamma and x0 are batch dimensions; one BLAS thread each."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from linear_ref.blas import one_blas_thread
from linear_ref.errors import UnknownNameError

__all__ = ["HOLDS", "discretise", "forced_recurrence"]

HOLDS = ("foh", "zoh")
_DIRECT_STEPS = 16  # below this many steps the plain loop is as fast as blocking


@one_blas_thread
def discretise(a, b, dt: float, *, hold: str = "foh"):
    """(phi, gamma0, gamma1) of A (... x n x n), B (... x n x m) over a step dt [s] > 0:
    "foh" (u linear between samples): x[k+1] = phi x[k] + gamma0 u[k] + gamma1 (u[k+1] - u[k]);
    "zoh" (u held at u[k]): gamma1 None. One expm of [[A dt, B dt, 0], [0, 0, I], [0, 0, 0]],
    as scipy.signal.lsim builds it."""
    if hold not in HOLDS:
        raise UnknownNameError("hold", hold, HOLDS)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n, m = b.shape[-2:]
    batch = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    size = n + (2 * m if hold == "foh" else m)
    aug = np.zeros(batch + (size, size))
    aug[..., :n, :n], aug[..., :n, n:n + m] = a * dt, b * dt
    if hold == "foh":
        aug[..., n:n + m, n + m:] = np.eye(m)
    expm = scipy.linalg.expm(aug)
    return expm[..., :n, :n], expm[..., :n, n:n + m], (expm[..., :n, n + m:] if hold == "foh" else None)


@one_blas_thread
def forced_recurrence(phi, gamma, u, x0) -> np.ndarray:
    """x (... x (K+1) x n), a view of time-major storage: x[0] = x0 (... x n), x[k+1] = phi x[k]
    + gamma u[k]; phi (... x n x n), gamma (... x n x m), u (K x m) shared or (... x K x m).
    Blocks of L ~ sqrt(K) steps: all blocks' zero-state responses at once, their starts by the
    same recurrence with phi^L, then each filled in with phi^1 .. phi^L: ~2 sqrt(K) vectorised
    operations instead of K, equal to the plain loop to rounding (stable phi: bounded powers)."""
    phi, gamma = np.asarray(phi, dtype=float), np.asarray(gamma, dtype=float)
    u, x0 = np.asarray(u, dtype=float), np.asarray(x0, dtype=float)
    n, m = gamma.shape[-2:]
    nsteps = u.shape[-2]
    batch = np.broadcast_shapes(phi.shape[:-2], gamma.shape[:-2], u.shape[:-2], x0.shape[:-1])
    # Row-vector form x[k+1] = x[k] phi^T + u[k] gamma^T; contiguous, so matmul uses BLAS.
    phi_t = np.ascontiguousarray(np.broadcast_to(np.swapaxes(phi, -1, -2), batch + (n, n)))
    gamma_t = np.ascontiguousarray(np.broadcast_to(np.swapaxes(gamma, -1, -2), batch + (m, n)))
    if nsteps <= _DIRECT_STEPS:
        x = np.empty(batch + (nsteps + 1, n))
        x[..., 0, :] = x0
        for k in range(nsteps):
            x[..., k + 1, :] = (x[..., k, None, :] @ phi_t + u[..., k, None, :] @ gamma_t)[..., 0, :]
        return x
    block = math.isqrt(nsteps)
    nblocks = -(-nsteps // block)
    # Time-major storage: x_tm[k] is x[k]. steps[..., b, i, :] is x[b L + i + 1], a view
    # with the batch dimensions first, so that matmul sees (nblocks x n) matrices.
    x_tm = np.empty((nblocks * block + 1,) + batch + (n,))
    x_tm[0] = x0
    blocks = x_tm[1:].reshape((nblocks, block) + batch + (n,))
    steps = np.moveaxis(blocks, (0, 1), (-3, -2))
    if batch:  # the forcing of step i of every block when needed: no (K x batch x n) array
        u_blocks = np.zeros(u.shape[:-2] + (nblocks * block, m))
        u_blocks[..., :nsteps, :] = u
        u_blocks = u_blocks.reshape(u.shape[:-2] + (nblocks, block, m))
    else:  # all steps in one matrix product
        drive = np.zeros((nblocks * block, n))
        np.matmul(u, gamma_t, out=drive[:nsteps])
        drive = drive.reshape(nblocks, block, n)
    # Zero-state response of every block: after i + 1 steps of block b.
    for i in range(block):
        forcing = u_blocks[..., i, :] @ gamma_t if batch else drive[:, i]
        steps[..., i, :] = forcing if i == 0 else steps[..., i - 1, :] @ phi_t + forcing
    # Powers (phi^T)^j, j = 0 .. L, by doubling: powers[f .. 2f-1] = powers[1 .. f] phi^(f-1).
    powers = np.empty((block + 1,) + batch + (n, n))
    powers[0], powers[1] = np.eye(n), phi_t
    done = 2
    while done <= block:
        take = min(done - 1, block + 1 - done)
        np.matmul(powers[1:take + 1], powers[done - 1], out=powers[done:done + take])
        done += take
    # Block start states x[b L]: the same recurrence with phi^L, driven by each block's end.
    last = steps[..., block - 1, :]
    starts = forced_recurrence(np.swapaxes(powers[block], -1, -2), np.eye(n), last, x0)
    # Add the free response from each block's start: x[b L + i + 1] += starts[b] phi^(i+1).
    if batch:  # one product per step: keeps the temporaries small
        for i in range(block - 1):
            steps[..., i, :] += starts[..., :nblocks, :] @ powers[i + 1]
        last[...] = starts[..., 1:, :]
    else:  # all steps in one product with the powers side by side, (n x L n)
        side_by_side = powers[1:].transpose(1, 0, 2).reshape(n, block * n)
        blocks += (starts[:nblocks] @ side_by_side).reshape(nblocks, block, n)
    return np.moveaxis(x_tm[:nsteps + 1], 0, -2)
