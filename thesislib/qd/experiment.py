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
           "search_budget", "search_config", "run_search", "run_searches", "process_pool", "TABLE_5_1",
           "Chapter5Plan", "chapter5_plan", "chapter5_jobs", "CH5_MAIN_METHODS", "CH5_OTHER_MIXINGS"]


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
    "book": SearchBudget(600, 200, 5, 2, 3, 20, 150, 1e-3),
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


def run_search(config, loops: int, scale: str | None = None) -> dict:
    """One run of :class:`~thesislib.qd.poms_loop.PoMS` (any operator), summarised for plotting
    (:func:`thesislib.qd.runs.summarise`)."""
    from .poms_loop import PoMS
    from .runs import summarise

    return summarise(PoMS(config).run(loops), scale=scale)


CH5_MAIN_METHODS = ("poms", "mape-iso", "mape-isolinedd", "dde", "poms-pca", "poms-no-jacobian", "ps-uniform")
CH5_OTHER_MIXINGS = ("none", "fixed", "ucb", "improvement")


@dataclass(frozen=True)
class Chapter5Plan:
    """Which comparisons chapter 5 runs where (all with the scale's :class:`SearchBudget`).

    ``main_envs``: every method of :data:`CH5_MAIN_METHODS`, ``seeds`` seeds (Fig. 5.3);
    ``pair_envs``: PoMS and MAPE-Iso, seed 0 only; ``mixing_envs``: PoMS with each of
    :data:`CH5_OTHER_MIXINGS` (region-based is the main run), ``mixing_seeds`` seeds (Fig. 5.4);
    ``mixed_envs``: PoMS and PoMS-PCA on the mixed-scale variants, ``mixing_seeds`` seeds (Fig. 5.7).
    """

    main_envs: tuple[str, ...]
    pair_envs: tuple[str, ...]
    mixing_envs: tuple[str, ...]
    mixed_envs: tuple[str, ...]
    seeds: int
    mixing_seeds: int


_REDUCED = dict(main_envs=("kicker", "striker2d"), pair_envs=("walker", "panda"), mixing_envs=("striker2d",),
                mixed_envs=("kicker-mixed",), mixing_seeds=1)
_THESIS = dict(main_envs=("walker", "kicker", "striker2d", "panda"), pair_envs=(),
               mixing_envs=("walker", "kicker", "striker2d", "panda"), mixed_envs=("walker-mixed", "kicker-mixed"))


def chapter5_plan(scale: str | None = None, seeds: int | None = None) -> Chapter5Plan:
    """The comparisons of notebook 04 at ``scale``: the thesis' (every method and mixing on all four
    tasks, 5 seeds) at ``full``; at ``smoke`` and ``book`` all methods on Kicker and 2D-Striker only,
    PoMS vs MAPE-Iso on Walker and Panda with one seed, and the mixings on 2D-Striker with one seed.
    ``seeds`` overrides the number of seeds of the main comparison."""
    scale = _scale.current() if scale is None else _scale.validate(scale)
    budget = search_budget(scale)
    n = budget.seeds if seeds is None else int(seeds)
    if n < 1:
        raise ValueError(f"seeds must be a positive integer; got {seeds!r}")
    if scale == "full":
        return Chapter5Plan(**_THESIS, seeds=n, mixing_seeds=n)
    return Chapter5Plan(**_REDUCED, seeds=n)


def chapter5_jobs(budget: SearchBudget, plan: Chapter5Plan) -> list[tuple]:
    """The runs behind notebook 04, as ``[(PomsConfig, loops), ...]`` (also ``python -m thesislib chapter5``)."""
    L = budget.loops
    jobs = [(search_config(e, m, s, budget), L) for e in plan.main_envs for m in CH5_MAIN_METHODS
            for s in range(plan.seeds)]
    jobs += [(search_config(e, m, 0, budget), L) for e in plan.pair_envs for m in ("poms", "mape-iso")]
    jobs += [(search_config(e, "poms", s, budget, mixing=mx), L) for e in plan.mixing_envs for mx in CH5_OTHER_MIXINGS
             for s in range(plan.mixing_seeds)]
    jobs += [(search_config(e, m, s, budget), L) for e in plan.mixed_envs for m in ("poms", "poms-pca")
             for s in range(plan.mixing_seeds)]
    return jobs


def _run_search(job):
    return run_search(*job)


def run_searches(jobs, executor: cf.Executor | None = None) -> list[dict]:
    """Run ``[(config, loops), ...]``, side by side on ``executor`` if given (results in job order).

    Runs train torch models: give a process pool the ``spawn`` start method (see :func:`process_pool`),
    since forking a process whose torch thread pool is already running can deadlock the children.
    """
    return list(map(_run_search, jobs) if executor is None else executor.map(_run_search, jobs))


def process_pool(workers: int = 2) -> cf.Executor:
    """A process pool that starts its workers with ``spawn`` (safe after torch has run in this process),
    and that :func:`~thesislib.evaluate.evaluate` restarts if a worker dies (:class:`thesislib.pool.WorkerPool`).

    Runs set their own torch thread count while they run (``PomsConfig.torch_threads``, default 1):
    with one thread per core instead, two Kicker PoMS runs side by side on two cores spent 66 % of
    their time outside rollouts instead of 7-8 % and took 2.5x as long
    (``benchmarks/poms_time_split.py``)."""
    from ..pool import WorkerPool

    return WorkerPool(workers)
