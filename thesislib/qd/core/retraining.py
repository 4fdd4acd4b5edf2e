"""Model retraining, the loop hook of PoMS and DDE (thesis Algorithm 2, lines 2 and 12).

:class:`Retraining` owns the manifold model (an autoencoder, or PCA as a torch
module) and the reconstruction error ``||theta - f_D(f_E(theta))||`` of every
elite, row-aligned with the archive. The MAP-Elites loop calls :meth:`fit` after
the initial batch and after every loop (the model continues from its previous
weights with a fresh optimiser; PCA is refitted in closed form), and
:meth:`added` after every batch, so that new and replacing elites get their own
error. The weights are checkpointed through :meth:`torch.nn.Module.state_dict`.

The first model (loop 0) trains on the whole initial collection, without a
held-out set, for ``max_epochs`` (the authors' code: its loop 0 has no test set);
later loops hold out ``test_fraction`` of it and stop early on the thesis'
rule. Every fit appends to :attr:`Retraining.history` the elites' relative
reconstruction error ``||theta - f_D(f_E(theta))|| / ||theta||`` (median and mean)
before and after it, and the epochs it ran.

Two choices of the bookkeeping, each a :class:`~thesislib.qd.methods.config.RunConfig`
field, so that the study of issue 39 can run PoMS with one of them as the authors'
code had it:

``held_out``     which elites are held out: ``replaced`` (default) the oldest by id, and a
                 replacement takes a new id, so the elites *replaced least recently*;
                 ``found`` the elites of the cells *found first* (the archive's row order:
                 a replaced elite keeps its row)
``bookkeeping``  ``book`` (default): train on the archive's elites; every new or
                 replacing elite gets its own error, and every fit recomputes all of them.
                 ``authors`` (the authors' code, which the thesis' figures were made with):
                 train on a *dataset* that gains, at each retraining, the elites of the
                 cells found since the last one, as they stand then (a later coin-flip
                 replacement never reaches it), held out oldest first; an elite's error is
                 computed when it enters the archive, 0 for a child that is a decoder
                 output (a latent child), and never refreshed (the initial elites get theirs
                 after the first fit). Region mixing then compares unsquared errors
                 (:class:`~thesislib.qd.core.emitters.LatentEmitter`, ``threshold="norm"``),
                 and the initial batch keeps each cell's first policy
                 (:class:`~thesislib.qd.core.loop.MapElites`' ``initial_add_condition``).
                 Within one loop the authors' dataset orders the new cells by their
                 descriptor; this one keeps the order they were found in.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import torch

from ...manifold import FitCheckpoint, TrainConfig, train
from ...seeding import seed_sequence
from .archive import AddStatus

__all__ = ["Retraining", "BOOKKEEPINGS", "HELD_OUT"]

#: the bookkeepings a run can keep (see the module docstring)
BOOKKEEPINGS = ("book", "authors")
#: which elites a retraining holds out (see the module docstring)
HELD_OUT = ("replaced", "found")


class Retraining:
    """The manifold model of a run and its elites' reconstruction errors.

    Args:
        model: a :mod:`thesislib.manifold` model (``encode`` / ``decode`` / ``forward`` on tensors;
            ``fit(X)`` if it is fitted in closed form, else trained by :func:`~thesislib.manifold.train`).
        train_config: the optimiser, split and stopping rule (:class:`~thesislib.manifold.TrainConfig`).
        seed: the run seed; loop ``k``'s training draws its batches from ``(seed, "train", k)``.
        bookkeeping: ``book`` or ``authors`` (the module docstring).
        held_out: ``replaced`` or ``found`` (the module docstring; ``authors`` bookkeeping holds out
            its dataset's oldest entries, the cells found first, whatever this says).
    """

    def __init__(self, model: torch.nn.Module, train_config: TrainConfig, seed: int, bookkeeping: str = "book",
                 held_out: str = "replaced"):
        if bookkeeping not in BOOKKEEPINGS:
            raise ValueError(f"bookkeeping must be one of {', '.join(BOOKKEEPINGS)}; got {bookkeeping!r}")
        if held_out not in HELD_OUT:
            raise ValueError(f"held_out must be one of {', '.join(HELD_OUT)}; got {held_out!r}")
        self.model = model
        self.train_config = train_config
        self.seed = int(seed)
        self.bookkeeping, self.held_out = bookkeeping, held_out
        self.errors = np.zeros(0)  # (size,) one per archive row
        #: ``authors`` bookkeeping: ``(N, P)`` the training dataset (see the module docstring)
        self.dataset: np.ndarray | None = None
        self.history: list[dict] = []  # one row per fit (see the module docstring)
        #: where a fit saves its state as it goes (a run's checkpoint folder sets it: a fit of hours that
        #: outlasts its process goes on from there; :class:`~thesislib.manifold.FitCheckpoint`), or ``None``
        self.fit_checkpoint: FitCheckpoint | None = None
        self.dtype = next(itertools.chain(model.parameters(), model.buffers())).dtype  # float32 AE, float64 PCA

    def _tensor(self, X) -> torch.Tensor:
        return torch.as_tensor(np.asarray(X), dtype=self.dtype)

    def training_set(self, archive) -> tuple[np.ndarray, np.ndarray | None]:
        """``(X (N, P), order (N,) or None)``: what a fit trains on, and the order whose first
        ``test_fraction`` is held out (``None``: the rows' order, oldest first). Under the ``authors``
        bookkeeping it first adds the cells found since the last call to the dataset."""
        if self.bookkeeping == "authors":
            known = 0 if self.dataset is None else self.dataset.shape[0]
            if self.dataset is None:
                self.dataset = np.zeros((0, archive.n_params))
            if archive.size > known:  # rows are cells in the order they were found
                self.dataset = np.concatenate([self.dataset, archive.params[known:]])
            return self.dataset, None
        return archive.params, (archive.ids if self.held_out == "replaced" else None)

    def fit(self, archive, loop: int) -> None:
        """Fit the model on the archive (its elites, or the ``authors`` dataset), then recompute every
        elite's error (under ``authors``: only at the first fit; the history records them all)."""
        X = archive.params
        norms = np.maximum(np.linalg.norm(X, axis=1), 1e-12)
        before = self.reconstruction_errors(X) / norms
        epochs = 0
        data, order = self.training_set(archive)
        if hasattr(self.model, "fit"):
            self.model.fit(data, allow_fewer=True)  # early collections may hold fewer policies than M
        else:
            epochs = train(self.model, data, self.loop_train_config(loop), order=order,
                           checkpoint=self.fit_checkpoint).epochs
        errors = self.reconstruction_errors(X)
        if self.bookkeeping == "book" or not self.history:
            self.errors = errors
        after = errors / norms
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

    def added(self, archive, children: np.ndarray, cells: np.ndarray, status: np.ndarray,
              decoded: np.ndarray | None = None) -> None:
        """Errors of the batch's new and replacing elites (``status`` ``NEW`` or ``REPLACED``), in their
        archive rows. ``decoded`` ``(B,)``: the children that are decoder outputs, whose error the
        ``authors`` bookkeeping stores as 0 (ignored by ``book``)."""
        entered = status != AddStatus.NOT_ADDED
        if not np.any(entered):
            return
        if archive.size > self.errors.size:
            self.errors = np.resize(self.errors, archive.size)
        changed = np.flatnonzero(entered)
        rows = np.array([archive.elite_at(int(cells[i])) for i in changed])
        errors = self.reconstruction_errors(children[changed])
        if self.bookkeeping == "authors" and decoded is not None:
            errors[np.asarray(decoded, dtype=bool)[changed]] = 0.0
        for row, e in zip(rows, errors):  # in batch order: a later child of a cell overwrites an earlier one
            self.errors[row] = e

    def state_dict(self) -> dict:
        """The errors (JSON-ready); the weights go through ``self.model.state_dict()``, the ``authors``
        dataset through :meth:`arrays`."""
        return {"errors": self.errors.tolist(), "history": self.history}

    def arrays(self) -> dict[str, np.ndarray]:
        """The state too large for JSON (a checkpoint stores it as ``.npz``): ``dataset (N, P)`` under
        the ``authors`` bookkeeping, nothing otherwise."""
        return {} if self.dataset is None else {"dataset": self.dataset}

    def load_arrays(self, arrays: dict) -> None:
        """Restore :meth:`arrays`' output."""
        if self.bookkeeping == "authors":
            if "dataset" not in arrays:
                raise KeyError("dataset (the authors' bookkeeping trains on it)")
            self.dataset = np.asarray(arrays["dataset"], dtype=np.float64)

    def load_state_dict(self, state: dict) -> None:
        self.errors = np.array(state["errors"], dtype=np.float64)
        self.history = [dict(row) for row in state["history"]]
