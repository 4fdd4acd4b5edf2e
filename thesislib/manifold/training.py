"""Training a manifold model on a policy collection (thesis §4.4.1).

Adam (beta = (0.9, 0.999), eps = 1e-8; torch's fused CPU kernel, whose square
root is the correctly rounded one: the unfused step's ``torch.sqrt`` is MKL's
vector maths, whose bits differ between Intel and AMD CPUs), batches of 64,
30 % of the collection held out (the first in the ``order`` given; the authors'
code holds out the oldest of its dataset, which gains each cell once, when it is found: a
PoMS run chooses what "oldest" means, see
:class:`~thesislib.qd.core.retraining.Retraining`), and early stopping once the held-out loss stops improving: after
``min_epochs``, stop when the least-squares slope of the last ``window``
held-out losses exceeds ``slope_tol`` (1e-5). The thesis trains with a
learning rate of 1e-5 for up to 10^4 epochs; book-scale runs use a larger
rate and fewer epochs (``TrainConfig``), which each chapter states.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from ..seeding import seeded_torch, torch_generator
from .fit_checkpoint import FitCheckpoint

__all__ = ["TrainConfig", "TrainHistory", "train"]


def _doc(help: str) -> dict:
    return {"help": help, "choices": None}


@dataclass(frozen=True)
class TrainConfig:
    """How a manifold model is trained (the thesis' values by default)."""

    lr: float = field(default=1e-5, metadata=_doc("Adam's learning rate"))
    batch_size: int = field(default=64, metadata=_doc("training batch size"))
    test_fraction: float = field(default=0.3, metadata=_doc("share of the collection held out (the first in the "
                                                            "training order: see the run's held_out)"))
    max_epochs: int = field(default=10_000, metadata=_doc("epochs at most"))
    min_epochs: int = field(default=100, metadata=_doc("epochs before the stopping rule may stop training"))
    window: int = field(default=100, metadata=_doc("held-out losses the stopping rule fits its slope to"))
    slope_tol: float = field(default=1e-5, metadata=_doc("stop once that slope exceeds this"))
    seed: int = field(default=0, metadata=_doc("seed of the batch order (a run sets it per loop)"))

    def __post_init__(self):
        if not self.lr > 0:
            raise ValueError(f"lr must be positive; got {self.lr!r}")
        if not 0 <= self.test_fraction < 1:
            raise ValueError(f"test_fraction must be in [0, 1); got {self.test_fraction!r}")
        for name in ("batch_size", "max_epochs", "min_epochs"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise ValueError(f"{name} must be a positive integer; got {getattr(self, name)!r}")
        if not (isinstance(self.window, int) and self.window >= 2):
            raise ValueError(f"window must be an integer of at least 2 (the stopping rule fits a slope); "
                             f"got {self.window!r}")


@dataclass
class TrainHistory:
    train: list = field(default_factory=list)
    test: list = field(default_factory=list)
    stopped_early: bool = False

    @property
    def epochs(self) -> int:
        return len(self.train)


def _slope(values) -> float:
    """Least-squares slope of ``values`` against 0, 1, 2, ... in closed form (numpy sums, no LAPACK:
    ``np.polyfit`` would run OpenBLAS' kernels, which differ per CPU; see :mod:`thesislib.dispatch`)."""
    y = np.asarray(values, dtype=np.float64)
    x = np.arange(y.size, dtype=np.float64) - (y.size - 1) / 2.0
    return float(np.sum(x * (y - y.mean())) / np.sum(x * x))


def _split(n: int, fraction: float) -> tuple[np.ndarray, np.ndarray]:
    n_test = int(fraction * n) if n >= 4 else 0
    return np.arange(n_test, n), np.arange(n_test)


def train(model: torch.nn.Module, X, config: TrainConfig = TrainConfig(), order=None,
          checkpoint: FitCheckpoint | None = None) -> TrainHistory:
    """Fit ``model`` on the collection ``X`` (N, P); returns the loss history.

    Args:
        order: optional ``(N,)`` keys to sort ``X`` by (e.g. archive ``ids``); the first
            ``test_fraction`` in that order are held out (without ``order``: the first rows of ``X``).
        checkpoint: optional :class:`~thesislib.manifold.fit_checkpoint.FitCheckpoint`: the fit saves
            its state there as it goes and, started again on the same data, configuration and
            starting weights, goes on from it (the same result as without the interruption).
    """
    X = np.asarray(X, dtype=np.float32)
    if order is not None:
        X = X[np.argsort(order, kind="stable")]
    train_idx, test_idx = _split(X.shape[0], config.test_fraction)
    data = torch.from_numpy(X)
    Xtr, Xte = data[train_idx], data[test_idx]
    gen = torch_generator(config.seed, "ae-batches")
    noise_seed = int(torch.randint(0, 2**31 - 1, (1,), generator=gen))  # the VAE's sampling noise
    opt = torch.optim.Adam(model.parameters(), lr=config.lr, betas=(0.9, 0.999), eps=1e-8, fused=True)
    hist = TrainHistory()
    key = FitCheckpoint.key(model, X, config) if checkpoint is not None else ""
    saved = checkpoint.load(key) if checkpoint is not None else None
    if saved is not None:  # the same fit, interrupted: its state at the end of epoch saved["epoch"] - 1
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimizer"])
        gen.set_state(saved["generator"])
        hist.train, hist.test = list(saved["train"]), list(saved["test"])
    with seeded_torch(noise_seed):  # torch's global generator, restored after (randn_like has no generator)
        if saved is not None:
            torch.set_rng_state(saved["torch_rng"])
        _epochs(model, Xtr, Xte, config, gen, opt, hist, 0 if saved is None else int(saved["epoch"]),
                None if checkpoint is None else (checkpoint, key))
    if checkpoint is not None:
        checkpoint.clear()
    model.eval()
    return hist


def _epochs(model, Xtr, Xte, config: TrainConfig, gen, opt, hist: TrainHistory, start: int = 0,
            saving: tuple[FitCheckpoint, str] | None = None) -> None:
    """The epochs ``start``, ``start + 1``, ... of :func:`train` with the stopping rule, appending to ``hist``;
    with ``saving`` ``(checkpoint, key)``, the state after an epoch whenever the checkpoint is due."""
    if saving is not None:
        saving[0].start()
    for epoch in range(start, config.max_epochs):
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
                if _slope(hist.test[-config.window :]) > config.slope_tol:
                    hist.stopped_early = True
                    break
        if saving is not None and saving[0].due():
            saving[0].save({"key": saving[1], "epoch": epoch + 1, "model": model.state_dict(),
                            "optimizer": opt.state_dict(), "generator": gen.get_state(),
                            "torch_rng": torch.get_rng_state(), "train": list(hist.train), "test": list(hist.test)})
