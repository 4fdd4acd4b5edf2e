"""Mixing latent-space and parameter-space mutations (thesis §5.3.3.2).

Each strategy decides, for every selected parent, whether its child comes from
the latent space (``True``) or from a parameter-space mutation (``False``):

``none``         always latent
``fixed``        a fair coin per parent (half / half)
``ucb``          a UCB1 bandit (:mod:`thesislib.qd.core.bandit`) over the latent fraction
                 {0, .25, .5, .75, 1}, rewarded by the share of the batch that entered the archive
``improvement``  the whole batch latent if the previous iteration discovered a new behaviour
                 (filled an empty cell), else the whole batch in parameter space (thesis
                 Algorithm 5; a coin flip at the start)
``region``       latent where the parent's reconstruction error is below the collection's mean
                 (PoMS's default): the autoencoder is trusted where it reconstructs well

Every strategy reports its *mixing ratio*, the share of parameter-space children.
"""

from __future__ import annotations

import numpy as np

from .archive import AddStatus
from .bandit import UCB1

__all__ = ["MIXINGS", "Mixing"]

MIXINGS = ("none", "fixed", "ucb", "improvement", "region")
_ARMS = np.array([0.0, 0.25, 0.5, 0.75, 1.0])


class Mixing:
    """One mixing strategy with its own state (bandit, last improvement)."""

    def __init__(self, name: str):
        if name not in MIXINGS:
            raise ValueError(f"mixing {name!r} does not exist; allowed: {', '.join(MIXINGS)}")
        self.name = name
        self.bandit = UCB1(_ARMS.size)
        self.arm: int | None = None
        #: ``improvement``: whether the last batch filled an empty cell (``None`` before the first batch)
        self.filled_new_cell: bool | None = None

    def decide(self, errors: np.ndarray, threshold: float, rng: np.random.Generator) -> np.ndarray:
        """``(n,)`` True for latent children, given the parents' reconstruction ``errors`` (n,)
        and the collection's mean error ``threshold``."""
        n = errors.shape[0]
        if self.name == "none":
            return np.ones(n, dtype=bool)
        if self.name == "fixed":
            return rng.random(n) < 0.5
        if self.name == "ucb":
            self.arm = self.bandit.select()
            return rng.random(n) < _ARMS[self.arm]
        if self.name == "improvement":
            if self.filled_new_cell is None:
                return np.full(n, bool(rng.random() < 0.5))
            return np.full(n, self.filled_new_cell)
        return errors < threshold  # region

    def update(self, latent: np.ndarray, status: np.ndarray) -> None:
        """Learn from a batch: ``latent`` (n,) the decisions, ``status`` (n,) the archive's answers."""
        improved = status > 0
        if self.name == "ucb" and self.arm is not None:
            self.bandit.update(self.arm, float(improved.mean()) if improved.size else 0.0)
        if self.name == "improvement":  # Algorithm 5: n_new = |C_t| - |C_{t-1}| > 0, whoever found it
            self.filled_new_cell = bool((status == AddStatus.NEW).any())

    def state_dict(self) -> dict:
        return {"name": self.name, "bandit": self.bandit.state_dict(), "arm": self.arm,
                "filled_new_cell": self.filled_new_cell}

    def load_state_dict(self, state: dict) -> None:
        if state["name"] != self.name:
            raise ValueError(f"mixing state is for {state['name']!r}, not {self.name!r}")
        self.bandit.load_state_dict(state["bandit"])
        self.arm = state["arm"]
        # "latent_improved": its name in checkpoints written before issue 20 (the same flag)
        self.filled_new_cell = state["filled_new_cell"] if "filled_new_cell" in state else state["latent_improved"]
