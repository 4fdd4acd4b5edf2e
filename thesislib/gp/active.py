"""Choosing the next point where the GP is most uncertain (max-variance design).

This is the core of the uncertainty term of Informed Search (thesis §3.3.3,
the UIDF): the posterior variance of eq. 2.17 depends only on *where* trials
were made, not on their outcomes, so the selection can be simulated without
running any trial. Chapter 3 multiplies it with a penalisation density.
"""

from __future__ import annotations

import numpy as np

from .kernels import Kernel, as_points
from .posterior import ExactGP

__all__ = ["max_variance_design", "random_design", "mean_posterior_std"]


def _check(candidates, n_points: int, start) -> tuple[np.ndarray, list[int]]:
    C = as_points(candidates, "candidates")
    if C.shape[0] == 0:
        raise ValueError("candidates is empty: the grid needs at least one point")
    n_points = int(n_points)
    if n_points < 0 or n_points > C.shape[0]:
        raise ValueError(f"n_points must be in [0, {C.shape[0]}] (the number of candidates); got {n_points}")
    chosen = [int(i) for i in start]
    if any(i < 0 or i >= C.shape[0] for i in chosen) or len(set(chosen)) != len(chosen):
        raise ValueError(f"start must hold distinct indices in [0, {C.shape[0]}); got {list(start)}")
    return C, chosen


def max_variance_design(
    kernel: Kernel, candidates, n_points: int, rng: np.random.Generator, noise: float = 1e-6, start=()
) -> np.ndarray:
    """Indices of ``n_points`` candidates chosen one by one at the largest posterior variance.

    Args:
        candidates: ``(m, D)`` grid of possible points.
        n_points: how many indices to return (``start`` included).
        rng: breaks ties uniformly at random (the prior variance is flat).
        start: indices already chosen.

    Returns:
        ``(n_points,)`` distinct indices into ``candidates``, in selection order.
    """
    C, chosen = _check(candidates, n_points, start)
    gp = ExactGP(kernel, noise=noise)
    while len(chosen) < n_points:
        var = gp.fit(C[chosen], np.zeros(len(chosen))).predict(C).var
        var[chosen] = -np.inf  # never revisit
        best = np.flatnonzero(var >= var.max() - 1e-12 * max(var.max(), 1e-300))
        chosen.append(int(rng.choice(best)))
    return np.asarray(chosen[:n_points], dtype=np.int64)


def random_design(candidates, n_points: int, rng: np.random.Generator, start=()) -> np.ndarray:
    """``n_points`` distinct candidate indices drawn uniformly (``start`` first)."""
    C, chosen = _check(candidates, n_points, start)
    rest = np.setdiff1d(np.arange(C.shape[0]), chosen)
    extra = rng.permutation(rest)[: max(n_points - len(chosen), 0)]
    return np.concatenate([np.asarray(chosen, dtype=np.int64), extra.astype(np.int64)])[:n_points]


def mean_posterior_std(kernel: Kernel, candidates, order: np.ndarray, noise: float = 1e-6) -> np.ndarray:
    """Mean posterior std over ``candidates`` after each prefix of ``order``; shape ``(len(order) + 1,)``.

    Entry ``t`` is the average uncertainty after the first ``t`` points (entry 0 is the prior).
    """
    C = as_points(candidates, "candidates")
    gp = ExactGP(kernel, noise=noise)
    out = [float(np.mean(np.sqrt(kernel.diag(C))))]
    for t in range(1, len(order) + 1):
        idx = np.asarray(order[:t])
        out.append(float(np.mean(gp.fit(C[idx], np.zeros(t)).predict(C).std)))
    return np.asarray(out)
