"""Statistics over seeds for chapter 5: curves against evaluations, final values, the thesis' Mann-Whitney U."""

from __future__ import annotations

import numpy as np
from scipy.stats import mannwhitneyu

__all__ = ["curve", "quartiles", "mann_whitney"]


def curve(logs: list[list[dict]], key: str = "coverage", grid=None) -> tuple[np.ndarray, np.ndarray]:
    """Align several runs' logs on a common evaluation grid: ``(evaluations (T,), values (runs, T))``.

    Each run's value at an evaluation count is its last logged value at or before it.
    """
    if grid is None:
        grid = np.array(sorted({e["evaluations"] for log in logs for e in log}))
    values = np.full((len(logs), len(grid)), np.nan)
    for r, log in enumerate(logs):
        ev = np.array([e["evaluations"] for e in log])
        val = np.array([e[key] for e in log], dtype=np.float64)
        idx = np.searchsorted(ev, grid, side="right") - 1
        ok = idx >= 0
        values[r, ok] = val[idx[ok]]
    return np.asarray(grid), values


def quartiles(values: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median and 25th / 75th percentiles over runs."""
    return (np.nanmedian(values, axis=axis), np.nanpercentile(values, 25, axis=axis),
            np.nanpercentile(values, 75, axis=axis))


def mann_whitney(a, b) -> float:
    """Two-sided Mann-Whitney U p-value of samples ``a`` vs ``b``, by the normal approximation with a
    continuity correction: the test §5.4.4 reports, as the thesis ran it (the book's verdicts use exact
    one-sided tests, :mod:`thesislib.claims.statistics`). NaN with fewer than 2 numbers on a side."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.size < 2 or b.size < 2:
        return float("nan")
    return float(mannwhitneyu(a, b, alternative="two-sided", method="asymptotic").pvalue)
