"""Latent-space mutation of Policy Manifold Search (thesis §5.3.3, eqs. 5.3-5.7).

A parent policy ``theta`` is encoded, ``z = f_E(theta)``, perturbed in the
latent space, ``z' ~ N(z, Sigma_z)``, and decoded, ``theta' = f_D(z')``. The
latent covariance is chosen so that the *decoded* step has the size a
parameter-space mutation ``N(0, Sigma_theta)``, ``Sigma_theta = sigma I``, would
have. To first order ``theta' - theta = J dz`` with the decoder Jacobian
``J = J(z)`` (P x M, rank M), so ``Cov(d theta) = J Sigma_z J^T``. Two ways to
pick ``Sigma_z``:

``transpose`` (the thesis' eq. 5.7 and the authors' code)
    ``Sigma_z = J^T Sigma_theta J = sigma J^T J``. Then
    ``E||d theta||^2 = sigma tr((J^T J)^2) = sigma sum_i s_i^4`` with ``s_i`` the
    singular values of J: the step size depends on how much the decoder stretches,
    to the fourth power.
``pinv`` (the pseudo-inverse of ``Sigma_theta = J Sigma_z J^T``)
    ``Sigma_z = J^+ Sigma_theta J^+T = sigma (J^T J)^-1``. Then ``Cov(d theta)`` is
    ``sigma`` times the projection onto the decoder's tangent space (the column
    space of J): the best a latent step can do, with ``E||d theta||^2 = sigma M``.

Both are sampled through the SVD ``J = U S V^T``: ``dz = sqrt(sigma) V S^(+-1) eps``.
In ``pinv`` singular values below ``rcond * s_max`` are clipped there, so an
almost flat decoder direction cannot blow a step up; the clips are counted.
Only ``S`` and ``V`` are needed, and they are also the eigen-decomposition of the
Gram matrix ``J^T J = V S^2 V^T`` (M x M). For the fully connected autoencoders
:class:`LatentMutation` takes that route (:func:`latent_steps_from_gram`, with
:func:`~thesislib.manifold.jacobian.decoder_gram` in float64), which never forms the
P x M Jacobians; :func:`latent_steps` on the Jacobians is the reference, and any
other decoder uses it (``benchmarks/decoder_jacobian.py`` measures both).

The thesis tuned ``Sigma_theta`` (Table 5.1) for ``transpose``. To compare the
two forms at the same step size, :func:`matching_factor` gives the factor
``k = median_i sum_j s_ij^4 / M`` over a batch of parents: ``pinv`` with
``k sigma`` makes first-order steps whose median ``E||d theta||^2`` equals
``transpose``'s with ``sigma`` (``pinv-matched``, recomputed at every loop).
"""

from __future__ import annotations

import numpy as np
import torch

from ..manifold.jacobian import decoder_gram, decoder_jacobian

__all__ = ["SCALINGS", "latent_steps", "latent_steps_from_gram", "expected_step_ratio", "measured_step_ratio",
           "matching_factor", "decoder_matching_factor", "LatentMutation"]

#: ``pinv-matched`` is ``pinv`` with sigma times :func:`matching_factor` (see the module docstring)
SCALINGS = ("transpose", "pinv", "pinv-matched", "none")


def latent_steps(J: torch.Tensor, sigma: float, scaling: str, eps: torch.Tensor, rcond: float = 1e-4,
                 latent_std=None) -> tuple[torch.Tensor, int]:
    """Latent perturbations ``dz`` (B, M) for Jacobians ``J`` (B, P, M) and noise ``eps`` (B, M).

    ``scaling="none"`` (PoMS-no-jacobian) ignores J and scales ``eps`` by the
    per-dimension spread ``latent_std`` (M,) of the collection's codes (§5.4.2).
    Returns ``(dz, clipped)``.
    """
    if scaling not in SCALINGS or scaling == "pinv-matched":
        raise ValueError(f"scaling must be one of transpose, pinv, none; got {scaling!r}")
    if not sigma > 0:
        raise ValueError(f"sigma must be positive; got {sigma!r}")
    if scaling == "none":
        std = torch.ones(eps.shape[1]) if latent_std is None else torch.as_tensor(latent_std, dtype=eps.dtype)
        return eps * std, 0
    _, S, Vh = torch.linalg.svd(J, full_matrices=False)  # S (B, M), Vh (B, M, M)
    return _scaled_steps(S, Vh, sigma, scaling, eps, rcond)


def _scaled_steps(S, Vh, sigma: float, scaling: str, eps, rcond: float) -> tuple[torch.Tensor, int]:
    """``dz = sqrt(sigma) V diag(S or 1/S) eps`` from singular values ``S`` (B, M) and ``Vh`` (B, M, M)."""
    clipped = 0
    if scaling == "transpose":
        scale = S
    else:
        floor = rcond * S.max(dim=1, keepdim=True).values
        clipped = int((S < floor).sum())
        scale = 1.0 / torch.maximum(S, floor)
    return torch.einsum("bji,bj->bi", Vh, scale * eps) * np.sqrt(sigma), clipped


def latent_steps_from_gram(G: torch.Tensor, sigma: float, scaling: str, eps: torch.Tensor,
                           rcond: float = 1e-4) -> tuple[torch.Tensor, int]:
    """:func:`latent_steps` from the Gram matrices ``G = J^T J`` (B, M, M) instead of ``J``: the same
    distribution of ``dz`` (B, M) (``transpose`` or ``pinv``). Returns ``(dz, clipped)``."""
    if scaling not in ("transpose", "pinv"):
        raise ValueError(f"scaling must be 'transpose' or 'pinv' for Gram matrices; got {scaling!r}")
    if not sigma > 0:
        raise ValueError(f"sigma must be positive; got {sigma!r}")
    evals, V = torch.linalg.eigh(G.double())  # ascending; J = U S V^T with S^2 = evals
    S = torch.sqrt(torch.clamp(evals, min=0.0))
    dz, clipped = _scaled_steps(S, V.transpose(1, 2), sigma, scaling, eps.double(), rcond)
    return dz.to(eps.dtype), clipped


def expected_step_ratio(J: torch.Tensor, scaling: str) -> np.ndarray:
    """First-order ``E||d theta||^2 / (sigma M)`` for each Jacobian (B, P, M): ``sum s^4 / M``
    for ``transpose``, exactly 1 for ``pinv``."""
    S = torch.linalg.svdvals(J)
    M = J.shape[-1]
    if scaling == "transpose":
        return ((S**4).sum(dim=1) / M).numpy()
    if scaling == "pinv":
        return np.ones(J.shape[0])
    raise ValueError(f"no first-order ratio for scaling {scaling!r}")


def matching_factor(J: torch.Tensor) -> float:
    """``median_i sum_j s_ij^4 / M`` over Jacobians ``J`` (B, P, M): the factor by which ``pinv``'s
    sigma must grow to make first-order steps as large (in median ``E||d theta||^2``) as
    ``transpose``'s with the same sigma."""
    return float(np.median(expected_step_ratio(J, "transpose")))


def decoder_matching_factor(decode, z: torch.Tensor) -> float:
    """:func:`matching_factor` at the latent points ``z`` (B, M), through the Gram route where the
    decoder has one (``sum_j s_j^4 = ||J^T J||_F^2``), else through the Jacobians."""
    G = decoder_gram(decode, z)
    if G is None:
        return matching_factor(decoder_jacobian(decode, z))
    return float(np.median(((G**2).sum(dim=(1, 2)) / G.shape[-1]).numpy()))


class LatentMutation:
    """Mutate parents through a trained autoencoder (``encode`` / ``decode`` on torch tensors).

    Args:
        model: a :mod:`thesislib.manifold` autoencoder (or anything with ``encode``/``decode``).
        sigma: ``Sigma_theta = sigma I`` (a variance, as in the authors' code).
        scaling: ``transpose``, ``pinv`` or ``none`` (see the module docstring; the emitter resolves
            ``pinv-matched`` into ``pinv`` with a matched sigma).
        latent_std: ``(M,)`` spread of the collection's codes, for ``scaling="none"``.
    """

    def __init__(self, model, sigma: float, scaling: str = "pinv", latent_std=None, rcond: float = 1e-4):
        if scaling not in SCALINGS or scaling == "pinv-matched":
            raise ValueError(f"scaling must be one of transpose, pinv, none; got {scaling!r}")
        self.model, self.sigma, self.scaling = model, float(sigma), scaling
        self.latent_std, self.rcond = latent_std, rcond
        self.clipped = 0

    def __call__(self, parents: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``(B, P)`` children of ``parents`` (B, P)."""
        with torch.no_grad():
            z = self.model.encode(torch.as_tensor(parents, dtype=torch.float32))
        eps = torch.as_tensor(rng.standard_normal(tuple(z.shape)), dtype=torch.float32)
        G = decoder_gram(self.model.decode, z) if self.scaling != "none" else None
        if G is not None:
            dz, clipped = latent_steps_from_gram(G, self.sigma, self.scaling, eps, self.rcond)
        else:
            J = decoder_jacobian(self.model.decode, z) if self.scaling != "none" else None
            dz, clipped = latent_steps(J, self.sigma, self.scaling, eps, self.rcond, self.latent_std)
        self.clipped += clipped
        with torch.no_grad():
            return self.model.decode(z + dz).double().numpy()


def measured_step_ratio(model, parents: np.ndarray, sigma: float, scaling: str, rng: np.random.Generator,
                        repeats: int = 4) -> float:
    """Empirical ``E||f_D(z') - f_D(z)||^2 / (sigma M)`` of latent mutations of ``parents`` (B, P).

    Measured on the decoder itself (not its linearisation), from the decoded parent
    ``f_D(z)``, so reconstruction error does not count as a step. 1 is the tangent-space
    optimum (``pinv`` to first order); ``transpose`` gives ``sum s^4 / M`` to first order.
    """
    with torch.no_grad():
        z = model.encode(torch.as_tensor(parents, dtype=torch.float32))
        base = model.decode(z)
    J = decoder_jacobian(model.decode, z) if scaling != "none" else None
    total, M = 0.0, z.shape[1]
    for _ in range(int(repeats)):
        eps = torch.as_tensor(rng.standard_normal(tuple(z.shape)), dtype=torch.float32)
        dz, _ = latent_steps(J, sigma, scaling, eps)
        with torch.no_grad():
            total += float(((model.decode(z + dz) - base) ** 2).sum(dim=1).mean())
    return total / repeats / (sigma * M)
