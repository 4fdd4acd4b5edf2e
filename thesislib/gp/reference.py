"""The same kernels and posterior in gpytorch, as an independent cross-check.

:func:`to_gpytorch` translates a :mod:`thesislib.gp.kernels` kernel into the
equivalent gpytorch module (float64); :func:`gpytorch_posterior` runs
gpytorch's exact GP prediction with the same fixed hyper-parameters. The book
and the tests compare our numbers against these.
"""

from __future__ import annotations

import numpy as np

from .. import dispatch
from .kernels import (
    Kernel,
    Matern,
    Periodic,
    ProductKernel,
    RationalQuadratic,
    ScaledKernel,
    SquaredExponential,
    SumKernel,
)

__all__ = ["to_gpytorch", "gpytorch_posterior"]


def _torch():
    """torch, loaded (gpytorch is optional) with the numeric pins of :mod:`thesislib.dispatch` applied."""
    import torch

    dispatch.pin_torch()  # oneDNN off, as everywhere else in the library: the same code paths on every CPU
    return torch


def _set(module, name: str, value: float) -> None:
    torch = _torch()
    setattr(module, name, torch.tensor(float(value), dtype=torch.float64))


def to_gpytorch(kernel: Kernel, dim: int = 1):
    """The gpytorch kernel equal to ``kernel`` on ``dim``-dimensional inputs.

    Our ``sigma_f^2`` becomes a ``ScaleKernel`` outputscale; ``sigma_l`` is
    gpytorch's ``lengthscale`` except for the periodic kernel, whose gpytorch
    form divides by the lengthscale unsquared (``lengthscale = sigma_l^2``).
    Our default periodic kernel sums over input dimensions like gpytorch's; the
    thesis' Euclidean variant translates only for ``dim == 1``.
    """
    import gpytorch

    if isinstance(kernel, SumKernel):
        return to_gpytorch(kernel.k1, dim) + to_gpytorch(kernel.k2, dim)
    if isinstance(kernel, ProductKernel):
        return to_gpytorch(kernel.k1, dim) * to_gpytorch(kernel.k2, dim)
    if isinstance(kernel, ScaledKernel):
        outer = gpytorch.kernels.ScaleKernel(to_gpytorch(kernel.kernel, dim)).double()
        _set(outer, "outputscale", kernel.factor)
        return outer
    if isinstance(kernel, SquaredExponential):
        base = gpytorch.kernels.RBFKernel()
    elif isinstance(kernel, Matern):
        base = gpytorch.kernels.MaternKernel(nu=kernel.nu)
    elif isinstance(kernel, RationalQuadratic):
        base = gpytorch.kernels.RQKernel().double()
        _set(base, "alpha", kernel.alpha_for(dim))
    elif isinstance(kernel, Periodic):
        if kernel.distance != "per-dimension" and dim != 1:
            raise ValueError("the Euclidean periodic kernel has no gpytorch equivalent for inputs of dimension > 1")
        base = gpytorch.kernels.PeriodicKernel().double()
        _set(base, "period_length", kernel.period)
    else:
        raise TypeError(f"no gpytorch translation for {type(kernel).__name__}")
    base = base.double()
    _set(base, "lengthscale", kernel.sigma_l**2 if isinstance(kernel, Periodic) else kernel.sigma_l)
    outer = gpytorch.kernels.ScaleKernel(base).double()
    _set(outer, "outputscale", kernel.sigma_f**2)
    return outer


def gpytorch_posterior(kernel: Kernel, X, y, Xs, noise: float, batch_size: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """Posterior mean and latent variance at ``Xs`` from gpytorch's exact GP.

    Args:
        X: ``(n, D)`` training inputs; y: ``(n,)`` targets; Xs: ``(m, D)`` test inputs.
        noise: fixed observation noise variance (gpytorch's ``FixedNoiseGaussianLikelihood``;
            gpytorch rounds values below 1e-6 up to 1e-6, with a warning).
        batch_size: test points predicted per call (gpytorch forms the joint test
            covariance of each batch).

    Returns:
        ``(mean, var)``, each ``(m,)``.
    """
    import gpytorch

    torch = _torch()
    X = torch.as_tensor(np.asarray(X, dtype=np.float64).reshape(len(X), -1))
    Xs = torch.as_tensor(np.asarray(Xs, dtype=np.float64).reshape(len(Xs), -1))
    y = torch.as_tensor(np.asarray(y, dtype=np.float64).reshape(-1))
    covar = to_gpytorch(kernel, X.shape[1])
    likelihood = gpytorch.likelihoods.FixedNoiseGaussianLikelihood(
        noise=torch.full_like(y, float(noise)), learn_additional_noise=False
    ).double()

    class _Model(gpytorch.models.ExactGP):
        def __init__(self):
            super().__init__(X, y, likelihood)
            self.mean_module = gpytorch.means.ZeroMean()
            self.covar_module = covar

        def forward(self, x):
            return gpytorch.distributions.MultivariateNormal(self.mean_module(x), self.covar_module(x))

    model = _Model().double().eval()
    means, variances = [], []
    with torch.no_grad(), gpytorch.settings.fast_pred_var(False), gpytorch.settings.max_cholesky_size(10**9):
        for start in range(0, Xs.shape[0], int(batch_size)):
            out = model(Xs[start : start + int(batch_size)])
            means.append(out.mean.numpy().copy())
            variances.append(out.variance.numpy().copy())
    return np.concatenate(means), np.concatenate(variances)
