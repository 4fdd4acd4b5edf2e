"""Chapter 4's collection study: budgets per scale and runs that a process pool can share out.

:func:`run_collection` runs one MAP-Elites collection (one add condition, one
seed) and returns its archive and log; :func:`run_collections` runs many,
spread over an executor (each run is serial inside; runs are independent, so
the results do not depend on how they are spread).
"""

from __future__ import annotations

import concurrent.futures as cf
from dataclasses import dataclass

from ... import scale as _scale
from ..core.archive import GridArchive
from ..core.emitters import IsoEmitter
from ..core.loop import LogEntry, MapElites

__all__ = ["CollectionBudget", "collection_budget", "run_collection", "run_collections"]


@dataclass(frozen=True)
class CollectionBudget:
    """Sizes of the add-condition study (thesis: 2000 initial policies, then 200 per iteration up to
    2e6 evaluations, 5 seeds; AE trained up to 1e4 epochs with lr 1e-5, latent 100 on the Kicker)."""

    n_init: int  # initial random policies
    batch_size: int  # offspring per iteration
    iterations: int  # MAP-Elites iterations after the initial batch
    seeds: int  # runs per add condition
    latent: int  # latent size of the autoencoders trained on the collections
    epochs: int  # their training epochs (at most)
    lr: float  # their learning rate
    grid_points: int  # latent grid points per axis of the transformation maps

    @property
    def evaluations(self) -> int:
        return self.n_init + self.batch_size * self.iterations


_PRESETS = {
    "smoke": CollectionBudget(n_init=60, batch_size=30, iterations=2, seeds=1, latent=8, epochs=20, lr=1e-3,
                              grid_points=9),
    "book": CollectionBudget(n_init=1000, batch_size=200, iterations=10, seeds=2, latent=20, epochs=300, lr=1e-3,
                             grid_points=25),
    "full": CollectionBudget(n_init=2000, batch_size=200, iterations=9990, seeds=5, latent=100, epochs=10_000,
                             lr=1e-5, grid_points=41),
}


def collection_budget(scale: str | None = None) -> CollectionBudget:
    return _PRESETS[_scale.current() if scale is None else _scale.validate(scale)]


def run_collection(env: str, condition: str, seed: int, budget: CollectionBudget, sigma: float = 0.1):
    """One MAP-Elites run with MAPE-Iso mutation; returns ``(archive, log)``."""
    me = MapElites(env, IsoEmitter(sigma), condition, batch_size=budget.batch_size, n_init=budget.n_init, seed=seed)
    me.run(budget.iterations)
    return me.archive, me.log


def _run(args):
    return run_collection(*args)


def run_collections(env: str, conditions, seeds, budget: CollectionBudget, executor: cf.Executor | None = None,
                    sigma: float = 0.1) -> dict[tuple[str, int], tuple[GridArchive, list[LogEntry]]]:
    """Run every (condition, seed) pair; ``executor`` (e.g. a process pool) runs them side by side."""
    jobs = [(env, c, s, budget, sigma) for c in conditions for s in seeds]
    results = map(_run, jobs) if executor is None else executor.map(_run, jobs)
    return {(job[1], job[2]): res for job, res in zip(jobs, results)}
