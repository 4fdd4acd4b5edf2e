"""The UCB1 bandit (Auer et al. 2002) that chooses among a few arms by their running mean reward.

Two parts of chapter 5 use it: DDE picks one of its nine operator mixtures per
iteration (Gaier et al. 2020) and the ``ucb`` mixing strategy picks the space of
the whole batch, latent or parameter space (thesis §5.3.3.2, Algorithm 4). Arm ``a`` is chosen by

    argmax_a  v_a + sqrt(2 ln(sum_b n_b) / n_a)

with ``n_a`` its pull count (started at 1, so every arm has a finite bonus from
the start) and ``v_a`` its mean reward (started at 0). Only the pulled arm learns.
"""

from __future__ import annotations

import numpy as np

__all__ = ["UCB1"]


class UCB1:
    """A UCB1 bandit over ``n_arms`` arms (see the module docstring)."""

    def __init__(self, n_arms: int):
        if int(n_arms) < 1:
            raise ValueError(f"n_arms must be a positive integer; got {n_arms!r}")
        self.counts = np.ones(int(n_arms))
        self.values = np.zeros(int(n_arms))

    @property
    def n_arms(self) -> int:
        return self.counts.size

    def select(self) -> int:
        """The arm with the highest upper confidence bound (the lowest index on ties)."""
        return int(np.argmax(self.values + np.sqrt(2 * np.log(self.counts.sum()) / self.counts)))

    def update(self, arm: int, reward: float) -> None:
        """Add one pull of ``arm`` with ``reward`` to its running mean."""
        self.counts[arm] += 1
        self.values[arm] += (float(reward) - self.values[arm]) / self.counts[arm]

    def state_dict(self) -> dict:
        return {"counts": self.counts.tolist(), "values": self.values.tolist()}

    def load_state_dict(self, state: dict) -> None:
        counts, values = np.array(state["counts"], dtype=float), np.array(state["values"], dtype=float)
        if counts.shape != (self.n_arms,) or values.shape != (self.n_arms,):
            raise ValueError(f"bandit state has {counts.size} arms, this bandit {self.n_arms}")
        self.counts, self.values = counts, values
