"""A few elites chosen across an archive, for pictures of what a search found.

A picture of "the best policy" shows one corner of a collection whose point is its spread. So the
elites shown are picked by farthest-point sampling over the grid: the fittest elite first, then
repeatedly the elite whose cell lies farthest (Euclidean, in cells per dimension divided by the
dimension's bins, so that every dimension spans [0, 1]) from every elite picked so far. No random
draw: the same archive gives the same elites on every machine.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SHOWCASE", "spread_elites", "showcase"]

#: how many elites a run summary keeps for pictures (:func:`thesislib.qd.io.runs.summarise`)
SHOWCASE = 6


def spread_elites(coords, fitness, k: int) -> np.ndarray:
    """Rows of ``k`` elites spread across the grid, the fittest first.

    Args:
        coords: ``(n, d)`` the elites' cells per dimension, each divided by its number of bins.
        fitness: ``(n,)`` the elites' fitness (the first pick is its argmax, the lowest row on ties).
        k: how many to pick (fewer if the archive holds fewer).

    Returns:
        ``(min(k, n),)`` row indices into ``coords``, in the order picked.
    """
    coords = np.asarray(coords, dtype=np.float64)
    fitness = np.asarray(fitness, dtype=np.float64)
    if coords.ndim != 2 or fitness.shape != (coords.shape[0],):
        raise ValueError(f"coords must be (n, d) and fitness (n,); got {coords.shape} and {fitness.shape}")
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise ValueError(f"k must be a non-negative integer; got {k!r}")
    n = coords.shape[0]
    if n == 0 or k == 0:
        return np.zeros(0, dtype=np.int64)
    finite = np.where(np.isfinite(fitness), fitness, -np.inf)
    picked = [int(np.argmax(finite))]
    nearest = np.linalg.norm(coords - coords[picked[0]], axis=1)
    for _ in range(min(k, n) - 1):
        nxt = int(np.argmax(nearest))
        if nearest[nxt] <= 0:  # every other elite shares a picked cell (cannot happen in a grid archive)
            break
        picked.append(nxt)
        nearest = np.minimum(nearest, np.linalg.norm(coords - coords[nxt], axis=1))
    return np.asarray(picked, dtype=np.int64)


def showcase(archive, k: int = SHOWCASE) -> dict:
    """``k`` elites of a :class:`~thesislib.qd.core.archive.GridArchive` spread across it
    (:func:`spread_elites`): ``{"params": (k, P), "cells": (k,), "values": (k, D), "fitness": (k,)}``,
    copies, the fittest first."""
    shape = np.asarray(archive.descriptor.shape, dtype=np.float64)
    coords = np.stack(np.unravel_index(archive.cells, archive.descriptor.shape), axis=1) / shape
    rows = spread_elites(coords.reshape(-1, len(shape)), archive.fitness, k)
    return {"params": archive.params[rows].copy(), "cells": archive.cells[rows].copy(),
            "values": archive.values[rows].copy(), "fitness": archive.fitness[rows].copy()}
