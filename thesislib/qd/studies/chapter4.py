"""Chapter 4's collection study: budgets per scale, the plan of its studies, and runs that a pool can share out.

:func:`run_collection` runs one MAP-Elites collection (one add condition, one
seed) and returns its archive and log; :func:`run_collections` runs many,
spread over an executor (each run is serial inside; runs are independent, so
the results do not depend on how they are spread). A collection is the core
loop's MAPE-Iso run (:func:`collection_config`: a
:class:`~thesislib.qd.methods.config.RunConfig` with the add condition), so the
command line runs the same collections with a checkpoint every
``checkpoint_every`` iterations (the archive does not depend on where a run is
cut into loops).

:func:`chapter4_plan` lists the chapter's studies at a scale, and
:func:`chapter4_jobs` / :func:`model_jobs` their collections and the
autoencoder studies run on finished collections (``python -m thesislib chapter4``).
"""

from __future__ import annotations

import concurrent.futures as cf
from dataclasses import dataclass, replace

from ... import scale as _scale
from ...manifold import TrainConfig
from ..core.archive import ADD_CONDITIONS, GridArchive
from ..core.emitters import IsoEmitter
from ..core.loop import LogEntry, MapElites
from ..io.runs import run_name
from ..methods.build import Run
from ..methods.config import RunConfig
from .plans import check_budget_factor, chosen_names, study_named

__all__ = ["CollectionBudget", "collection_budget", "collection_config", "collection_run", "run_collection",
           "run_collections", "CH4_ENV", "CH4_MODELS", "CH4_STUDIED", "Chapter4Study", "Chapter4Plan", "chapter4_plan",
           "select4", "chapter4_jobs", "study_jobs", "study_folder", "model_jobs", "train_config",
           "collection_finished"]

#: the task of chapter 4: the original Bipedal-Kicker, raw positions as observations (what §5.4.1
#: later calls the mixed-scale Kicker; chapter 4 ran before the rescaled task existed)
CH4_ENV = "kicker-mixed"
#: the autoencoders chapter 4 compares (§4.4)
CH4_MODELS = ("ae-fc", "ae-cnn", "vae", "ae-lipschitz")
#: the collections the thesis trains them on (Figs. 4.5-4.7)
CH4_STUDIED = ("neighbour-different", "timing-last", "random")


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


def collection_config(env: str, condition: str, seed: int, budget: CollectionBudget, sigma: float = 0.1,
                      checkpoint_every: int | None = None) -> RunConfig:
    """The core loop's configuration of one collection: MAPE-Iso (theta + N(0, sigma^2 I)) with the add
    condition ``condition``; one loop of ``checkpoint_every`` iterations between checkpoints (default:
    the whole run in one loop)."""
    every = budget.iterations if checkpoint_every is None else int(checkpoint_every)
    if every < 1 or budget.iterations % every:
        raise ValueError(f"checkpoint_every must divide the {budget.iterations} iterations; got {checkpoint_every!r}")
    return RunConfig(env=env, method="mape-iso", seed=seed, sigma=sigma, add_condition=condition,
                     n_init=budget.n_init, batch_size=budget.batch_size, iterations_per_loop=every)


def collection_run(config: RunConfig, executor=None) -> Run:
    """The run of a collection's ``config`` (:func:`collection_config`), with chapter 4's random streams
    (named by the add condition, as they were before the command line existed; a run built by
    :func:`~thesislib.qd.methods.build.make_run` names them by the method). A checkpoint stores the
    streams' states, so a resumed collection continues them whichever way it was built."""
    if config.method != "mape-iso":
        raise ValueError(f"a chapter-4 collection is a mape-iso run; got method {config.method!r}")
    return Run(config, IsoEmitter(config.sigma), init="uniform", executor=executor)


def run_collection(env: str, condition: str, seed: int, budget: CollectionBudget, sigma: float = 0.1):
    """One MAP-Elites run with MAPE-Iso mutation; returns ``(archive, log)``."""
    run = collection_run(collection_config(env, condition, seed, budget, sigma)).run_loops(1)
    return run.archive, run.log


def _run(args):
    return run_collection(*args)


def run_collections(env: str, conditions, seeds, budget: CollectionBudget, executor: cf.Executor | None = None,
                    sigma: float = 0.1) -> dict[tuple[str, int], tuple[GridArchive, list[LogEntry]]]:
    """Run every (condition, seed) pair; ``executor`` (e.g. a process pool) runs them side by side."""
    jobs = [(env, c, s, budget, sigma) for c in conditions for s in seeds]
    results = map(_run, jobs) if executor is None else executor.map(_run, jobs)
    return {(job[1], job[2]): res for job, res in zip(jobs, results)}


# -- the plan behind ``python -m thesislib chapter4`` ------------------------------


def train_config(budget: CollectionBudget) -> TrainConfig:
    """The autoencoders' training at ``budget``: Adam, batch 64, the oldest 30 % held out, the slope
    stopping rule (the thesis' §4.4.1), with the budget's learning rate and epoch cap."""
    return TrainConfig(lr=budget.lr, max_epochs=budget.epochs, min_epochs=min(100, budget.epochs),
                       window=min(100, budget.epochs), seed=0)


@dataclass(frozen=True)
class Chapter4Study:
    """Collections of every add condition in ``conditions`` on ``env``, ``seeds`` seeds each, at
    ``budget``, checkpointed every ``checkpoint_every`` iterations; then each of ``models`` trained on
    the collections of ``studied`` (every seed). With ``stop_size``, a collection stops at the first
    checkpoint where it holds at least that many elites (``budget`` is then the most it may spend)."""

    name: str
    env: str
    conditions: tuple[str, ...]
    seeds: int
    budget: CollectionBudget
    checkpoint_every: int
    models: tuple[str, ...] = CH4_MODELS
    studied: tuple[str, ...] = CH4_STUDIED
    stop_size: int | None = None

    @property
    def collections(self) -> int:
        return len(self.conditions) * self.seeds

    @property
    def evaluations(self) -> int:
        return self.collections * self.budget.evaluations


@dataclass(frozen=True)
class Chapter4Plan:
    scale: str
    studies: tuple[Chapter4Study, ...]

    def study(self, name: str) -> Chapter4Study:
        return study_named(self.studies, name, 4)


#: the committed study (issue 24): every add condition, 3 seeds, collections 14x the book's budget (41,000
#: evaluations: a few hundred elites each on the original Kicker, which fills slowly: the first such
#: collection held 337 elites after 61,000). 1,000 elites take about 300,000 evaluations per collection;
#: ``--budget-factor 8`` continues the same checkpoints to 321,000.
_LARGE = CollectionBudget(n_init=1000, batch_size=200, iterations=200, seeds=3, latent=20, epochs=300, lr=1e-3,
                          grid_points=25)
#: the study of 1,000-elite collections (issue 24): ``large``'s collections (the same configurations, so
#: the same runs), each run until it holds 1,000 elites, at most 32x ``large``'s iterations (1,281,000
#: evaluations: the slowest collection seen held 953 elites after 641,000); the evaluations each took are
#: what the study measures.
THOUSAND = 1000
#: its smoke-scale stand-in (the tests): a size the tiny collections reach after a few iterations
THOUSAND_SMOKE = 34
_THOUSAND = replace(_LARGE, iterations=_LARGE.iterations * 32)


def chapter4_plan(scale: str | None = None) -> Chapter4Plan:
    """Chapter 4's studies at ``scale``: ``collections``, the notebook's own (every add condition, the
    scale's budget and seeds, the autoencoders on seed 0's collections of :data:`CH4_STUDIED` in the
    notebook, on every seed's here); at ``book`` scale also ``large``, every add condition with 3 seeds at
    41,000 evaluations per collection, for the committed results under ``book/precomputed/chapter4/``, and
    ``thousand``, the same collections run on until each holds 1,000 elites. ``smoke`` has tiny ``large``
    and ``thousand`` studies of the same shapes, for the tests."""
    scale = _scale.current() if scale is None else _scale.validate(scale)
    b = collection_budget(scale)
    studies = [Chapter4Study("collections", CH4_ENV, ADD_CONDITIONS, b.seeds, b, b.iterations)]
    if scale == "book":
        studies.append(Chapter4Study("large", CH4_ENV, ADD_CONDITIONS, _LARGE.seeds, _LARGE, 25))
        studies.append(Chapter4Study("thousand", CH4_ENV, ADD_CONDITIONS, _THOUSAND.seeds, _THOUSAND, 25,
                                     stop_size=THOUSAND))
    elif scale == "smoke":
        tiny = replace(b, seeds=2, iterations=4)
        studies.append(Chapter4Study("large", CH4_ENV, ADD_CONDITIONS[:2], 2, tiny, 2,
                                     models=("ae-fc", "vae"), studied=ADD_CONDITIONS[:2]))
        studies.append(Chapter4Study("thousand", CH4_ENV, ADD_CONDITIONS[:2], 2, replace(tiny, iterations=8), 2,
                                     models=("ae-fc", "vae"), studied=ADD_CONDITIONS[:2], stop_size=THOUSAND_SMOKE))
    return Chapter4Plan(scale, tuple(studies))


def select4(plan: Chapter4Plan, studies=None, budget_factor: int = 1) -> Chapter4Plan:
    """A plan with only the ``studies`` named (all if ``None``), each collection ``budget_factor`` times
    as many iterations (the same initial policies)."""
    check_budget_factor(budget_factor)
    chosen = chosen_names(plan.studies, studies, 4, plan.scale)
    kept = tuple(replace(s, budget=replace(s.budget, iterations=s.budget.iterations * budget_factor))
                 for s in plan.studies if s.name in chosen)
    return Chapter4Plan(plan.scale, kept)


def study_jobs(study: Chapter4Study) -> list[tuple[RunConfig, int]]:
    """The collections of ``study`` as ``[(RunConfig, loops), ...]`` for :class:`~thesislib.qd.studies.batch.Batch`
    run into ``<runs folder>/<study name>`` (see :func:`study_folder`)."""
    configs = [collection_config(study.env, c, seed, study.budget, checkpoint_every=study.checkpoint_every)
               for c in study.conditions for seed in range(study.seeds)]
    return [(config, study.budget.iterations // study.checkpoint_every) for config in configs]


def chapter4_jobs(plan: Chapter4Plan) -> list[tuple[Chapter4Study, RunConfig, int]]:
    """Every collection of ``plan``: ``[(study, RunConfig, loops), ...]``."""
    return [(st, config, loops) for st in plan.studies for config, loops in study_jobs(st)]


def collection_finished(run: MapElites, study: Chapter4Study) -> bool:
    """Whether ``run`` is a finished collection of ``study``: all the study's loops done, or (a study with
    a stop size) its archive holds that many elites. Judged by the plan, not by what the checkpoint says:
    a collection copied from another study (``large``'s into ``thousand``) is not finished for this one."""
    loops = study.budget.iterations // study.checkpoint_every
    return run.loop >= loops or (study.stop_size is not None and run.archive.size >= study.stop_size)


def study_folder(study: Chapter4Study, config: RunConfig) -> str:
    """Where a collection of ``study`` lives inside the runs folder."""
    return f"{study.name}/{run_name(config)}"


def model_jobs(plan: Chapter4Plan) -> list[tuple[str, str, str, Chapter4Study]]:
    """The autoencoder studies on finished collections: ``[(collection folder, model, result file, study), ...]``
    (paths inside the runs folder; the result file is one small JSON, written when the job is done)."""
    jobs = []
    for st in plan.studies:
        for condition in st.studied:
            for seed in range(st.seeds):
                config = collection_config(st.env, condition, seed, st.budget, checkpoint_every=st.checkpoint_every)
                folder = study_folder(st, config)
                for model in st.models:
                    jobs.append((folder, model, f"{folder}/models/{model}.json", st))
    return jobs
