"""Numbers from a sweep's table: columns as arrays, Pareto fronts, medians per axis value (or pair)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

__all__ = ["column", "pareto_front", "Grouped", "group_by", "group_by_two", "MAX_LEVELS", "BINS"]

MAX_LEVELS = 12  # an axis with more distinct values than this is binned (random axes)
BINS = 8


def column(table: pa.Table, name: str) -> np.ndarray:
    """Column ``name`` as a numpy array (float for numbers and bools, None -> nan; object otherwise)."""
    values = table.column(name).to_pylist()
    if all(v is None or isinstance(v, (int, float, bool)) for v in values):
        return np.array([np.nan if v is None else float(v) for v in values])
    return np.array(["" if v is None else str(v) for v in values], dtype=object)


def pareto_front(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Indices, sorted by x, of the points no other dominates (both minimised; nan rows never count)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    order = ok[np.lexsort((y[ok], x[ok]))]
    ys = y[order]
    # strictly below every earlier point's y (ties in x come sorted by y)
    return order[ys < np.concatenate(([np.inf], np.minimum.accumulate(ys)[:-1]))].astype(int)


@dataclass(frozen=True)
class Grouped:
    """A metric per level of an axis: (L,) labels (value or bin range), centres (nan for text),
    median, lo, hi, count of the finite values; (N,) level_of each row (-1: none)."""

    labels: tuple
    centres: np.ndarray
    median: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    count: np.ndarray
    level_of: np.ndarray


def _levels(values: np.ndarray):
    """(labels, centres, level index per row) of an axis column."""
    if values.dtype == object:  # text
        labels = tuple(dict.fromkeys(values.tolist()))
        return labels, np.full(len(labels), np.nan), np.array([labels.index(v) for v in values])
    uniq = np.unique(values[np.isfinite(values)])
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
    per = [metric[(idx == k) & np.isfinite(metric)] for k in range(len(labels))]
    stats = np.array([(np.median(m), m.min(), m.max()) if m.size else (np.nan,) * 3
                      for m in per]).reshape(-1, 3).T
    return Grouped(labels, centres, *stats, np.array([m.size for m in per], dtype=int), idx)


def group_by_two(a: np.ndarray, b: np.ndarray, metric: np.ndarray):
    """(labels_a, labels_b, median (La x Lb)) of ``metric`` per pair of levels."""
    (la, _, ia), (lb, _, ib) = _levels(a), _levels(b)
    ok = np.isfinite(metric)
    grid = np.array([[np.median(m) if (m := metric[(ia == i) & (ib == j) & ok]).size else np.nan
                      for j in range(len(lb))] for i in range(len(la))]).reshape(len(la), len(lb))
    return la, lb, grid
