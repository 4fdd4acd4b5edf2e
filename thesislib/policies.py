"""Neural-network policies as flat parameter vectors (thesis §4.4, §5.4).

Every policy of chapters 4 and 5 is the same small MLP,
``obs -> 32 tanh -> 32 tanh -> action`` (linear output), each layer with a
bias. Quality-diversity search, the autoencoders and the Jacobian all work on
the *flat* parameter vector; :class:`MLPSpec` maps it to layers and back.
Layout: layer by layer, each layer's ``(in + 1, out)`` block flattened row
by row, the weights' ``in`` rows first and the bias row last (``y = x W + b``),
so the vector length is ``sum((in_l + 1) * out_l)``: 1635 for the 2D-Striker,
2052 for the Walker, 2180 for the Kicker and 2087 for the Panda.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MLPSpec", "init_uniform", "init_glorot"]


@dataclass(frozen=True)
class MLPSpec:
    """Shape of an MLP policy: ``obs_dim -> hidden... -> act_dim``, tanh hidden layers, linear output."""

    obs_dim: int
    act_dim: int
    hidden: tuple[int, ...] = (32, 32)

    def __post_init__(self):
        for name in ("obs_dim", "act_dim"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"MLPSpec.{name} must be a positive integer; got {getattr(self, name)!r}")
        if any(int(h) < 1 for h in self.hidden):
            raise ValueError(f"MLPSpec.hidden sizes must be positive; got {self.hidden!r}")

    @property
    def sizes(self) -> tuple[int, ...]:
        return (int(self.obs_dim), *map(int, self.hidden), int(self.act_dim))

    @property
    def layer_shapes(self) -> list[tuple[int, int]]:
        """``(in + 1, out)`` of each layer's block (weights plus the bias row)."""
        s = self.sizes
        return [(s[i] + 1, s[i + 1]) for i in range(len(s) - 1)]

    @property
    def n_params(self) -> int:
        """Length of the flat parameter vector."""
        return int(sum(a * b for a, b in self.layer_shapes))

    def check(self, params) -> np.ndarray:
        """``params`` as float64 ``(P,)`` or ``(B, P)``, or a clear error naming the expected length."""
        p = np.asarray(params, dtype=np.float64)
        if p.ndim not in (1, 2) or p.shape[-1] != self.n_params:
            raise ValueError(
                f"parameter vector must have length {self.n_params} for an MLP {self.sizes}; got shape {p.shape}"
            )
        return p

    def unflatten(self, params) -> list[tuple[np.ndarray, np.ndarray]]:
        """``[(W_l (in, out), b_l (out,)), ...]`` views into a flat vector ``(P,)``."""
        p = self.check(params)
        if p.ndim != 1:
            raise ValueError("unflatten takes one parameter vector of shape (P,)")
        layers, start = [], 0
        for rows, cols in self.layer_shapes:
            block = p[start : start + rows * cols].reshape(rows, cols)
            layers.append((block[:-1], block[-1]))
            start += rows * cols
        return layers

    def flatten(self, layers) -> np.ndarray:
        """Inverse of :meth:`unflatten`: ``[(W, b), ...] -> (P,)``."""
        parts = []
        for (W, b), (rows, cols) in zip(layers, self.layer_shapes):
            W, b = np.asarray(W, dtype=np.float64), np.asarray(b, dtype=np.float64)
            if W.shape != (rows - 1, cols) or b.shape != (cols,):
                raise ValueError(f"layer shapes must be {(rows - 1, cols)} and {(cols,)}; got {W.shape}, {b.shape}")
            parts.append(np.vstack([W, b[None, :]]).ravel())
        return np.concatenate(parts)

    def act(self, layers, obs) -> np.ndarray:
        """Action for observation(s) ``obs`` ``(obs_dim,)`` or ``(N, obs_dim)`` with unflattened ``layers``."""
        h = np.asarray(obs, dtype=np.float64)
        last = len(layers) - 1
        for i, (W, b) in enumerate(layers):
            h = h @ W + b
            if i < last:
                h = np.tanh(h)
        return h


def init_uniform(spec: MLPSpec, n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n, P)`` policies with every weight and bias drawn from U(-1, 1) (``ps_nn_uniform``)."""
    return rng.uniform(-1.0, 1.0, size=(int(n), spec.n_params))


def init_glorot(spec: MLPSpec, n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n, P)`` policies with each layer's block drawn from N(0, 1/((in + 1) + out)), biases included.

    This is the authors' variant (``ps_nn_glorot``), not the textbook Glorot
    normal N(0, 2/(in + out)); the thesis calls it Glorot-normal.
    """
    blocks = [rng.normal(0.0, np.sqrt(1.0 / (rows + cols)), size=(int(n), rows * cols))
              for rows, cols in spec.layer_shapes]
    return np.concatenate(blocks, axis=1)
