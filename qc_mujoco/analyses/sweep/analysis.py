"""Numbers from a sweep's table (no I/O, no pictures): columns as arrays, Pareto fronts,
medians per axis value and per pair of axis values."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

__all__ = ["column", "pareto_front", "Grouped", "group_by", "group_by_two", "is_numeric", "MAX_LEVELS"]

MAX_LEVELS = 12  # an axis with more distinct values than this is binned (random axes)
BINS = 8


def column(table: pa.Table, name: str) -> np.ndarray:
    """Column ``name`` as a numpy array (float for numbers and bools, None -> nan; object otherwise)."""
    values = table.column(name).to_pylist()
    if all(v is None or isinstance(v, (int, float, bool)) for v in values):
        return np.array([np.nan if v is None else float(v) for v in values])
    return np.array(["" if v is None else str(v) for v in values], dtype=object)


def is_numeric(values: np.ndarray) -> bool:
    return values.dtype != object


def pareto_front(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Indices of the points not dominated when minimising both x and y (nan rows never
    count), sorted by x. A point is dominated if another is no worse in both and better in one."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    order = ok[np.lexsort((y[ok], x[ok]))]
    front, best = [], np.inf
    for i in order:
        if y[i] < best:
            front.append(i)
            best = y[i]
    return np.array(front, dtype=int)


@dataclass(frozen=True)
class Grouped:
    """A metric summarised per level of an axis.

    Attributes:
      labels: (L,) level labels (the value, or the bin's range for a binned axis).
      centres: (L,) numeric position of each level (nan for text axes).
      median, lo, hi, count: (L,) median, min, max and number of finite values per level.
      level_of: (N,) level index of each row (-1: no level).
    """

    labels: tuple
    centres: np.ndarray
    median: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    count: np.ndarray
    level_of: np.ndarray


def _levels(values: np.ndarray):
    """(labels, centres, level index per row) of an axis column."""
    if not is_numeric(values):
        labels = tuple(dict.fromkeys(values.tolist()))
        return labels, np.full(len(labels), np.nan), np.array([labels.index(v) for v in values])
    finite = values[np.isfinite(values)]
    uniq = np.unique(finite)
    if uniq.size <= MAX_LEVELS:
        idx = np.array([int(np.searchsorted(uniq, v)) if np.isfinite(v) else -1 for v in values])
        return tuple(f"{u:g}" for u in uniq), uniq.astype(float), idx
    edges = np.linspace(uniq[0], uniq[-1], BINS + 1)
    idx = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
    idx[~np.isfinite(values)] = -1
    labels = tuple(f"{a:.3g}-{b:.3g}" for a, b in zip(edges[:-1], edges[1:]))
    return labels, (edges[:-1] + edges[1:]) / 2, idx


def group_by(axis: np.ndarray, metric: np.ndarray) -> Grouped:
    """``metric`` (N,) summarised per level of ``axis`` (N,)."""
    labels, centres, idx = _levels(axis)
    stats = np.full((4, len(labels)), np.nan)
    for k in range(len(labels)):
        m = metric[(idx == k) & np.isfinite(metric)]
        stats[3, k] = m.size
        if m.size:
            stats[:3, k] = np.median(m), m.min(), m.max()
    return Grouped(labels, centres, stats[0], stats[1], stats[2], stats[3].astype(int), idx)


def group_by_two(a: np.ndarray, b: np.ndarray, metric: np.ndarray):
    """(labels_a, labels_b, median (La x Lb)) of ``metric`` per pair of levels."""
    la, _, ia = _levels(a)
    lb, _, ib = _levels(b)
    grid = np.full((len(la), len(lb)), np.nan)
    for i in range(len(la)):
        for j in range(len(lb)):
            m = metric[(ia == i) & (ib == j) & np.isfinite(metric)]
            if m.size:
                grid[i, j] = np.median(m)
    return la, lb, grid
