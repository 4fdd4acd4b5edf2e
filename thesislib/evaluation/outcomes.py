"""What an evaluation returns: one policy's :class:`Evaluation`, a batch's :class:`EvaluationBatch`.

Both are plain data, shared by every engine and executor: :mod:`thesislib.evaluation.rollout`
makes them in the worker, :func:`thesislib.evaluation.evaluate` gathers them in
input order. A failed evaluation (:func:`failed`) has cell -1, NaN descriptor and
fitness, and its reason.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

__all__ = ["Evaluation", "EvaluationBatch", "failed"]


@dataclass(frozen=True)
class Evaluation:
    """One policy's episode.

    Attributes:
        cell: archive cell index (-1 for a failed evaluation).
        descriptor: ``(k,)`` continuous behaviour values (NaN if failed).
        fitness: energy fitness ``-sum |qdd|`` (NaN if failed).
        length: episode length in steps.
        ok: the episode ran to its end.
        reason: why it failed, or ``None``.
        trace: ``(t, 2)`` every 5th position of the environment's trace point (``(0, 2)`` when
            not asked for, or failed).
    """

    cell: int
    descriptor: np.ndarray
    fitness: float
    length: int
    ok: bool
    reason: str | None
    trace: np.ndarray

    def same_as(self, other: "Evaluation") -> bool:
        """Exact equality of every field (for determinism checks)."""
        return (self.cell == other.cell and self.length == other.length and self.ok == other.ok
                and self.reason == other.reason
                and np.array_equal(self.descriptor, other.descriptor, equal_nan=True)
                and (self.fitness == other.fitness or (np.isnan(self.fitness) and np.isnan(other.fitness)))
                and np.array_equal(self.trace, other.trace))


@dataclass
class EvaluationBatch:
    """The evaluations of a batch, in input order, with array views for the archive."""

    env: str
    items: list[Evaluation]
    #: times the process pool lost a worker and was restarted during this batch (see :mod:`thesislib.evaluation.pool`)
    restarts: int = 0

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i) -> Evaluation:
        return self.items[i]

    @property
    def cells(self) -> np.ndarray:
        """``(B,)`` cell indices (-1 for failed evaluations)."""
        return np.array([e.cell for e in self.items], dtype=np.int64)

    @property
    def descriptors(self) -> np.ndarray:
        """``(B, k)`` behaviour values."""
        return np.stack([e.descriptor for e in self.items])

    @property
    def fitness(self) -> np.ndarray:
        return np.array([e.fitness for e in self.items])

    @property
    def lengths(self) -> np.ndarray:
        return np.array([e.length for e in self.items], dtype=np.int64)

    @property
    def ok(self) -> np.ndarray:
        return np.array([e.ok for e in self.items], dtype=bool)

    @property
    def n_failed(self) -> int:
        return int((~self.ok).sum())

    @property
    def failure_reasons(self) -> Counter:
        return Counter(e.reason for e in self.items if not e.ok)


def failed(reason: str, k: int) -> Evaluation:
    """A failed evaluation with its ``reason``, for a descriptor of ``k`` values."""
    return Evaluation(-1, np.full(k, np.nan), float("nan"), 0, False, reason, np.zeros((0, 2)))
