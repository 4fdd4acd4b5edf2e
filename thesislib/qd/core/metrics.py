"""Collection diagnostics (thesis §4.4, Figs. 4.2-4.4) and the QD metrics of eqs. 5.8-5.9."""

from __future__ import annotations

import numpy as np

from .archive import GridArchive

__all__ = ["coverage_percent", "neighbour_distance_map", "parameter_correlation", "correlation_spread",
           "average_fitness", "qd_score"]


def coverage_percent(archive: GridArchive) -> float:
    """The share of the grid's cells that hold an elite, in percent (:attr:`GridArchive.coverage` is
    the same share as a fraction)."""
    return 100.0 * archive.coverage


def neighbour_distance_map(archive: GridArchive) -> np.ndarray:
    """``(n_cells,)`` mean L2 distance of each elite to the elites of its neighbouring cells
    (the 24 of two rings on a 2-D grid); NaN for empty cells and elites without neighbours (Fig. 4.3)."""
    out = np.full(archive.descriptor.n_cells, np.nan)
    for row, cell in enumerate(archive.cells):
        out[cell] = archive.mean_neighbour_distance(archive.params[row], int(cell))
    return out


def parameter_correlation(archive: GridArchive, elites: int | None = None, seed: int = 0) -> np.ndarray:
    """``(P, P)`` Pearson correlation between parameters over the collection's elites (Fig. 4.4).
    Parameters that are constant over the collection get NaN rows.

    ``elites``: use that many elites, drawn without replacement by a generator seeded with ``seed``
    (all if ``None`` or more than the collection holds), so collections of different sizes are
    compared at the same sample size: the spread of sample correlations shrinks like
    ``1 / sqrt(elites)`` even between independent parameters."""
    X = archive.params
    if elites is not None and int(elites) < X.shape[0]:
        if int(elites) < 2:
            raise ValueError(f"elites must be at least 2; got {elites!r}")
        X = X[np.sort(np.random.default_rng(seed).choice(X.shape[0], int(elites), replace=False))]
    if X.shape[0] < 2:
        raise ValueError("the correlation needs at least two elites")
    X = X - X.mean(axis=0)
    std = X.std(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        Z = X / std
        return (Z.T @ Z) / X.shape[0]


def correlation_spread(corr: np.ndarray) -> float:
    """Standard deviation of the off-diagonal correlation entries (the thesis' sigma in Fig. 4.4)."""
    mask = ~np.eye(corr.shape[0], dtype=bool)
    vals = corr[mask]
    return float(np.nanstd(vals))


def average_fitness(archive: GridArchive) -> float:
    """Mean fitness of the filled cells (eq. 5.8)."""
    return float(archive.fitness.mean()) if archive.size else float("nan")


def qd_score(archive: GridArchive, r_min: float) -> float:
    """QD score (eq. 5.9): ``sum_i R_i - R_min |C|``, the total fitness shifted by ``r_min`` (the
    lowest fitness possible or observed in the environment) so every elite adds a non-negative amount."""
    f = archive.fitness
    return float(f.sum() - r_min * f.size)
