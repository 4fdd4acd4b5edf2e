"""Mixing latent-space and parameter-space mutations (thesis §5.3.3.2).

Each strategy decides, for every selected parent, whether its child comes from
the latent space (``True``) or from a parameter-space mutation (``False``):

``none``         always latent
``fixed``        exactly half and half (Algorithm 3): the first ``n // 2`` parents (drawn
                 uniformly, so any half is a random half) in parameter space, the rest latent
``ucb``          a two-armed UCB1 bandit (:mod:`thesislib.qd.core.bandit`; Algorithm 4): the
                 whole batch latent (arm 0) or the whole batch in parameter space (arm 1),
                 rewarded by the share of the batch that found a new behaviour (an empty cell)
``improvement``  the whole batch latent if the previous iteration discovered a new behaviour
                 (filled an empty cell), else the whole batch in parameter space (thesis
                 Algorithm 5; a coin flip at the start)
``region``       latent where the parent's *squared* reconstruction error is below the
                 collection's mean squared error (Algorithm 6), that mean taken once per loop,
                 after the manifold learning phase (the text; also the authors' code); at least
                 one child of each kind (the authors' code: if no parent is above the threshold,
                 the first goes to parameter space; if all are, the last goes latent)

Every strategy reports its *mixing ratio*, the share of parameter-space children.
"""

from __future__ import annotations

import numpy as np

from .archive import AddStatus
from .bandit import UCB1

__all__ = ["MIXINGS", "UCB_ARMS", "Mixing"]

MIXINGS = ("none", "fixed", "ucb", "improvement", "region")
#: the ``ucb`` arms of Algorithm 4: latent fraction of the batch (arm 0 latent, arm 1 parameter space)
UCB_ARMS = np.array([1.0, 0.0])


class Mixing:
    """One mixing strategy with its own state (bandit, last improvement)."""

    def __init__(self, name: str):
        if name not in MIXINGS:
            raise ValueError(f"mixing {name!r} does not exist; allowed: {', '.join(MIXINGS)}")
        self.name = name
        self.bandit = UCB1(UCB_ARMS.size)
        self.arm: int | None = None
        #: ``improvement``: whether the last batch filled an empty cell (``None`` before the first batch)
        self.filled_new_cell: bool | None = None

    def decide(self, errors: np.ndarray, threshold: float, rng: np.random.Generator) -> np.ndarray:
        """``(n,)`` True for latent children, given the parents' *squared* reconstruction ``errors`` (n,)
        and ``threshold``, the collection's mean squared error (``region``)."""
        n = errors.shape[0]
        if self.name == "none":
            return np.ones(n, dtype=bool)
        if self.name == "fixed":
            return np.arange(n) >= n // 2
        if self.name == "ucb":
            self.arm = self.bandit.select()
            return np.full(n, bool(UCB_ARMS[self.arm]))
        if self.name == "improvement":
            if self.filled_new_cell is None:
                return np.full(n, bool(rng.random() < 0.5))
            return np.full(n, self.filled_new_cell)
        latent = errors < threshold  # region
        if n and latent.all():
            latent[0] = False
        elif n and not latent.any():
            latent[-1] = True
        return latent

    def update(self, latent: np.ndarray, status: np.ndarray) -> None:
        """Learn from a batch: ``latent`` (n,) the decisions, ``status`` (n,) the archive's answers."""
        if self.name == "ucb" and self.arm is not None:  # Algorithm 4: how many new behaviours the arm found
            self.bandit.update(self.arm, float((status == AddStatus.NEW).mean()) if status.size else 0.0)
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
