"""Training a manifold model on a policy collection (thesis §4.4.1).

Adam (beta = (0.9, 0.999), eps = 1e-8), batches of 64, 30 % of the collection
held out (the oldest elites, as the authors' code splits in insertion order),
and early stopping once the held-out loss stops improving: after
``min_epochs``, stop when the least-squares slope of the last ``window``
held-out losses exceeds ``slope_tol`` (1e-5). The thesis trains with a
learning rate of 1e-5 for up to 10^4 epochs; book-scale runs use a larger
rate and fewer epochs (``TrainConfig``), which each chapter states.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from ..seeding import torch_generator

__all__ = ["TrainConfig", "TrainHistory", "train"]


@dataclass(frozen=True)
class TrainConfig:
    lr: float = 1e-5
    batch_size: int = 64
    test_fraction: float = 0.3
    max_epochs: int = 10_000
    min_epochs: int = 100
    window: int = 100
    slope_tol: float = 1e-5
    seed: int = 0


@dataclass
class TrainHistory:
    train: list = field(default_factory=list)
    test: list = field(default_factory=list)
    stopped_early: bool = False

    @property
    def epochs(self) -> int:
        return len(self.train)


def _split(n: int, fraction: float) -> tuple[np.ndarray, np.ndarray]:
    n_test = int(fraction * n) if n >= 4 else 0
    return np.arange(n_test, n), np.arange(n_test)


def train(model: torch.nn.Module, X, config: TrainConfig = TrainConfig(), order=None) -> TrainHistory:
    """Fit ``model`` on the collection ``X`` (N, P); returns the loss history.

    Args:
        order: optional ``(N,)`` insertion order (e.g. archive ``ids``); the oldest
            ``test_fraction`` are held out.
    """
    X = np.asarray(X, dtype=np.float32)
    if order is not None:
        X = X[np.argsort(order, kind="stable")]
    train_idx, test_idx = _split(X.shape[0], config.test_fraction)
    data = torch.from_numpy(X)
    Xtr, Xte = data[train_idx], data[test_idx]
    gen = torch_generator(config.seed, "ae-batches")
    torch.manual_seed(int(torch.randint(0, 2**31 - 1, (1,), generator=gen)))  # the VAE's sampling noise
    opt = torch.optim.Adam(model.parameters(), lr=config.lr, betas=(0.9, 0.999), eps=1e-8)
    hist = TrainHistory()
    for epoch in range(config.max_epochs):
        model.train()
        perm = torch.randperm(Xtr.shape[0], generator=gen)
        total, count = 0.0, 0
        for start in range(0, Xtr.shape[0], config.batch_size):
            batch = Xtr[perm[start : start + config.batch_size]]
            loss, _ = model.loss(batch)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * batch.shape[0]
            count += batch.shape[0]
        hist.train.append(total / max(count, 1))
        if Xte.shape[0]:
            model.eval()
            with torch.no_grad():
                hist.test.append(float(((model(Xte) - Xte) ** 2).sum(dim=1).mean()))
            if epoch + 1 >= config.min_epochs and len(hist.test) >= config.window:
                y = np.asarray(hist.test[-config.window :])
                slope = np.polyfit(np.arange(y.size), y, 1)[0]
                if slope > config.slope_tol:
                    hist.stopped_early = True
                    break
    model.eval()
    return hist
