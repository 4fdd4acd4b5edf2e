"""Variation operators: pure functions from parents to children, apart from the emitters that use them.

Each takes ``(n, P)`` parents and the emitter's generator and returns ``(n, P)``
children; none keeps state. The emitters (:mod:`thesislib.qd.core.emitters`)
choose parents, combine operators and learn from the archive's answers.

=========================  ==========================================================
:func:`select_parents`     uniformly chosen elites (without replacement if there are enough)
:func:`iso`                MAPE-Iso: ``theta + N(0, sigma^2 I)``
:func:`iso_line`           Iso+LineDD (Vassiliades & Mouret 2018)
:func:`reconstructive_crossover`  DDE's ``(theta + f(theta)) / 2`` through an autoencoder ``f``
=========================  ==========================================================

The latent mutation of PoMS (eqs. 5.3-5.7) is an operator too, with a model:
:class:`thesislib.qd.core.latent.LatentMutation`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["select_parents", "iso", "iso_line", "reconstructive_crossover"]


def select_parents(archive, n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n,)`` storage rows of uniformly chosen elites of ``archive`` (without replacement if
    ``n <= size``, the authors' code)."""
    if archive.size == 0:
        raise ValueError("the archive is empty: initialise it before asking for offspring")
    return rng.choice(archive.size, size=int(n), replace=archive.size < n)


def iso(x: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Isotropic Gaussian children of ``x`` (n, P): ``x + sigma N(0, I)``."""
    return x + sigma * rng.standard_normal(x.shape)


def iso_line(x: np.ndarray, sigma_iso: float, sigma_line: float, rng: np.random.Generator) -> np.ndarray:
    """Iso+LineDD children of ``x`` (n, P): each parent is paired with another by a random cyclic
    shift (a derangement), ``x + N(0, sigma_iso^2 I) + N(0, sigma_line^2) (y - x)``."""
    n = x.shape[0]
    y = x[(np.arange(n) + rng.integers(1, n)) % n] if n > 1 else x
    return x + sigma_iso * rng.standard_normal(x.shape) + sigma_line * rng.standard_normal((n, 1)) * (y - x)


def reconstructive_crossover(x: np.ndarray, reconstruct) -> np.ndarray:
    """DDE's reconstructive crossover of ``x`` (n, P): ``(x + f(x)) / 2``, ``f = reconstruct``."""
    return 0.5 * (x + reconstruct(x))
