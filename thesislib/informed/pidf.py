"""The penalisation improper density function, PIDF (thesis eq. 3.1).

The PIDF starts uniform and is shaped by every trial: an *inverted* Gaussian
centred on each failed trial lowers it there, a positive Gaussian on each
successful trial raises it. Its values are clipped to ``[0, 1]``, so it reads
as "how likely is a trial here to succeed". Each Gaussian is unnormalised
(peak 1) with diagonal covariance ``cov * Sigma_k``:

* failed trial: ``Sigma_k = diag(c_k)`` from per-parameter counters. For every
  parameter the counter of each grid value goes up by one with each failure
  at that value and down by one with each success (Algorithm 1). With
  ``f_j`` the count of parameter ``j``'s most repeated value, the thesis wants
  *narrower* Gaussians along parameters that keep repeating, so the search is
  pushed to change them: ``c_j = 1 + (f_max - f_j) / f_max`` (in [1, 2]).
  The authors' code does the opposite, ``c_j = 1 + (f_j - f_min) / f_max``;
  ``convention="code"`` selects it.
* successful trial: ``Sigma_k = I``.

The thesis' text reads ``cov`` the other way round ("making the covariance
smaller (wider Gaussian)..."), i.e. as a precision: ``cov_role="precision"``
uses ``Sigma_k / cov`` instead of ``cov * Sigma_k``.

Each Gaussian is computed with the counters at the time of its trial and
accumulated, as Algorithm 1 does.
"""

from __future__ import annotations

import numpy as np

from .grid import ParameterGrid

__all__ = ["Penalisation"]


class Penalisation:
    """PIDF over a :class:`ParameterGrid`.

    Args:
        grid: the parameter grid.
        cov: covariance coefficient (the thesis' ``cov``; rad^2 here).
        convention: ``"thesis"`` or ``"code"``, the counter -> width rule above.
        prior: the uniform prior's value (1: an improper density whose values lie in [0, 1]).
        cov_role: ``"scale"`` (eq. 3.1 and the code: ``cov * Sigma_k``) or ``"precision"``
            (the thesis' wording: ``Sigma_k / cov``).
    """

    CONVENTIONS = ("thesis", "code")
    COV_ROLES = ("scale", "precision")

    def __init__(self, grid: ParameterGrid, cov: float = 5.0, convention: str = "thesis", prior: float = 1.0,
                 cov_role: str = "scale"):
        if not np.isfinite(cov) or cov <= 0:
            raise ValueError(f"cov must be a positive number; got {cov!r}")
        if convention not in self.CONVENTIONS:
            raise ValueError(f"convention must be one of {', '.join(self.CONVENTIONS)}; got {convention!r}")
        if cov_role not in self.COV_ROLES:
            raise ValueError(f"cov_role must be one of {', '.join(self.COV_ROLES)}; got {cov_role!r}")
        self.grid = grid
        self.cov = float(cov)
        self.cov_role = cov_role
        self.convention = convention
        self.prior = float(prior)
        self.raw = np.full(grid.size, self.prior)
        self.counters = [np.zeros(r, dtype=np.int64) for r in grid.shape]

    @property
    def density(self) -> np.ndarray:
        """``(m,)`` the PIDF, clipped to [0, 1]."""
        return np.clip(self.raw, 0.0, 1.0)

    def widths(self) -> np.ndarray:
        """``(D,)`` the current failure-Gaussian scale factors ``c_j``."""
        f = np.array([c.max() for c in self.counters], dtype=np.float64)
        f_max = f.max()
        if f_max <= 0:
            return np.ones_like(f)
        if self.convention == "thesis":
            return 1.0 + (f_max - f) / f_max
        return 1.0 + (f - f.min()) / f_max

    def gaussian(self, index: int, variances) -> np.ndarray:
        """``(m,)`` unnormalised Gaussian (peak 1) at grid point ``index`` with diagonal ``variances`` (D,)."""
        delta = self.grid.points - self.grid.points[index]
        return np.exp(-0.5 * np.sum(delta * delta / np.asarray(variances)[None, :], axis=1))

    def update(self, index: int, failed: bool) -> np.ndarray:
        """Add the Gaussian of the trial at grid point ``index`` (eq. 3.1); returns it, shape (m,)."""
        coords = self.grid.coords[index]
        step = 1 if failed else -1
        for j, c in enumerate(coords):
            self.counters[j][c] = max(self.counters[j][c] + step, 0)
        factor = self.cov if self.cov_role == "scale" else 1.0 / self.cov
        if failed:
            g = self.gaussian(index, factor * self.widths())
            self.raw -= g
        else:
            g = self.gaussian(index, np.full(self.grid.dim, factor))
            self.raw += g
        return g
