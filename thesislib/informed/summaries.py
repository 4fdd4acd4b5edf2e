"""Measurements that chapter 3 summarises beside its figures: what exact GP inference costs per trial.

:func:`update_cost` times, on a finished search, the rank-one update of the uncertainty
model (one new trial appended to the Cholesky factor and to ``V = L^-1 K_*``, §3.3.2.1)
against the same update followed by a full refactorisation, and leaves the model as it
found it. Nothing in the library imports this module; the chapter notebook does.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["update_cost"]


def update_cost(search, x_new, repeats: int = 3) -> tuple[float, float]:
    """Seconds (best of ``repeats``) to add a trial at ``x_new`` to ``search.uncertainty``: by the
    rank-one update, and by the update followed by a full refactorisation (``recompute``).

    Each timed call starts from the model's state before it (trial count, posterior mean and
    variance are restored after every repeat), so the search is unchanged afterwards.

    Args:
        search: a :class:`thesislib.informed.Search` with some trials.
        x_new: ``(D,)`` a grid point not tried yet.

    Returns:
        ``(rank_one_seconds, full_seconds)``.
    """
    gp = search.uncertainty

    def best_of(fn) -> float:
        best = np.inf
        for _ in range(repeats):
            state = (gp.n, gp.mean.copy(), gp.var.copy())
            t = time.perf_counter()
            fn()
            best = min(best, time.perf_counter() - t)
            gp.n, gp.mean, gp.var = state
        return best

    t_rank_one = best_of(lambda: gp.add(x_new, (0.0,)))
    t_full = best_of(lambda: (gp.add(x_new, (0.0,)), gp.recompute()))
    return t_rank_one, t_full
