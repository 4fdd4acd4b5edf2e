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

__all__ = ["MIXINGS", "UCB_ARMS", "Mixing", "NoMixing", "FixedMixing", "UCBMixing", "ImprovementMixing",
           "RegionMixing", "MIXING_CLASSES", "make_mixing"]

#: the ``ucb`` arms of Algorithm 4: latent fraction of the batch (arm 0 latent, arm 1 parameter space)
UCB_ARMS = np.array([1.0, 0.0])


class Mixing:
    """A mixing strategy: :meth:`decide` which children are latent, :meth:`update` from the archive's
    answers; each subclass holds only its own state (a bandit, the last improvement), which
    :meth:`state_dict` gives. Subclasses are registered by their ``name`` (:data:`MIXING_CLASSES`)."""

    name = "mixing"
    #: whether :meth:`decide` reads the parents' reconstruction errors and the loop's threshold
    uses_errors = False

    def decide(self, errors: np.ndarray, threshold: float, rng: np.random.Generator) -> np.ndarray:
        """``(n,)`` True for latent children, given the parents' *squared* reconstruction ``errors`` (n,)
        and ``threshold``, the collection's mean squared error (read by ``region`` only)."""
        raise NotImplementedError

    def update(self, latent: np.ndarray, status: np.ndarray) -> None:
        """Learn from a batch: ``latent`` (n,) the decisions, ``status`` (n,) the archive's answers
        (a strategy without state learns nothing)."""

    def state_dict(self) -> dict:
        return {"name": self.name}

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict`'s output (also a checkpoint of before issue 42, which stored every
        strategy's fields whatever the strategy)."""
        if state["name"] != self.name:
            raise ValueError(f"mixing state is for {state['name']!r}, not {self.name!r}")


class NoMixing(Mixing):
    """``none``: every child latent."""

    name = "none"

    def decide(self, errors, threshold, rng):
        return np.ones(errors.shape[0], dtype=bool)


class FixedMixing(Mixing):
    """``fixed`` (Algorithm 3): the first ``n // 2`` parents (drawn uniformly: a random half) in parameter
    space, the rest latent."""

    name = "fixed"

    def decide(self, errors, threshold, rng):
        n = errors.shape[0]
        return np.arange(n) >= n // 2


class UCBMixing(Mixing):
    """``ucb`` (Algorithm 4): a two-armed UCB1 bandit, the whole batch latent (arm 0) or in parameter space
    (arm 1), rewarded by the share of the batch that filled an empty cell."""

    name = "ucb"

    def __init__(self):
        self.bandit = UCB1(UCB_ARMS.size)
        self.arm: int | None = None

    def decide(self, errors, threshold, rng):
        self.arm = self.bandit.select()
        return np.full(errors.shape[0], bool(UCB_ARMS[self.arm]))

    def update(self, latent, status):
        if self.arm is not None:  # Algorithm 4: how many new behaviours the arm found
            self.bandit.update(self.arm, float((status == AddStatus.NEW).mean()) if status.size else 0.0)

    def state_dict(self) -> dict:
        return {"name": self.name, "bandit": self.bandit.state_dict(), "arm": self.arm}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.bandit.load_state_dict(state["bandit"])
        self.arm = state["arm"]


class ImprovementMixing(Mixing):
    """``improvement`` (Algorithm 5): the whole batch latent if the previous iteration filled an empty
    cell, whoever found it, else the whole batch in parameter space (a coin flip at the start)."""

    name = "improvement"

    def __init__(self):
        #: whether the last batch filled an empty cell (``None`` before the first batch)
        self.filled_new_cell: bool | None = None

    def decide(self, errors, threshold, rng):
        if self.filled_new_cell is None:
            return np.full(errors.shape[0], bool(rng.random() < 0.5))
        return np.full(errors.shape[0], self.filled_new_cell)

    def update(self, latent, status):  # n_new = |C_t| - |C_{t-1}| > 0
        self.filled_new_cell = bool((status == AddStatus.NEW).any())

    def state_dict(self) -> dict:
        return {"name": self.name, "filled_new_cell": self.filled_new_cell}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        # "latent_improved": its name in checkpoints written before issue 20 (the same flag)
        self.filled_new_cell = state["filled_new_cell"] if "filled_new_cell" in state else state["latent_improved"]


class RegionMixing(Mixing):
    """``region`` (Algorithm 6): latent where the parent's squared reconstruction error is below the
    loop's threshold; at least one child of each kind (the authors' code: if no parent is above the
    threshold the first goes to parameter space, if all are the last goes latent)."""

    name = "region"
    uses_errors = True

    def decide(self, errors, threshold, rng):
        n = errors.shape[0]
        latent = errors < threshold
        if n and latent.all():
            latent[0] = False
        elif n and not latent.any():
            latent[-1] = True
        return latent


#: every mixing strategy by name, in the order the thesis introduces them
MIXING_CLASSES: dict[str, type[Mixing]] = {c.name: c for c in (NoMixing, FixedMixing, UCBMixing, ImprovementMixing,
                                                              RegionMixing)}
MIXINGS = tuple(MIXING_CLASSES)


def make_mixing(name: str) -> Mixing:
    """A new strategy ``name`` (one of :data:`MIXINGS`), with its state at the start of a run."""
    if name not in MIXING_CLASSES:
        raise ValueError(f"mixing {name!r} does not exist; allowed: {', '.join(MIXINGS)}")
    return MIXING_CLASSES[name]()
