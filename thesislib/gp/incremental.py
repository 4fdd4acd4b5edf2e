"""An exact GP posterior over a fixed set of test points, updated one observation at a time.

Informed Search needs, after every trial, the posterior mean and variance over
the *whole* parameter grid (22,500 points for the 2-link striker). Refitting
from scratch costs O(n^3 + n^2 m) per trial; appending one row to the
Cholesky factor costs O(n^2 + n m). With ``L L^T = K + sigma_eps^2 I`` over
the ``n`` training points, ``V = L^-1 K_s`` (n, m) and ``beta = L^-1 Y`` (n, k),
the posterior (eq. 2.17) is ``mean = V^T beta`` and ``var = diag(K_ss) - sum(V**2, 0)``.
A new point ``x`` with targets ``y`` adds one row to each::

    l    = L^-1 k(X, x)                      (n,)     new off-diagonal row of L
    d    = sqrt(k(x, x) + sigma_eps^2 - l.l)          new diagonal entry of L
    v    = (k(x, X_s) - l^T V) / d           (m,)     new row of V
    b    = (y - l^T beta) / d                (k,)     new row of beta
    var  -= v**2 ;  mean += v b^T

so the variance only ever decreases and the mean moves by a rank-one term.
:meth:`IncrementalGP.recompute` rebuilds everything from scratch, for checking.

If round-off makes ``d^2`` non-positive (an input repeated with no noise), the
new diagonal is floored at ``jitter_floor`` and the event is counted in
:attr:`IncrementalGP.cholesky_retries` rather than raised.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from .kernels import Kernel, as_points
from .posterior import robust_cholesky

__all__ = ["IncrementalGP"]


class IncrementalGP:
    """Exact GP posterior at fixed test points ``Xs`` (m, D), with rank-one updates.

    Args:
        kernel: the covariance function.
        test_points: ``(m, D)`` points where the posterior is maintained (e.g. the whole grid).
        n_outputs: number of target columns ``k`` sharing the same inputs (0 for a
            variance-only model such as the UIDF, 2 for the angle and distance models).
        noise: observation noise variance ``sigma_eps^2``.
        jitter_floor: smallest allowed new diagonal entry of the Cholesky factor (squared).

    Attributes:
        mean: ``(m, k)`` posterior mean at the test points.
        var: ``(m,)`` posterior variance of the latent function at the test points.
    """

    def __init__(self, kernel: Kernel, test_points, n_outputs: int = 1, noise: float = 1e-8,
                 jitter_floor: float = 1e-10):
        if not isinstance(kernel, Kernel):
            raise TypeError(f"kernel must be a thesislib.gp Kernel; got {type(kernel).__name__}")
        self.kernel = kernel
        self.Xs = as_points(test_points, "test_points")
        if self.Xs.shape[0] == 0:
            raise ValueError("test_points is empty: the grid needs at least one point")
        if int(n_outputs) < 0:
            raise ValueError(f"n_outputs must be >= 0; got {n_outputs}")
        noise = float(noise)
        if not np.isfinite(noise) or noise < 0:
            raise ValueError(f"noise must be a non-negative variance; got {noise!r}")
        self.k = int(n_outputs)
        self.noise = noise
        self.jitter_floor = float(jitter_floor)
        self.cholesky_retries = 0
        self._prior_var = kernel.diag(self.Xs)
        self._alloc(16)
        self.reset()

    # -- state -------------------------------------------------------------
    def _alloc(self, capacity: int) -> None:
        m, D = self.Xs.shape
        self._cap = capacity
        self._X = np.zeros((capacity, D))
        self._Y = np.zeros((capacity, self.k))
        self._L = np.zeros((capacity, capacity))
        self._V = np.zeros((capacity, m))
        self._beta = np.zeros((capacity, self.k))

    def _grow(self) -> None:
        n, old = self.n, (self._X, self._Y, self._L, self._V, self._beta)
        self._alloc(2 * self._cap)
        self._X[:n], self._Y[:n], self._V[:n], self._beta[:n] = old[0][:n], old[1][:n], old[3][:n], old[4][:n]
        self._L[:n, :n] = old[2][:n, :n]

    def reset(self) -> None:
        """Forget all observations: back to the prior."""
        self.n = 0
        self.mean = np.zeros((self.Xs.shape[0], self.k))
        self.var = self._prior_var.copy()

    @property
    def X(self) -> np.ndarray:
        """``(n, D)`` training inputs so far."""
        return self._X[: self.n]

    @property
    def Y(self) -> np.ndarray:
        """``(n, k)`` training targets so far."""
        return self._Y[: self.n]

    @property
    def std(self) -> np.ndarray:
        """``(m,)`` posterior standard deviation at the test points."""
        return np.sqrt(self.var)

    # -- updates -----------------------------------------------------------
    def add(self, x, y=None) -> None:
        """Condition on one more observation: input ``x`` (D,) and targets ``y`` (k,)."""
        x = np.asarray(x, dtype=np.float64).reshape(1, -1)
        if x.shape[1] != self.Xs.shape[1]:
            raise ValueError(f"x must have {self.Xs.shape[1]} values; got {x.shape[1]}")
        y = np.zeros(0) if y is None else np.asarray(y, dtype=np.float64).reshape(-1)
        if y.shape[0] != self.k:
            raise ValueError(f"y must have {self.k} values (n_outputs); got {y.shape[0]}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("x or y contains NaN or inf")
        if self.n == self._cap:
            self._grow()
        n = self.n
        kx = self.kernel(self._X[:n], x)[:, 0] if n else np.zeros(0)
        l = solve_triangular(self._L[:n, :n], kx, lower=True, check_finite=False) if n else kx
        d2 = float(self.kernel.diag(x)[0]) + self.noise - float(l @ l)
        if not np.isfinite(d2) or d2 < self.jitter_floor:
            self.cholesky_retries += 1
            d2 = self.jitter_floor
        d = np.sqrt(d2)
        v = self.kernel(x, self.Xs)[0]
        if n:
            v -= l @ self._V[:n]
        v /= d
        b = (y - l @ self._beta[:n]) / d if n else y / d
        self._X[n], self._Y[n] = x[0], y
        self._L[n, :n], self._L[n, n] = l, d
        self._V[n], self._beta[n] = v, b
        self.n = n + 1
        self.var -= v * v
        np.maximum(self.var, 0.0, out=self.var)
        if self.k:
            self.mean += np.outer(v, b)

    def recompute(self) -> None:
        """Rebuild the factor and the posterior from all observations (O(n^3 + n^2 m))."""
        n = self.n
        if n == 0:
            self.reset()
            return
        X = self._X[:n]
        L, jitter, retries = robust_cholesky(self.kernel(X), self.noise)
        self.cholesky_retries += retries
        V = solve_triangular(L, self.kernel(X, self.Xs), lower=True, check_finite=False)
        beta = solve_triangular(L, self._Y[:n], lower=True, check_finite=False)
        self._L[:n, :n], self._V[:n], self._beta[:n] = L, V, beta
        self.var = np.maximum(self._prior_var - np.einsum("ij,ij->j", V, V), 0.0)
        self.mean = V.T @ beta

    def predict(self, Xq) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean ``(q, k)`` and variance ``(q,)`` at new points ``Xq`` (q, D)."""
        Xq = as_points(Xq, "Xq")
        prior = self.kernel.diag(Xq)
        if self.n == 0:
            return np.zeros((Xq.shape[0], self.k)), prior
        W = solve_triangular(self._L[: self.n, : self.n], self.kernel(self.X, Xq), lower=True, check_finite=False)
        return W.T @ self._beta[: self.n], np.maximum(prior - np.einsum("ij,ij->j", W, W), 0.0)
