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
two forms at the same step size, ``pinv-matched`` runs ``pinv`` with ``k sigma``,
``k`` recomputed at every loop on a batch of parents. To first order,
:func:`matching_factor` gives ``k = median_i sum_j s_ij^4 / M``: the median
``E||d theta||^2`` of ``pinv``'s steps then equals ``transpose``'s. But ``pinv``
divides by the decoder's smallest singular values, so its latent steps leave the
region where the decoder is linear, and its decoded steps come out far larger
than that. :func:`measured_matching_factor` therefore matches the *decoded*
steps themselves (the median over parents of their mean squared size), starting
its search from the first-order factor; ``pinv-matched`` uses it.
"""

from __future__ import annotations

import numpy as np
import torch

from ...manifold.jacobian import decoder_gram, decoder_jacobian

__all__ = ["SCALINGS", "latent_steps", "latent_steps_from_gram", "expected_step_ratio", "measured_step_ratio",
           "measured_steps", "matching_factor", "decoder_matching_factor", "measured_matching_factor", "decoder_steps",
           "LatentMutation"]

#: ``pinv-matched`` is ``pinv`` with sigma times :func:`measured_matching_factor` (see the module docstring)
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
    # numpy's sqrt, correctly rounded: torch.sqrt goes through MKL's VML, whose sqrt starts from the CPU's
    # rsqrtps estimate and so gives other last bits on AMD than on Intel (thesislib.dispatch)
    S = torch.from_numpy(np.sqrt(np.clip(evals.numpy(), 0.0, None)))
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
        dz, clipped = decoder_steps(self.model.decode, z, self.sigma, self.scaling, eps, self.rcond, self.latent_std)
        self.clipped += clipped
        with torch.no_grad():
            return self.model.decode(z + dz).double().numpy()


def decoder_steps(decode, z: torch.Tensor, sigma: float, scaling: str, eps: torch.Tensor, rcond: float = 1e-4,
                  latent_std=None) -> tuple[torch.Tensor, int]:
    """Latent perturbations ``dz`` (B, M) at the codes ``z`` (B, M) of ``decode``, noise ``eps`` (B, M):
    through the Gram route where the decoder has one (:func:`latent_steps_from_gram`), else through
    its Jacobians (:func:`latent_steps`). Returns ``(dz, clipped)``."""
    G = decoder_gram(decode, z) if scaling != "none" else None
    if G is not None:
        return latent_steps_from_gram(G, sigma, scaling, eps, rcond)
    J = decoder_jacobian(decode, z) if scaling != "none" else None
    return latent_steps(J, sigma, scaling, eps, rcond, latent_std)


def measured_matching_factor(model, parents: np.ndarray, sigma: float, rng: np.random.Generator, repeats: int = 4,
                             rcond: float = 1e-4, start: float | None = None) -> float:
    """The factor ``k`` for which ``pinv`` at ``k sigma`` makes decoded steps whose median (over
    ``parents`` (B, P)) mean ``||f_D(z') - f_D(z)||^2`` equals ``transpose``'s at ``sigma``.

    Measured on the decoder itself, both forms from the same ``repeats`` noise draws per
    parent; ``pinv``'s step grows with ``sqrt(k)``, and ``k`` is found by bisection in
    ``log k`` (to 0.1 %) from ``start``, by default the first-order :func:`matching_factor`,
    which it replaces where the decoder is not linear over a step (see the module docstring).
    """
    with torch.no_grad():
        z = model.encode(torch.as_tensor(parents, dtype=torch.float32))
        base = model.decode(z)
    B, M = z.shape
    z = z.repeat(int(repeats), 1)  # (R B, M), repeat-major
    base = base.repeat(int(repeats), 1)
    eps = torch.as_tensor(rng.standard_normal(tuple(z.shape)), dtype=torch.float32)
    unit, _ = decoder_steps(model.decode, z, 1.0, "pinv", eps, rcond)

    def median_step(dz) -> float:
        with torch.no_grad():
            sq = ((model.decode(z + dz) - base) ** 2).sum(dim=1).reshape(int(repeats), B).mean(dim=0)
        return float(torch.median(sq))

    target = median_step(decoder_steps(model.decode, z, sigma, "transpose", eps, rcond)[0])
    if not (np.isfinite(target) and target > 0):
        raise FloatingPointError(f"eq. 5.7's median decoded step is {target!r}; no pinv step can match it")

    def gap(log_k: float) -> float:
        return median_step(unit * float(np.sqrt(np.exp(log_k) * sigma))) - target

    k0 = decoder_matching_factor(model.decode, z[:B]) if start is None else float(start)
    lo = hi = float(np.log(max(k0, 1e-12)))
    for _ in range(60):  # bracket the crossing, a decade at a time
        if gap(lo) <= 0:
            break
        lo -= np.log(10.0)
    for _ in range(60):
        if gap(hi) >= 0:
            break
        hi += np.log(10.0)
    if gap(lo) > 0 or gap(hi) < 0:
        raise FloatingPointError("the pinv step could not be matched to eq. 5.7's within 60 decades")
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        if gap(mid) < 0:
            lo = mid
        else:
            hi = mid
    return float(np.exp(0.5 * (lo + hi)))


def measured_steps(model, parents: np.ndarray, sigma: float, scaling: str, rng: np.random.Generator,
                   repeats: int = 4) -> np.ndarray:
    """``(B,)`` each parent's empirical ``E||f_D(z') - f_D(z)||^2 / (sigma M)`` over ``repeats`` latent
    mutations of ``parents`` (B, P).

    Measured on the decoder itself (not its linearisation), from the decoded parent
    ``f_D(z)``, so reconstruction error does not count as a step. 1 is the tangent-space
    optimum (``pinv`` to first order); ``transpose`` gives ``sum s^4 / M`` to first order.
    """
    with torch.no_grad():
        z = model.encode(torch.as_tensor(parents, dtype=torch.float32))
        base = model.decode(z)
    J = decoder_jacobian(model.decode, z) if scaling != "none" else None
    per_parent, M = torch.zeros(z.shape[0], dtype=torch.float64), z.shape[1]
    for _ in range(int(repeats)):
        eps = torch.as_tensor(rng.standard_normal(tuple(z.shape)), dtype=torch.float32)
        dz, _ = latent_steps(J, sigma, scaling, eps)
        with torch.no_grad():
            per_parent += ((model.decode(z + dz) - base) ** 2).sum(dim=1).double()
    return (per_parent / (int(repeats) * sigma * M)).numpy()


def measured_step_ratio(model, parents: np.ndarray, sigma: float, scaling: str, rng: np.random.Generator,
                        repeats: int = 4) -> float:
    """The mean over ``parents`` of their :func:`measured_steps`."""
    return float(measured_steps(model, parents, sigma, scaling, rng, repeats).mean())
