"""Emitters: parent selection and mutation, in the ask/tell style (Mouret & Clune 2015; pyribs).

An emitter's :meth:`ask` returns a batch of offspring ``(n, P)`` and the ids of
their parents ``(n,)``; evaluation is the caller's business. Parents are drawn
uniformly from the archive's elites, without replacement when there are
enough of them (the authors' code).
"""

from __future__ import annotations

import numpy as np

from .archive import GridArchive

__all__ = ["select_parents", "iso_line", "IsoEmitter", "IsoLineEmitter"]


def select_parents(archive: GridArchive, n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n,)`` storage rows of uniformly chosen elites (without replacement if ``n <= size``)."""
    if archive.size == 0:
        raise ValueError("the archive is empty: initialise it before asking for offspring")
    return rng.choice(archive.size, size=int(n), replace=archive.size < n)


def iso_line(x: np.ndarray, sigma_iso: float, sigma_line: float, rng: np.random.Generator) -> np.ndarray:
    """Iso+LineDD children of ``x`` (n, P): each parent is paired with another by a random cyclic
    shift (a derangement), ``x + N(0, sigma_iso^2 I) + N(0, sigma_line^2) (y - x)``."""
    n = x.shape[0]
    y = x[(np.arange(n) + rng.integers(1, n)) % n] if n > 1 else x
    return x + sigma_iso * rng.standard_normal(x.shape) + sigma_line * rng.standard_normal((n, 1)) * (y - x)


class IsoEmitter:
    """Isotropic Gaussian mutation, theta' = theta + N(0, sigma^2 I) (MAPE-Iso, sigma = 0.1)."""

    name = "iso"

    def __init__(self, sigma: float = 0.1):
        if not sigma > 0:
            raise ValueError(f"sigma must be positive; got {sigma!r}")
        self.sigma = float(sigma)

    def ask(self, archive: GridArchive, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        rows = select_parents(archive, n, rng)
        parents = archive.params[rows]
        return parents + self.sigma * rng.standard_normal(parents.shape), archive.ids[rows].copy()


class IsoLineEmitter:
    """Iso+LineDD (Vassiliades & Mouret 2018): theta' = x + N(0, s_iso^2 I) + N(0, s_line^2) (y - x).

    Each parent ``x`` is paired with another elite ``y`` by a random derangement of
    the selected parents; the line noise is one scalar per child.
    """

    name = "iso-line-dd"

    def __init__(self, sigma_iso: float = 0.01, sigma_line: float = 0.2):
        if not (sigma_iso > 0 and sigma_line >= 0):
            raise ValueError(f"sigma_iso must be positive and sigma_line non-negative; got {sigma_iso}, {sigma_line}")
        self.sigma_iso, self.sigma_line = float(sigma_iso), float(sigma_line)

    def ask(self, archive: GridArchive, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        rows = select_parents(archive, n, rng)
        return iso_line(archive.params[rows], self.sigma_iso, self.sigma_line, rng), archive.ids[rows].copy()
