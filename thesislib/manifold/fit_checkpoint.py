"""A fit that outlasts its process resumes where it stopped (issue 41).

At the thesis' training (lr 1e-5, up to 2 x 10^4 epochs) on a collection of
thousands of policies, one fit of the autoencoder can take hours: longer than
a session of the machine running it, so a run that checkpoints only after each
loop would start that fit again every time, and never finish it.
:func:`~thesislib.manifold.train` given a :class:`FitCheckpoint` saves its state
every ``every_seconds`` of wall time, between two epochs, into one file
(``<folder>/<name>.pt``): the model's and the optimiser's state, the batch
generator's and torch's global generator's states (the VAE draws its noise
from the latter), the losses so far and the next epoch. A fit started again
on the same data, configuration and starting weights (the file names them by
a digest) loads it and goes on: its result is the one the fit would have
given without the interruption, bit for bit (``tests/manifold/test_fit_resume.py``).

Saving reads the state and changes none of it, so a fit with a checkpoint
gives the same numbers as one without. The file is written atomically
(:func:`thesislib.files.atomic_write`) and removed when the fit ends. One
that cannot be read (damaged, of an older layout) is reported in one line
and the fit starts from its first epoch: the same result, later. It is read
with ``torch.load(weights_only=True)``: tensors, numbers, strings, lists and
dicts only, nothing unpickled.
"""

from __future__ import annotations

import hashlib
import json
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from ..files import atomic_write, one_line

__all__ = ["FitCheckpoint", "FIT_LAYOUT"]

#: the layout of a fit's file this thesislib writes and reads
FIT_LAYOUT = 1


@dataclass
class FitCheckpoint:
    """Where a fit saves its state (``folder / f"{name}.pt"``) and how often (``every_seconds`` of wall
    time, checked after each epoch; 0: after every epoch)."""

    folder: Path
    every_seconds: float = 600.0
    name: str = "fit"
    _last: float = field(default_factory=time.monotonic, init=False, repr=False)

    def __post_init__(self):
        self.folder = Path(self.folder)
        if not self.every_seconds >= 0:
            raise ValueError(f"every_seconds must be a non-negative number; got {self.every_seconds!r}")

    @property
    def path(self) -> Path:
        return self.folder / f"{self.name}.pt"

    @staticmethod
    def key(model: torch.nn.Module, X: np.ndarray, config) -> str:
        """The digest of what decides a fit: the training data ``X`` (N, P) in its training order, the
        training configuration (a dataclass) and the model's starting weights."""
        h = hashlib.sha256()
        X = np.ascontiguousarray(X)
        h.update(json.dumps([str(X.dtype), list(X.shape), asdict(config)], sort_keys=True).encode())
        h.update(X.tobytes())
        for name, tensor in model.state_dict().items():
            h.update(name.encode())
            h.update(tensor.detach().cpu().contiguous().numpy().tobytes())
        return h.hexdigest()

    def start(self) -> None:
        """Start the clock of :meth:`due` (at the fit's first epoch)."""
        self._last = time.monotonic()

    def due(self) -> bool:
        """Whether ``every_seconds`` have passed since the last save (or the start)."""
        return time.monotonic() - self._last >= self.every_seconds

    def save(self, state: dict) -> None:
        """Write ``state`` (tensors, numbers, strings, lists, dicts) atomically into :attr:`path`."""
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write(self.path, lambda tmp: torch.save({"layout": FIT_LAYOUT, **state}, tmp), ".pt")
        self._last = time.monotonic()

    def load(self, key: str) -> dict | None:
        """The state saved for the fit ``key`` names, or ``None``: no file, or one of another fit (other
        data, configuration or starting weights: it is left to be overwritten), or one that cannot be read
        (a warning names it)."""
        if not self.path.exists():
            return None
        try:
            state = torch.load(self.path, weights_only=True)
            if not isinstance(state, dict) or state.get("layout") != FIT_LAYOUT:
                raise ValueError(f"not a fit state of layout {FIT_LAYOUT}")
        except Exception as err:  # a damaged file, a foreign pickle, another layout
            warnings.warn(f"{self.path} cannot be read ({one_line(err)}); the fit starts from its first epoch",
                          RuntimeWarning, stacklevel=2)
            return None
        return state if state.get("key") == key else None

    def clear(self) -> None:
        """Remove the file (the fit has ended)."""
        self.path.unlink(missing_ok=True)
