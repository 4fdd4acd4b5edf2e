"""Gaussian processes: kernels (eq. 2.18) and the exact posterior (eqs. 2.16-2.17).

The gpytorch cross-check lives in :mod:`thesislib.gp.reference` and is imported
only when used (it pulls in torch); chapter 2's figures in :mod:`thesislib.gp.figures`.
"""

from .kernels import (
    KERNELS,
    Kernel,
    Matern,
    Periodic,
    ProductKernel,
    RationalQuadratic,
    ScaledKernel,
    SquaredExponential,
    StationaryKernel,
    SumKernel,
    as_points,
    make_kernel,
    squared_distances,
)
from .posterior import CholeskyError, ExactGP, Posterior, robust_cholesky, sample_posterior, sample_prior

__all__ = [
    "KERNELS",
    "Kernel",
    "StationaryKernel",
    "SquaredExponential",
    "Matern",
    "RationalQuadratic",
    "Periodic",
    "SumKernel",
    "ProductKernel",
    "ScaledKernel",
    "make_kernel",
    "as_points",
    "squared_distances",
    "CholeskyError",
    "ExactGP",
    "Posterior",
    "robust_cholesky",
    "sample_prior",
    "sample_posterior",
]
