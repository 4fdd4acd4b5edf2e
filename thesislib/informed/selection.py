"""Selecting the next trial: the SIDF (eq. 3.3), argmax or sampling, and the stopping rule."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["normalise", "select_next", "StoppingRule"]


def normalise(scores: np.ndarray) -> np.ndarray:
    """``scores / max(scores)`` (an improper density with maximum 1); all zeros stay zeros."""
    top = float(np.max(scores)) if scores.size else 0.0
    return scores / top if top > 0 else np.zeros_like(scores)


def select_next(scores: np.ndarray, explored: np.ndarray, rng: np.random.Generator, mode: str = "argmax") -> int | None:
    """Index of the next trial among unexplored points, or ``None`` if all are explored.

    Args:
        scores: ``(m,)`` selection density (SIDF or a baseline's score).
        explored: ``(m,)`` boolean mask of points already tried (never revisited).
        mode: ``"argmax"`` (ties broken uniformly by ``rng``) or ``"sample"``
            (draw proportionally to the scores; uniformly if they are all zero).
    """
    free = np.flatnonzero(~explored)
    if free.size == 0:
        return None
    s = scores[free]
    if mode == "argmax":
        top = s.max()
        best = free[s >= top - 1e-12 * max(abs(top), 1e-300)]
        return int(rng.choice(best))
    if mode == "sample":
        s = np.clip(s, 0.0, None)
        total = s.sum()
        return int(rng.choice(free, p=s / total)) if total > 0 else int(rng.choice(free))
    raise ValueError(f"mode must be 'argmax' or 'sample'; got {mode!r}")


@dataclass
class StoppingRule:
    """Stop when the mean model uncertainty is below ``threshold`` and each of the last
    ``window`` updates improved it by less than ``min_improvement`` (relative), thesis §3.3.2/§3.4.2."""

    threshold: float = 0.1
    window: int = 5
    min_improvement: float = 0.005
    history: list = field(default_factory=list)

    def update(self, mean_uncertainty: float) -> bool:
        """Record the mean uncertainty after a trial; ``True`` when the rule says stop."""
        self.history.append(float(mean_uncertainty))
        h = self.history
        if len(h) <= self.window or h[-1] >= self.threshold:
            return False
        recent = np.asarray(h[-self.window - 1 :])
        gains = (recent[:-1] - recent[1:]) / np.maximum(recent[:-1], 1e-300)
        return bool(np.all(gains < self.min_improvement))
