"""Small measurements on GP samples and posteriors, used by the background chapter.

* :func:`count_upcrossings` and :func:`rice_upcrossing_rate` check what the
  lengthscale means: for a stationary process with correlation ``rho(d)``,
  Rice's formula (Rice 1944) gives the expected number of zero
  up-crossings per unit length as ``sqrt(-rho''(0)) / (2 pi)``.
* :func:`nearest_distance` is the distance from each test point to the closest
  training point, against which the posterior variance grows.
"""

from __future__ import annotations

import math

import numpy as np

from .kernels import Matern, RationalQuadratic, SquaredExponential, as_points

__all__ = ["count_upcrossings", "rice_upcrossing_rate", "nearest_distance"]


def count_upcrossings(samples: np.ndarray, level: float = 0.0) -> np.ndarray:
    """Number of up-crossings of ``level`` in each row of ``samples`` (n_samples, m) -> (n_samples,)."""
    s = np.asarray(samples, dtype=np.float64)
    if s.ndim != 2:
        raise ValueError(f"samples must have shape (n_samples, m); got {s.shape}")
    below = s[:, :-1] < level
    above = s[:, 1:] >= level
    return np.count_nonzero(below & above, axis=1)


def rice_upcrossing_rate(kernel) -> float:
    """Expected zero up-crossings per unit length of a 1-D sample path (Rice 1944).

    Defined for mean-square differentiable kernels: SE (``1 / (2 pi sigma_l)``),
    RQ (the same, since rho''(0) = -1/sigma_l^2 for every alpha) and Matérn
    with nu > 1 (``sqrt(nu / (nu - 1)) / (2 pi sigma_l)``). Matérn 1/2 paths
    are not differentiable and cross infinitely often.
    """
    if isinstance(kernel, (SquaredExponential, RationalQuadratic)):
        curvature = 1.0 / kernel.sigma_l**2
    elif isinstance(kernel, Matern) and kernel.nu > 1.0:
        curvature = kernel.nu / ((kernel.nu - 1.0) * kernel.sigma_l**2)
    else:
        raise ValueError(f"{kernel!r} has no finite up-crossing rate (its sample paths are not differentiable)")
    return math.sqrt(curvature) / (2.0 * math.pi)


def nearest_distance(Xs, X) -> np.ndarray:
    """Euclidean distance from each row of ``Xs`` (m, D) to its nearest row of ``X`` (n, D); shape (m,)."""
    A, B = as_points(Xs, "Xs"), as_points(X, "X")
    if B.shape[0] == 0:
        return np.full(A.shape[0], np.inf)
    d2 = np.sum((A[:, None, :] - B[None, :, :]) ** 2, axis=-1)
    return np.sqrt(d2.min(axis=1))
