"""Chapter 4's collection study: budgets per scale and runs that a process pool can share out.

:func:`run_collection` runs one MAP-Elites collection (one add condition, one
seed) and returns its archive and log; :func:`run_collections` runs many,
spread over an executor (each run is serial inside; runs are independent, so
the results do not depend on how they are spread).
"""

from __future__ import annotations

import concurrent.futures as cf
from dataclasses import dataclass

from .. import scale as _scale
from .archive import GridArchive
from .emitters import IsoEmitter
from .loop import IterationLog, MapElites

__all__ = ["CollectionBudget", "collection_budget", "run_collection", "run_collections", "SearchBudget",
           "search_budget", "search_config", "run_search", "run_searches", "process_pool", "TABLE_5_1"]


@dataclass(frozen=True)
class CollectionBudget:
    """Sizes of the add-condition study (thesis: 2000 initial policies, then 200 per iteration up to
    2e6 evaluations, 5 seeds; AE trained up to 1e4 epochs with lr 1e-5, latent 100 on the Kicker)."""

    n_init: int
    batch_size: int
    iterations: int
    seeds: int
    latent: int
    epochs: int
    lr: float
    grid_points: int

    @property
    def evaluations(self) -> int:
        return self.n_init + self.batch_size * self.iterations


_PRESETS = {
    "smoke": CollectionBudget(60, 30, 2, 1, 8, 20, 1e-3, 9),
    "book": CollectionBudget(1000, 200, 10, 2, 20, 300, 1e-3, 25),
    "full": CollectionBudget(2000, 200, 9990, 5, 100, 10_000, 1e-5, 41),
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
                    sigma: float = 0.1) -> dict[tuple[str, int], tuple[GridArchive, list[IterationLog]]]:
    """Run every (condition, seed) pair; ``executor`` (e.g. a process pool) runs them side by side."""
    jobs = [(env, c, s, budget, sigma) for c in conditions for s in seeds]
    results = map(_run, jobs) if executor is None else executor.map(_run, jobs)
    return {(job[1], job[2]): res for job, res in zip(jobs, results)}


#: Table 5.1: (latent dimension, Sigma_theta) per environment; hidden units 100 everywhere
TABLE_5_1 = {"walker": (50, 0.1), "walker-mixed": (100, 0.1), "kicker": (100, 0.01), "kicker-mixed": (50, 0.01),
             "striker2d": (50, 0.1), "panda": (50, 0.5)}


@dataclass(frozen=True)
class SearchBudget:
    """Sizes of chapter 5's comparisons (thesis: 2000 initial policies, 50 loops of 100 iterations x 200,
    about 1e6 evaluations per run, 5 seeds; latent sizes of Table 5.1; AE lr 1e-5)."""

    n_init: int
    batch_size: int
    iterations_per_loop: int
    loops: int
    seeds: int
    latent: int | None  # None: Table 5.1's value
    epochs: int
    lr: float

    @property
    def evaluations(self) -> int:
        return self.n_init + self.batch_size * self.iterations_per_loop * self.loops


_SEARCH = {
    "smoke": SearchBudget(40, 20, 2, 2, 2, 4, 5, 1e-3),
    "book": SearchBudget(600, 200, 5, 2, 2, 20, 150, 1e-3),
    "full": SearchBudget(2000, 200, 100, 50, 5, None, 10_000, 1e-5),
}


def search_budget(scale: str | None = None) -> SearchBudget:
    return _SEARCH[_scale.current() if scale is None else _scale.validate(scale)]


def search_config(env: str, method: str, seed: int, budget: SearchBudget, **overrides):
    """The :class:`~thesislib.qd.poms_loop.PomsConfig` of ``method`` on ``env`` at ``budget``."""
    from ..manifold import TrainConfig
    from .poms_loop import PomsConfig

    latent, sigma = TABLE_5_1.get(env, (50, 0.1))
    if method == "mape-iso":
        sigma = 0.1
    poms = method.startswith("poms")
    cfg = dict(
        env=env, latent=budget.latent or latent, sigma=sigma, n_init=budget.n_init, batch_size=budget.batch_size,
        iterations_per_loop=budget.iterations_per_loop, seed=seed,
        scaling="none" if method == "poms-no-jacobian" else "pinv", manifold="pca" if method == "poms-pca" else "ae-fc",
        operator="poms" if poms else method,
        train=TrainConfig(lr=budget.lr, max_epochs=budget.epochs, min_epochs=min(100, budget.epochs),
                          window=min(100, budget.epochs)),
    )
    cfg.update(overrides)
    return PomsConfig(**cfg)


def run_search(config, loops: int) -> dict:
    """One run of :class:`~thesislib.qd.poms_loop.PoMS` (any operator), summarised for plotting."""
    from .poms_loop import PoMS

    run = PoMS(config).run(loops)
    a = run.archive
    return {"method": config.method, "env": config.env, "seed": config.seed, "log": run.log,
            "cells": a.cells[: a.size].copy(), "values": a.values[: a.size].copy(),
            "fitness": a.fitness[: a.size].copy(), "timing": dict(run.timing), "n_cells": a.descriptor.n_cells,
            "mixing": config.mixing}


def _run_search(job):
    return run_search(*job)


def run_searches(jobs, executor: cf.Executor | None = None) -> list[dict]:
    """Run ``[(config, loops), ...]``, side by side on ``executor`` if given (results in job order).

    Runs train torch models: give a process pool the ``spawn`` start method (see :func:`process_pool`),
    since forking a process whose torch thread pool is already running can deadlock the children.
    """
    return list(map(_run_search, jobs) if executor is None else executor.map(_run_search, jobs))


def process_pool(workers: int = 2) -> cf.ProcessPoolExecutor:
    """A process pool that starts its workers with ``spawn`` (safe after torch has run in this process)."""
    import multiprocessing

    return cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
