"""Chapter 5's plan: the budgets per scale, the comparisons, and the runs behind notebook 04.

:func:`run_config` gives the :class:`~thesislib.qd.config.RunConfig` of a method
on an environment at a budget; :func:`chapter5_jobs` lists every run of the
chapter (also ``python -m thesislib chapter5``); :func:`run_searches` runs them,
side by side on an executor if given.
"""

from __future__ import annotations

import concurrent.futures as cf
from dataclasses import dataclass

from .. import scale as _scale
from ..manifold import TrainConfig
from .config import RunConfig
from .methods import METHODS

__all__ = ["SearchBudget", "search_budget", "run_config", "run_search", "run_searches", "Chapter5Plan",
           "chapter5_plan", "chapter5_jobs", "CH5_MAIN_METHODS", "CH5_OTHER_MIXINGS"]


@dataclass(frozen=True)
class SearchBudget:
    """Sizes of chapter 5's comparisons (thesis: 2000 initial policies, 50 loops of 100 iterations x 200,
    about 1e6 evaluations per run, 5 seeds; latent sizes of Table 5.1; AE lr 1e-5)."""

    n_init: int  # initial random policies
    batch_size: int  # offspring per iteration
    iterations_per_loop: int  # iterations between two retrainings
    loops: int  # loops per run
    seeds: int  # seeds of the main comparison
    latent: int | None  # latent size; None: Table 5.1's
    epochs: int  # training epochs per retraining (at most)
    lr: float  # the AE's learning rate

    @property
    def evaluations(self) -> int:
        return self.n_init + self.batch_size * self.iterations_per_loop * self.loops


_SEARCH = {
    "smoke": SearchBudget(n_init=40, batch_size=20, iterations_per_loop=2, loops=2, seeds=2, latent=4, epochs=5,
                          lr=1e-3),
    "book": SearchBudget(n_init=600, batch_size=200, iterations_per_loop=5, loops=2, seeds=3, latent=20, epochs=150,
                         lr=1e-3),
    "full": SearchBudget(n_init=2000, batch_size=200, iterations_per_loop=100, loops=50, seeds=5, latent=None,
                         epochs=10_000, lr=1e-5),
}


def search_budget(scale: str | None = None) -> SearchBudget:
    return _SEARCH[_scale.current() if scale is None else _scale.validate(scale)]


def run_config(env: str, method: str, seed: int, budget: SearchBudget, **overrides) -> RunConfig:
    """The :class:`~thesislib.qd.config.RunConfig` of ``method`` on ``env`` at ``budget``; ``overrides``
    are RunConfig fields (``None`` values are ignored, so a command line can pass its unset options)."""
    cfg = dict(env=env, method=method, seed=seed, n_init=budget.n_init, batch_size=budget.batch_size,
               iterations_per_loop=budget.iterations_per_loop,
               train=TrainConfig(lr=budget.lr, max_epochs=budget.epochs, min_epochs=min(100, budget.epochs),
                                 window=min(100, budget.epochs)))
    if method in METHODS and METHODS[method].uses_model:  # an unknown name is RunConfig's error to report
        cfg["latent"] = budget.latent
    cfg.update({k: v for k, v in overrides.items() if v is not None})
    return RunConfig(**cfg)


def run_search(config: RunConfig, loops: int, scale: str | None = None) -> dict:
    """One run of ``config``, summarised for plotting (:func:`thesislib.qd.runs.summarise`)."""
    from .loop import MapElites
    from .runs import summarise

    return summarise(MapElites.from_config(config).run_loops(loops), scale=scale)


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


def chapter5_jobs(budget: SearchBudget, plan: Chapter5Plan) -> list[tuple[RunConfig, int]]:
    """The runs behind notebook 04, as ``[(RunConfig, loops), ...]`` (also ``python -m thesislib chapter5``)."""
    L = budget.loops
    jobs = [(run_config(e, m, s, budget), L) for e in plan.main_envs for m in CH5_MAIN_METHODS
            for s in range(plan.seeds)]
    jobs += [(run_config(e, m, 0, budget), L) for e in plan.pair_envs for m in ("poms", "mape-iso")]
    jobs += [(run_config(e, "poms", s, budget, mixing=mx), L) for e in plan.mixing_envs for mx in CH5_OTHER_MIXINGS
             for s in range(plan.mixing_seeds)]
    jobs += [(run_config(e, m, s, budget), L) for e in plan.mixed_envs for m in ("poms", "poms-pca")
             for s in range(plan.mixing_seeds)]
    return jobs


def _run_search(job):
    return run_search(*job)


def run_searches(jobs, executor: cf.Executor | None = None) -> list[dict]:
    """Run ``[(config, loops), ...]``, side by side on ``executor`` if given (results in job order).

    Runs train torch models: give a process pool the ``spawn`` start method
    (:func:`thesislib.pool.process_pool`), since forking a process whose torch thread pool is
    already running can deadlock the children.
    """
    return list(map(_run_search, jobs) if executor is None else executor.map(_run_search, jobs))
