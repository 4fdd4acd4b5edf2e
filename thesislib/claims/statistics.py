"""The exact permutation tests behind the verdicts (thesis-free statistics, no rules here).

* :func:`permutation_p_unpaired`: two groups of per-seed numbers; the pooled ranks
  of the first group against every way of splitting them (enumerated up to
  200,000 splits, sampled with a fixed seed beyond).
* :func:`permutation_p_signed`: paired differences; every sign flip of the
  signed ranks (enumerated up to 17 pairs).

Both return the one-sided p-values of both directions and the smallest p the
sample sizes allow (``p_min``), which decides whether a test *can* reach a level.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.stats import rankdata

__all__ = ["permutation_p_unpaired", "permutation_p_signed", "inverse_binomial"]

_MAX_ENUMERATE = 200_000  # permutations enumerated exactly; more are sampled (fixed seed)
_SAMPLES = 20_000


def inverse_binomial(N: int, n: int) -> float:
    """``1 / C(N, n)``, the smallest p of an unpaired rank test with ``n`` of ``N`` units, as a float (0.0
    where it underflows: beyond about 515 units a side ``1 / C(N, n)`` cannot be divided in floats)."""
    total = math.comb(int(N), int(n))
    return 1.0 / total if total < 1e300 else 0.0


def permutation_p_unpaired(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """One-sided p-values (a larger, a smaller) of an exact permutation test on pooled ranks, and p_min."""
    pooled = np.concatenate([a, b])
    ranks = rankdata(pooled)
    n, N = a.size, pooled.size
    observed = ranks[:n].sum()
    total = math.comb(N, n)
    if total <= _MAX_ENUMERATE:
        sums = np.fromiter((ranks[list(c)].sum() for c in itertools.combinations(range(N), n)), float, total)
        ge, le, count = (sums >= observed - 1e-9).sum(), (sums <= observed + 1e-9).sum(), total
    else:
        rng = np.random.default_rng(0)
        sums = np.array([rng.permutation(ranks)[:n].sum() for _ in range(_SAMPLES)])
        ge, le, count = (sums >= observed - 1e-9).sum() + 1, (sums <= observed + 1e-9).sum() + 1, _SAMPLES + 1
    return ge / count, le / count, inverse_binomial(N, n)


def permutation_p_signed(d: np.ndarray) -> tuple[float, float, float]:
    """One-sided p-values (d > 0, d < 0) of an exact sign-flip test on signed ranks, and p_min."""
    n = d.size
    nonzero = d != 0
    ranks = np.zeros(n)
    if nonzero.any():
        ranks[nonzero] = rankdata(np.abs(d[nonzero]))
    signs = np.sign(d)
    observed = float((signs * ranks).sum())
    if n <= 17:
        flips = np.array(list(itertools.product((1.0, -1.0), repeat=n)))
        stats_ = flips @ ranks
        count = flips.shape[0]
        ge, le = (stats_ >= observed - 1e-9).sum(), (stats_ <= observed + 1e-9).sum()
    else:
        rng = np.random.default_rng(0)
        stats_ = rng.choice((1.0, -1.0), size=(_SAMPLES, n)) @ ranks
        ge, le, count = (stats_ >= observed - 1e-9).sum() + 1, (stats_ <= observed + 1e-9).sum() + 1, _SAMPLES + 1
    return ge / count, le / count, 0.5**n
