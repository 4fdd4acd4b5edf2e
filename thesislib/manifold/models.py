"""Manifold models over flat policy-parameter vectors (thesis §4.3.3-4.4): AE-FC, AE-CNN, VAE,
Lipschitz-regularised AE, and PCA as the linear reference.

All models map ``(B, P)`` parameter vectors to ``(B, M)`` latent codes and back:
``encode``, ``decode`` and ``forward`` (reconstruction), plus ``loss(x)``
returning the training loss and its parts. The reconstruction loss is the
sum of squared errors over the ``P`` parameters, averaged over the batch (the
authors' loss). No input normalisation is applied.

The Lipschitz term (the thesis' eq. 4.1 did not survive the text) penalises
pairs of a batch whose reconstructions are farther apart than ``K`` times the
inputs, with ``K^2 = 0.8``::

    L_lip = mean_{i<j} relu(||f(x_i) - f(x_j)||^2 - K^2 ||x_i - x_j||^2)

so the decoder cannot stretch distances much, which keeps the decoded
transformation ``T(z) = ||J^T J||`` bounded.
"""

from __future__ import annotations

import numpy as np
import torch
from threadpoolctl import threadpool_limits
from torch import nn

from ..policies import MLPSpec

__all__ = ["MODELS", "AEFC", "AECNN", "VAE", "LipschitzAE", "PCAModel", "make_model", "xavier_init"]


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ELU())
    return nn.Sequential(*layers)


def xavier_init(model: nn.Module, generator: torch.Generator) -> nn.Module:
    """Xavier-Glorot initialisation (uniform, gain 1) of every ``nn.Linear`` weight, zero biases
    (thesis Algorithm 2, line 1; Keras' default, which the authors' code used), drawn from
    ``generator`` rather than torch's global generator."""
    for layer in model.modules():
        if isinstance(layer, nn.Linear):
            nn.init.xavier_uniform_(layer.weight, generator=generator)
            nn.init.zeros_(layer.bias)
    return model


def _sse(x_hat: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    return ((x_hat - x) ** 2).sum(dim=1).mean()


class AEFC(nn.Module):
    """Fully connected AE: P -> hidden (ELU) -> M (linear) -> hidden (ELU) -> P (linear)."""

    name = "ae-fc"

    def __init__(self, n_params: int, latent: int, hidden: int = 100):
        super().__init__()
        self.encoder = _mlp([n_params, hidden, latent])
        self.decoder = _mlp([latent, hidden, n_params])

    def encode(self, x):
        return self.encoder(x)

    def decode(self, z):
        return self.decoder(z)

    def forward(self, x):
        return self.decode(self.encode(x))

    def loss(self, x) -> tuple[torch.Tensor, dict]:
        rec = _sse(self(x), x)
        return rec, {"reconstruction": float(rec.detach())}


class LipschitzAE(AEFC):
    """AE-FC with the pairwise Lipschitz penalty above (weight ``lam``, ``K^2 = k2``)."""

    name = "ae-lipschitz"

    def __init__(self, n_params: int, latent: int, hidden: int = 100, k2: float = 0.8, lam: float = 1.0):
        super().__init__(n_params, latent, hidden)
        self.k2, self.lam = float(k2), float(lam)

    def loss(self, x):
        x_hat = self(x)
        rec = _sse(x_hat, x)
        d_in = torch.cdist(x, x) ** 2
        d_out = torch.cdist(x_hat, x_hat) ** 2
        iu = torch.triu_indices(x.shape[0], x.shape[0], offset=1)
        lip = torch.relu(d_out[iu[0], iu[1]] - self.k2 * d_in[iu[0], iu[1]]).mean() if x.shape[0] > 1 else 0 * rec
        return rec + self.lam * lip, {"reconstruction": float(rec.detach()),
                                      "lipschitz": float(lip.detach()) if torch.is_tensor(lip) else float(lip)}


class VAE(AEFC):
    """Variational AE: the encoder gives a mean and a log-variance; loss = SSE + beta * KL."""

    name = "vae"

    def __init__(self, n_params: int, latent: int, hidden: int = 100, beta: float = 1.0):
        super().__init__(n_params, latent, hidden)
        self.encoder = _mlp([n_params, hidden, 2 * latent])
        self.latent, self.beta = latent, float(beta)

    def encode(self, x):
        return self.encoder(x)[:, : self.latent]  # the mean

    def loss(self, x):
        h = self.encoder(x)
        mu, logvar = h[:, : self.latent], h[:, self.latent :].clamp(-20, 10)
        z = mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)
        rec = _sse(self.decode(z), x)
        kl = (-0.5 * (1 + logvar - mu**2 - logvar.exp()).sum(dim=1)).mean()
        return rec + self.beta * kl, {"reconstruction": float(rec.detach()), "kl": float(kl.detach())}


class AECNN(nn.Module):
    """Convolutional AE over the policy's weight matrices (thesis §4.3.3).

    Each layer's ``(in + 1, out)`` block is its own one-channel image and its own
    encoder branch: conv 3x3 (4 channels, ELU), 2x2 max-pooling, conv 3x3
    (4 channels, ELU), flattened. The branches are concatenated and one dense
    layer gives the latent code. The decoder mirrors it: one dense layer, then per
    branch conv 3x3, 2x upsampling, conv 3x3 to one channel, cropped to the block.
    """

    name = "ae-cnn"

    def __init__(self, spec: MLPSpec, latent: int, channels: int = 4):
        super().__init__()
        self.spec, self.c = spec, channels
        self.shapes = spec.layer_shapes
        self.enc = nn.ModuleList(
            nn.Sequential(nn.Conv2d(1, channels, 3, padding=1), nn.ELU(), nn.MaxPool2d(2, ceil_mode=True),
                          nn.Conv2d(channels, channels, 3, padding=1), nn.ELU(), nn.Flatten())
            for _ in self.shapes
        )
        self.pooled = [((r + 1) // 2, (c + 1) // 2) for r, c in self.shapes]
        flat = sum(channels * h * w for h, w in self.pooled)
        self.to_latent = nn.Linear(flat, latent)
        self.from_latent = nn.Sequential(nn.Linear(latent, flat), nn.ELU())
        self.dec = nn.ModuleList(
            nn.Sequential(nn.Conv2d(channels, channels, 3, padding=1), nn.ELU(), nn.Upsample(scale_factor=2),
                          nn.Conv2d(channels, 1, 3, padding=1))
            for _ in self.shapes
        )

    def _blocks(self, x):
        out, start = [], 0
        for r, c in self.shapes:
            out.append(x[:, start : start + r * c].reshape(-1, 1, r, c))
            start += r * c
        return out

    def encode(self, x):
        return self.to_latent(torch.cat([b(blk) for b, blk in zip(self.enc, self._blocks(x))], dim=1))

    def decode(self, z):
        h = self.from_latent(z)
        parts, start = [], 0
        for dec, (ph, pw), (r, c) in zip(self.dec, self.pooled, self.shapes):
            n = self.c * ph * pw
            img = dec(h[:, start : start + n].reshape(-1, self.c, ph, pw))[:, 0, :r, :c]
            parts.append(img.reshape(z.shape[0], r * c))
            start += n
        return torch.cat(parts, dim=1)

    def forward(self, x):
        return self.decode(self.encode(x))

    def loss(self, x):
        rec = _sse(self(x), x)
        return rec, {"reconstruction": float(rec.detach())}


class PCAModel(nn.Module):
    """PCA as a linear autoencoder: encode = (x - mean) V, decode = z V^T + mean; J = V (P, M).

    A torch module like the autoencoders (``encode`` / ``decode`` / ``forward`` on tensors,
    ``state_dict`` for checkpoints, Jacobians through the same code), fitted in closed form by
    :meth:`fit` instead of trained. Its buffers are float64; inputs are computed in their own
    dtype (float32 for the latent mutation, like the autoencoders).
    """

    name = "pca"

    def __init__(self, n_params: int, latent: int):
        super().__init__()
        self.latent = int(latent)
        self.register_buffer("mean", torch.zeros(int(n_params), dtype=torch.float64))
        self.register_buffer("components", torch.zeros(int(n_params), self.latent, dtype=torch.float64))  # (P, M)
        self.register_buffer("explained_variance", torch.zeros(self.latent, dtype=torch.float64))

    def fit(self, X, allow_fewer: bool = False) -> "PCAModel":
        """Fit on ``X`` (N, P). With fewer samples than latent dimensions, ``allow_fewer=True`` pads
        the missing components with zero columns (they decode to nothing) instead of failing."""
        X = np.asarray(X, dtype=np.float64)
        k = min(self.latent, *X.shape)
        if k < self.latent and not allow_fewer:
            raise ValueError(f"PCA latent size {self.latent} exceeds min(samples, parameters) = {min(X.shape)}")
        mean = X.mean(axis=0)
        # numpy's OpenBLAS splits the SVD differently with one thread than with more, so the bits followed
        # the machine's cores (and OPENBLAS_NUM_THREADS, which Dask's nannies set to 1): one thread, everywhere
        with threadpool_limits(limits=1, user_api="blas"):
            _, s, Vt = np.linalg.svd(X - mean, full_matrices=False)
        comps = np.zeros((X.shape[1], self.latent))
        comps[:, :k] = Vt[:k].T
        var = np.zeros(self.latent)
        var[:k] = (s[:k] ** 2) / max(X.shape[0] - 1, 1)
        self.mean.copy_(torch.from_numpy(mean))
        self.components.copy_(torch.from_numpy(comps))
        self.explained_variance.copy_(torch.from_numpy(var))
        return self

    def encode(self, x):
        return (x - self.mean.to(x.dtype)) @ self.components.to(x.dtype)

    def decode(self, z):
        return z @ self.components.T.to(z.dtype) + self.mean.to(z.dtype)

    def forward(self, x):
        return self.decode(self.encode(x))


MODELS = ("ae-fc", "ae-cnn", "vae", "ae-lipschitz", "pca")


def make_model(name: str, spec: MLPSpec, latent: int, hidden: int = 100):
    """A manifold model by name (one of :data:`MODELS`) for policies of shape ``spec``."""
    if name not in MODELS:
        raise ValueError(f"model {name!r} does not exist; allowed models: {', '.join(MODELS)}")
    P = spec.n_params
    if not 1 <= int(latent) < P:
        raise ValueError(f"latent size must be in [1, {P}) (the parameter count); got {latent}")
    if name == "ae-fc":
        return AEFC(P, latent, hidden)
    if name == "ae-lipschitz":
        return LipschitzAE(P, latent, hidden)
    if name == "vae":
        return VAE(P, latent, hidden)
    if name == "ae-cnn":
        return AECNN(spec, latent)
    return PCAModel(P, latent)
