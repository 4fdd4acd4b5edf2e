"""The decoder Jacobian J(z) = d f_D / d z and the transformation measure T(z) = ||J^T J|| (eq. 4.2).

:func:`decoder_jacobian` computes J for a whole batch of latent points in one
vectorised call: for MLP decoders by the chain rule, one batched matrix product
per layer; for any other decoder by ``torch.func.vmap`` of forward-mode
``jacfwd`` (M forward passes instead of P backward passes). :func:`decoder_jacobian_loop` is the
per-output-dimension reference (one backward pass per parameter, over the
batch), as the authors' code computed it. ``T(z)`` is the spectral norm of
``J^T J``, i.e. the squared largest singular value of J: how much the decoder
stretches a small step in the latent space, at most.
"""

from __future__ import annotations

import numpy as np
import torch
from torch.func import jacfwd, vmap

from .models import AEFC

__all__ = ["decoder_gram", "decoder_jacobian", "decoder_jacobian_vmap", "decoder_jacobian_loop", "transformation",
           "latent_grid", "transformation_map"]


def _chain_jacobian(net: torch.nn.Sequential, Z: torch.Tensor) -> torch.Tensor | None:
    """Jacobian of a Sequential of Linear and elementwise layers by the chain rule, batched.

    ``J = W_L D_{L-1} ... D_1 W_1`` with ``D_l = diag(act'(h_l))``: one matrix product per
    layer for the whole batch. Returns ``None`` for any other architecture.
    """
    h, J = Z, None
    with torch.no_grad():
        for layer in net:
            if isinstance(layer, torch.nn.Linear):
                if J is None:
                    J = layer.weight.expand(Z.shape[0], -1, -1)
                else:  # one large GEMM over the whole batch: W (out, H) @ [J_1 ... J_B] (H, B*M)
                    B, H, M = J.shape
                    flat = J.permute(1, 0, 2).reshape(H, B * M)
                    J = (layer.weight @ flat).reshape(-1, B, M).permute(1, 0, 2)
                h = layer(h)
            elif isinstance(layer, torch.nn.ELU) and layer.alpha == 1.0:
                slope = torch.where(h > 0, torch.ones_like(h), torch.exp(torch.clamp(h, max=0.0)))
                J = J * slope[:, :, None]
                h = layer(h)
            elif isinstance(layer, torch.nn.Tanh):
                h = layer(h)
                J = J * (1 - h * h)[:, :, None]
            else:
                return None
    return J


def decoder_gram(decode, Z) -> torch.Tensor | None:
    """``(B, M, M)`` float64 Gram matrices ``J^T J`` of the decoder's Jacobians at ``Z`` (B, M), without
    forming the ``P x M`` Jacobians, for the fully connected decoders (Linear, ELU, Linear).

    With ``J = W_2 D W_1`` (``D = diag(elu'(h))``), ``J^T J = (D W_1)^T (W_2^T W_2) (D W_1)``: the
    ``H x H`` matrix ``W_2^T W_2`` is formed once, so the cost per point no longer grows with the
    parameter count ``P``. Returns ``None`` for any other decoder (callers then use
    :func:`decoder_jacobian`).
    """
    net = getattr(getattr(decode, "__self__", None), "decoder", None)
    if not (isinstance(net, torch.nn.Sequential) and getattr(decode, "__func__", None) is _decode_of(decode)):
        return None
    layers = list(net)
    if not (len(layers) == 3 and isinstance(layers[0], torch.nn.Linear) and isinstance(layers[2], torch.nn.Linear)
            and isinstance(layers[1], torch.nn.ELU) and layers[1].alpha == 1.0):
        return None
    Z = torch.as_tensor(Z, dtype=torch.float32)
    with torch.no_grad():
        h = layers[0](Z)
        slope = torch.where(h > 0, torch.ones_like(h), torch.exp(torch.clamp(h, max=0.0))).double()
        W1, W2 = layers[0].weight.double(), layers[2].weight.double()
        A = slope[:, :, None] * W1[None]  # (B, H, M) = D W_1
        return A.transpose(1, 2) @ (W2.T @ W2) @ A


def decoder_jacobian(decode, Z) -> torch.Tensor:
    """``(B, P, M)`` Jacobians of ``decode`` at the latent points ``Z`` (B, M), in one call.

    ``decode`` may be a model's bound ``decode`` method or any callable. For MLP
    decoders (``nn.Sequential`` of Linear, ELU and Tanh layers) the chain rule is
    applied layer by layer for the whole batch; anything else goes through
    ``torch.func.vmap(jacfwd(...))``.
    """
    Z = torch.as_tensor(Z, dtype=torch.float32)
    net = getattr(getattr(decode, "__self__", None), "decoder", None)
    if isinstance(net, torch.nn.Sequential) and getattr(decode, "__func__", None) is _decode_of(decode):
        J = _chain_jacobian(net, Z)
        if J is not None:
            return J
    single = lambda z: decode(z[None, :])[0]  # noqa: E731
    return vmap(jacfwd(single))(Z)


def _decode_of(decode):
    """The plain ``decode`` of the fully connected models (which is ``self.decoder(z)``)."""
    return AEFC.decode if isinstance(getattr(decode, "__self__", None), AEFC) else None


def decoder_jacobian_vmap(decode, Z) -> torch.Tensor:
    """The generic batched path, ``vmap(jacfwd(decode))``, for any differentiable decoder."""
    Z = torch.as_tensor(Z, dtype=torch.float32)
    single = lambda z: decode(z[None, :])[0]  # noqa: E731
    return vmap(jacfwd(single))(Z)


def decoder_jacobian_loop(decode, Z) -> torch.Tensor:
    """The same Jacobians by one backward pass per output dimension (slow reference)."""
    Z = torch.as_tensor(Z, dtype=torch.float32).clone().requires_grad_(True)
    out = decode(Z)
    cols = []
    for j in range(out.shape[1]):
        (g,) = torch.autograd.grad(out[:, j].sum(), Z, retain_graph=True)
        cols.append(g)
    return torch.stack(cols, dim=1)


def transformation(J: torch.Tensor) -> np.ndarray:
    """``(B,)`` T(z) = ||J^T J||_2 (the squared top singular value of each ``(P, M)`` Jacobian)."""
    return (torch.linalg.matrix_norm(J, ord=2) ** 2).detach().numpy()


def latent_grid(Z_data: np.ndarray, n: int = 25, margin: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A ``(n*n, M)`` grid in the plane of the two latent directions of largest variance of ``Z_data``.

    Returns ``(points, u, v)`` with the grid coordinates ``u``, ``v`` (n,) along the two directions,
    spanning the data's range plus ``margin`` of it on each side (Figs. 4.5-4.6).
    """
    Z = np.asarray(Z_data, dtype=np.float64)
    mu = Z.mean(axis=0)
    _, _, Vt = np.linalg.svd(Z - mu, full_matrices=False)
    d1, d2 = Vt[0], Vt[1]
    a, b = (Z - mu) @ d1, (Z - mu) @ d2
    span = lambda x: np.linspace(x.min() - margin * np.ptp(x), x.max() + margin * np.ptp(x), n)  # noqa: E731
    u, v = span(a), span(b)
    U, V = np.meshgrid(u, v, indexing="xy")
    pts = mu + U.reshape(-1, 1) * d1 + V.reshape(-1, 1) * d2
    return pts.astype(np.float32), u, v


def transformation_map(model, X, n: int = 25, margin: float = 0.5, batch: int = 256):
    """T(z) over the plane of the two main latent directions of the collection ``X`` (N, P).

    Returns ``(T (n, n), u (n,), v (n,), Z_data (N, M))``; rows of ``T`` follow ``v``, columns ``u``.
    """
    with torch.no_grad():
        Z = model.encode(torch.as_tensor(np.asarray(X), dtype=torch.float32)).numpy()
    pts, u, v = latent_grid(Z, n, margin)
    T = np.concatenate([transformation(decoder_jacobian(model.decode, torch.from_numpy(pts[i : i + batch])))
                        for i in range(0, len(pts), batch)])
    return T.reshape(n, n), u, v, Z
