"""Model retraining, the loop hook of PoMS and DDE (thesis Algorithm 2, lines 2 and 12).

:class:`Retraining` owns the manifold model (an autoencoder, or PCA as a torch
module) and the reconstruction error ``||theta - f_D(f_E(theta))||`` of every
elite, row-aligned with the archive. The MAP-Elites loop calls :meth:`fit` after
the initial batch and after every loop (the model continues from its previous
weights with a fresh optimiser; PCA is refitted in closed form), and
:meth:`added` after every batch, so that new and replacing elites get their own
error (the authors' code never refreshed the errors and stored 0 for latent
children). The weights are checkpointed through :meth:`torch.nn.Module.state_dict`.

The first model (loop 0) trains on the whole initial collection, without a
held-out set, for ``max_epochs`` (the authors' code: its loop 0 has no test set);
later loops hold out the oldest ``test_fraction`` and stop early on the thesis'
rule. Every fit appends to :attr:`Retraining.history` the elites' relative
reconstruction error ``||theta - f_D(f_E(theta))|| / ||theta||`` (median and mean)
before and after it, and the epochs it ran.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import torch

from ...manifold import TrainConfig, train
from ...seeding import seed_sequence
from .archive import AddStatus

__all__ = ["Retraining"]


class Retraining:
    """The manifold model of a run and its elites' reconstruction errors.

    Args:
        model: a :mod:`thesislib.manifold` model (``encode`` / ``decode`` / ``forward`` on tensors;
            ``fit(X)`` if it is fitted in closed form, else trained by :func:`~thesislib.manifold.train`).
        train_config: the optimiser, split and stopping rule (:class:`~thesislib.manifold.TrainConfig`).
        seed: the run seed; loop ``k``'s training draws its batches from ``(seed, "train", k)``.
    """

    def __init__(self, model: torch.nn.Module, train_config: TrainConfig, seed: int):
        self.model = model
        self.train_config = train_config
        self.seed = int(seed)
        self.errors = np.zeros(0)  # (size,) one per archive row
        self.history: list[dict] = []  # one row per fit (see the module docstring)
        self.dtype = next(itertools.chain(model.parameters(), model.buffers())).dtype  # float32 AE, float64 PCA

    def _tensor(self, X) -> torch.Tensor:
        return torch.as_tensor(np.asarray(X), dtype=self.dtype)

    def fit(self, archive, loop: int) -> None:
        """Fit the model on the archive's elites, then recompute every elite's error."""
        X = archive.params
        norms = np.maximum(np.linalg.norm(X, axis=1), 1e-12)
        before = self.reconstruction_errors(X) / norms
        epochs = 0
        if hasattr(self.model, "fit"):
            self.model.fit(X, allow_fewer=True)  # early collections may hold fewer policies than M
        else:
            epochs = train(self.model, X, self.loop_train_config(loop), order=archive.ids).epochs
        self.errors = self.reconstruction_errors(X)
        after = self.errors / norms
        self.history.append({"loop": int(loop), "elites": int(X.shape[0]), "epochs": int(epochs),
                             "relative_error_before_median": float(np.median(before)),
                             "relative_error_before_mean": float(before.mean()),
                             "relative_error_median": float(np.median(after)),
                             "relative_error_mean": float(after.mean())})

    def loop_train_config(self, loop: int) -> TrainConfig:
        """Loop ``loop``'s training: its own batch-order seed; no held-out set in loop 0 (the authors' code)."""
        seed = int(seed_sequence(self.seed, "train", str(loop)).generate_state(1)[0])
        return replace(self.train_config, seed=seed, **({"test_fraction": 0.0} if loop == 0 else {}))

    def reconstruct(self, X) -> np.ndarray:
        """``(B, P)`` reconstructions ``f_D(f_E(X))`` of ``X`` (B, P), float64."""
        with torch.no_grad():
            return self.model(self._tensor(X)).double().numpy()

    def reconstruction_errors(self, X) -> np.ndarray:
        """``(B,)`` L2 reconstruction errors of ``X`` (B, P)."""
        with torch.no_grad():
            x = self._tensor(X)
            return torch.linalg.norm(self.model(x) - x, dim=1).double().numpy()

    def latent_std(self, X) -> np.ndarray:
        """``(M,)`` spread of the codes of ``X`` (B, P) per latent dimension (PoMS-no-jacobian's scale)."""
        with torch.no_grad():
            return self.model.encode(self._tensor(X)).std(dim=0).numpy()

    def added(self, archive, children: np.ndarray, cells: np.ndarray, status: np.ndarray) -> None:
        """Errors of the batch's new and replacing elites (``status`` ``NEW`` or ``REPLACED``), in their
        archive rows."""
        entered = status != AddStatus.NOT_ADDED
        if not np.any(entered):
            return
        if archive.size > self.errors.size:
            self.errors = np.resize(self.errors, archive.size)
        changed = np.flatnonzero(entered)
        rows = np.array([archive.elite_at(int(cells[i])) for i in changed])
        self.errors[rows] = self.reconstruction_errors(children[changed])

    def state_dict(self) -> dict:
        """The errors (JSON-ready); the weights go through ``self.model.state_dict()``."""
        return {"errors": self.errors.tolist(), "history": self.history}

    def load_state_dict(self, state: dict) -> None:
        self.errors = np.array(state["errors"], dtype=np.float64)
        self.history = [dict(row) for row in state["history"]]
