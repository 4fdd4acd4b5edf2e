"""Exact Gaussian-process regression: the joint (eq. 2.16) and posterior (eq. 2.17).

For training inputs ``X`` (n, D) with targets ``y`` (n,) and test inputs ``Xs``
(m, D), a zero-mean GP with kernel ``k`` and observation noise ``sigma_eps^2``
gives (Rasmussen & Williams 2006, eqs. 2.22-2.24)::

    mean(Xs) = K_s^T (K + sigma_eps^2 I)^-1 y
    cov(Xs)  = K_ss - K_s^T (K + sigma_eps^2 I)^-1 K_s

with ``K = k(X, X)``, ``K_s = k(X, Xs)``, ``K_ss = k(Xs, Xs)``. The inverse is
never formed: with the Cholesky factor ``L L^T = K + sigma_eps^2 I``,
``alpha = L^-T L^-1 y`` gives the mean ``K_s^T alpha`` and ``V = L^-1 K_s`` the
variance ``diag(K_ss) - sum(V**2, axis=0)``.

If the factorisation fails (the matrix is numerically not positive definite,
e.g. two identical inputs with a tiny noise), the factorisation is retried
with ten times more diagonal jitter each time, up to ``max_jitter_tries``
times; the jitter actually used is kept in :attr:`ExactGP.jitter` and the
retries are counted in :attr:`ExactGP.cholesky_retries`. If every try fails,
:class:`CholeskyError` says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_triangular

from .kernels import Kernel, as_points

__all__ = ["CholeskyError", "robust_cholesky", "Posterior", "ExactGP", "sample_prior", "sample_posterior"]


class CholeskyError(np.linalg.LinAlgError):
    """The covariance matrix could not be factorised even with added jitter."""


def robust_cholesky(K: np.ndarray, jitter: float = 0.0, max_tries: int = 6) -> tuple[np.ndarray, float, int]:
    """Lower Cholesky factor of ``K + jitter I``, retrying with more jitter on failure.

    Args:
        K: ``(n, n)`` symmetric matrix.
        jitter: diagonal term added on the first try (may be 0).
        max_tries: the number of *extra* tries; each multiplies the jitter by
            10, starting from ``max(jitter, 1e-10 * mean(diag(K)))``.

    Returns:
        ``(L, jitter_used, retries)``.

    Raises:
        CholeskyError: if no try succeeds.
    """
    K = np.asarray(K, dtype=np.float64)
    n = K.shape[0]
    if K.ndim != 2 or K.shape[1] != n:
        raise ValueError(f"K must be a square matrix; got shape {K.shape}")
    if not np.all(np.isfinite(K)):
        raise CholeskyError("covariance matrix contains NaN or inf")
    eye = np.eye(n)
    current = float(jitter)
    scale = float(np.mean(np.diag(K))) if n else 1.0
    for retry in range(max_tries + 1):
        try:
            return np.linalg.cholesky(K + current * eye), current, retry
        except np.linalg.LinAlgError:
            current = max(current * 10.0, 1e-10 * max(scale, 1e-300))
    raise CholeskyError(
        f"covariance matrix ({n}x{n}) is not positive definite even with jitter {current / 10.0:.3g} "
        f"after {max_tries} retries; check for duplicated inputs or raise the noise"
    )


@dataclass(frozen=True)
class Posterior:
    """The GP posterior at ``m`` test points.

    Attributes:
        mean: ``(m,)`` posterior mean.
        var: ``(m,)`` posterior variance of the latent function (no noise).
        cov: ``(m, m)`` posterior covariance, or ``None`` unless asked for.
    """

    mean: np.ndarray
    var: np.ndarray
    cov: np.ndarray | None = None

    @property
    def std(self) -> np.ndarray:
        """``(m,)`` posterior standard deviation."""
        return np.sqrt(self.var)


class ExactGP:
    """Zero-mean exact GP regression with fixed hyper-parameters (thesis eqs. 2.16-2.17).

    Args:
        kernel: the covariance function.
        noise: observation noise variance ``sigma_eps^2`` (thesis §3.3.2),
            added to the diagonal of ``K``; also acts as the jitter.
        max_jitter_tries: extra factorisation attempts with more jitter.

    Example:
        >>> gp = ExactGP(SquaredExponential(sigma_l=0.3), noise=1e-4).fit(X, y)
        >>> post = gp.predict(Xs)          # post.mean, post.var: shape (m,)
    """

    def __init__(self, kernel: Kernel, noise: float = 1e-8, max_jitter_tries: int = 6):
        if not isinstance(kernel, Kernel):
            raise TypeError(f"kernel must be a thesislib.gp Kernel; got {type(kernel).__name__}")
        noise = float(noise)
        if not np.isfinite(noise) or noise < 0:
            raise ValueError(f"noise must be a non-negative variance; got {noise!r}")
        self.kernel = kernel
        self.noise = noise
        self.max_jitter_tries = int(max_jitter_tries)
        self.cholesky_retries = 0
        self.jitter = noise
        self.X: np.ndarray | None = None
        self.y: np.ndarray | None = None
        self._L: np.ndarray | None = None
        self._alpha: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of training points."""
        return 0 if self.X is None else self.X.shape[0]

    def fit(self, X, y) -> "ExactGP":
        """Condition on training inputs ``X`` (n, D) and targets ``y`` (n,)."""
        X = as_points(X, "X")
        y = np.asarray(y, dtype=np.float64).reshape(-1)
        if y.shape[0] != X.shape[0]:
            raise ValueError(f"y must have one value per row of X: X has {X.shape[0]} rows, y has {y.shape[0]}")
        if not np.all(np.isfinite(y)):
            raise ValueError("y contains NaN or inf")
        self.X, self.y = X, y
        if X.shape[0] == 0:
            self._L, self._alpha = np.zeros((0, 0)), np.zeros(0)
            return self
        L, jitter, retries = robust_cholesky(self.kernel(X), self.noise, self.max_jitter_tries)
        self._L, self.jitter = L, jitter
        self.cholesky_retries += retries
        self._alpha = solve_triangular(L.T, solve_triangular(L, y, lower=True), lower=False)
        return self

    def predict(self, Xs, full_cov: bool = False) -> Posterior:
        """The posterior at test inputs ``Xs`` (m, D), eq. 2.17.

        With no training data this is the prior: mean 0, variance ``k(x, x)``.
        """
        Xs = as_points(Xs, "Xs")
        prior_var = self.kernel.diag(Xs)
        if self.n == 0:
            cov = self.kernel(Xs) if full_cov else None
            return Posterior(np.zeros(Xs.shape[0]), prior_var, cov)
        if Xs.shape[1] != self.X.shape[1]:
            raise ValueError(f"Xs must have {self.X.shape[1]} columns like X; got {Xs.shape[1]}")
        Ks = self.kernel(self.X, Xs)  # (n, m)
        mean = Ks.T @ self._alpha
        V = solve_triangular(self._L, Ks, lower=True)  # (n, m)
        var = np.maximum(prior_var - np.einsum("ij,ij->j", V, V), 0.0)
        cov = self.kernel(Xs) - V.T @ V if full_cov else None
        return Posterior(mean, var, cov)


def sample_prior(kernel: Kernel, X, n_samples: int, rng: np.random.Generator, jitter: float = 1e-10) -> np.ndarray:
    """Draw functions from the GP prior at points ``X`` (m, D); returns ``(n_samples, m)``."""
    if int(n_samples) < 1:
        raise ValueError(f"n_samples must be a positive integer; got {n_samples!r}")
    L, _, _ = robust_cholesky(kernel(X), jitter)
    z = rng.standard_normal((L.shape[0], int(n_samples)))
    return (L @ z).T


def sample_posterior(gp: ExactGP, Xs, n_samples: int, rng: np.random.Generator, jitter: float = 1e-10) -> np.ndarray:
    """Draw functions from the posterior of a fitted ``gp`` at ``Xs`` (m, D); returns ``(n_samples, m)``."""
    if int(n_samples) < 1:
        raise ValueError(f"n_samples must be a positive integer; got {n_samples!r}")
    post = gp.predict(Xs, full_cov=True)
    L, _, _ = robust_cholesky(post.cov, jitter)
    z = rng.standard_normal((L.shape[0], int(n_samples)))
    return post.mean[None, :] + (L @ z).T
