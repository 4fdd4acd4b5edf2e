"""Chapter 5's plan: the budgets per scale, the comparisons, and the runs behind chapter 5's notebook.

:func:`run_config` gives the :class:`~thesislib.qd.methods.config.RunConfig` of a method
on an environment at a budget; :func:`chapter5_jobs` lists every run of the
chapter (also ``python -m thesislib chapter5``); :func:`run_searches` runs them,
side by side on an executor if given.
"""

from __future__ import annotations

import concurrent.futures as cf
from dataclasses import dataclass, replace

from ... import scale as _scale
from ...manifold import TrainConfig
from ..io.runs import run_name, summarise
from ..io.runs import variant as variant_tag
from ..methods.build import make_run
from ..methods.config import RunConfig
from ..methods.registry import METHODS, TABLE_5_1
from .plans import check_budget_factor, chosen_names, study_named

__all__ = ["SearchBudget", "search_budget", "run_config", "run_search", "run_searches", "Study", "Chapter5Plan",
           "chapter5_plan", "select", "chapter5_jobs", "CH5_CORE_METHODS", "CH5_OTHER_METHODS", "CH5_ALL_METHODS",
           "CH5_OTHER_MIXINGS", "CH5_SWEEP_FACTORS", "SMALL_SEED", "THESIS_LOOP_EVALUATIONS", "DIAGNOSE_FACTOR",
           "DIAGNOSE_STUDIES", "thesis_training", "planned_jobs", "THESIS_KICKER_STUDIES", "thesis_kicker_budget",
           "main_variants"]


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


_SEARCH = {  # the main comparison's budget on the Kicker (the other studies' budgets: chapter5_plan)
    "smoke": SearchBudget(n_init=40, batch_size=20, iterations_per_loop=2, loops=2, seeds=2, latent=4, epochs=5,
                          lr=1e-3),
    # the Kicker: 2 x 50 x 200 = 20,000 after the initial policies (the 2D-Striker: half as many iterations)
    "book": SearchBudget(n_init=500, batch_size=200, iterations_per_loop=50, loops=2, seeds=5, latent=None,
                         epochs=300, lr=1e-3),
    "full": SearchBudget(n_init=2000, batch_size=200, iterations_per_loop=100, loops=50, seeds=5, latent=None,
                         epochs=20_000, lr=1e-5),  # §5.4.2: at most 2 x 10^4 epochs per training
}


def search_budget(scale: str | None = None) -> SearchBudget:
    return _SEARCH[_scale.current() if scale is None else _scale.validate(scale)]


def run_config(env: str, method: str, seed: int, budget: SearchBudget, **overrides) -> RunConfig:
    """The :class:`~thesislib.qd.methods.config.RunConfig` of ``method`` on ``env`` at ``budget``; ``overrides``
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
    """One run of ``config``, summarised for plotting (:func:`thesislib.qd.io.runs.summarise`)."""
    return summarise(make_run(config).run_loops(loops), scale=scale)


#: the core comparison: the thesis' PoMS, the pseudo-inverse form at a matched step, DDE, MAPE-Iso
CH5_CORE_METHODS = ("poms", "poms-pinv", "dde", "mape-iso")
#: the other methods (ablations A2, A3 and the remaining baselines)
CH5_OTHER_METHODS = ("mape-isolinedd", "poms-pca", "poms-no-jacobian", "ps-uniform", "ps-glorot")
CH5_ALL_METHODS = CH5_CORE_METHODS + CH5_OTHER_METHODS
CH5_OTHER_MIXINGS = ("none", "fixed", "ucb", "improvement")
#: the sigma sweep: factors applied to Table 5.1's Sigma_theta, for ``poms`` and ``poms-pinv``
CH5_SWEEP_FACTORS = (0.1, 10.0)
#: the tasks of the mixing study at full scale, as in thesis Fig. 5.4: the Kicker in its mixed-scale version
MIXING_ENVS = ("walker", "kicker-mixed", "striker2d", "panda")
#: the first seed of the small-budget studies (their runs are independent of the core's seeds 0, 1, ...)
SMALL_SEED = 100


@dataclass(frozen=True)
class Study:
    """One comparison of chapter 5: every method on every environment, ``seeds`` seeds from
    ``first_seed`` on, at ``budget``; ``variants`` are RunConfig overrides, one run per variant
    (``{}``: the method's defaults); ``per_method``: ``((method, overrides), ...)``, overrides of one
    method's runs only, on top of the variant (PoMS's training in a comparison with MAPE-Iso)."""

    name: str
    envs: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: int
    budget: SearchBudget
    variants: tuple[dict, ...] = ({},)
    first_seed: int = 0
    per_method: tuple[tuple[str, dict], ...] = ()

    def overrides(self, method: str, variant: dict) -> dict:
        """The RunConfig overrides of ``method``'s runs of ``variant`` (one of :attr:`variants`)."""
        return {**variant, **dict(self.per_method).get(method, {})}

    @property
    def runs(self) -> int:
        return len(self.envs) * len(self.methods) * self.seeds * len(self.variants)

    @property
    def evaluations(self) -> int:
        return self.runs * self.budget.evaluations


@dataclass(frozen=True)
class Chapter5Plan:
    """Which comparisons chapter 5 runs, at one scale (:func:`chapter5_plan`).

    ``core-<env>``: :data:`CH5_CORE_METHODS` on the Kicker and the 2D-Striker, each at its own budget,
    >= 3 seeds; ``small``: every method (:data:`CH5_ALL_METHODS`) on both, one seed, a small budget;
    ``pairs``: PoMS and MAPE-Iso on the other tasks; ``mixing``: PoMS with each of
    :data:`CH5_OTHER_MIXINGS` on the mixed-scale Kicker (thesis Fig. 5.4b, where it finds region mixing
    best) and the 2D-Striker (on par) (the ``small`` PoMS run is the region-based one); ``mixed``:
    PoMS and PoMS-PCA on the mixed-scale Kicker (§5.4.1); ``sweep``: ``poms`` and ``poms-pinv`` at
    Table 5.1's Sigma_theta times :data:`CH5_SWEEP_FACTORS`; ``param-noise``: PoMS with Sigma_theta read
    as a variance for its parameter-space children. The small-budget studies share one budget and
    seed (:data:`SMALL_SEED`), so each compares with the ``small`` run of its method.

    ``on_demand``: studies run only when named (:func:`select`; the notebook does not run them):
    the diagnosis of :data:`DIAGNOSE_STUDIES` and the thesis' budget of :data:`THESIS_KICKER_STUDIES`.
    """

    scale: str
    studies: tuple[Study, ...]
    on_demand: tuple[Study, ...] = ()

    def study(self, name: str) -> Study:
        return study_named(self.studies + self.on_demand, name, 5)

    @property
    def core(self) -> Study:
        """The core comparison's study on the Kicker (at ``full``: on every task)."""
        return next(s for s in self.studies if s.name.startswith("core-") and "kicker" in s.envs)

    @property
    def seeds(self) -> int:
        return self.core.seeds


def _budget(base: SearchBudget, **changes) -> SearchBudget:
    return replace(base, **changes)


def chapter5_plan(scale: str | None = None, seeds: int | None = None) -> Chapter5Plan:
    """The comparisons of chapter 5's notebook at ``scale``.

    ``full``: the thesis' budget (2000 + 50 loops x 100 x 200) for the core comparison on all four
    tasks and the mixing and mixed-scale studies, 5 seeds. ``book``: the core comparison at 20,000
    evaluations after 500 initial policies on the Kicker and 10,000 on the 2D-Striker, in 2 loops, with the
    thesis' 5 seeds;
    the small-budget studies (every method, the other tasks, the mixings, the mixed-scale Kicker,
    the sigma sweep) at 2,000 evaluations after the same 500 initial policies, one seed. ``smoke``:
    the same shape, tiny. ``seeds`` overrides the core comparison's seed count.
    """
    scale = _scale.current() if scale is None else _scale.validate(scale)
    core = search_budget(scale)
    n = core.seeds if seeds is None else int(seeds)
    if n < 1:
        raise ValueError(f"seeds must be a positive integer; got {seeds!r}")
    core = _budget(core, seeds=n)
    if scale == "full":
        envs = ("walker", "kicker", "striker2d", "panda")
        small = _budget(core, seeds=1)
        studies = [Study("core-tasks", envs, CH5_ALL_METHODS, n, core),
                   Study("mixing", MIXING_ENVS, ("poms",), n, core, tuple({"mixing": m} for m in CH5_OTHER_MIXINGS)),
                   Study("mixed", ("walker-mixed", "kicker-mixed"), ("poms", "poms-pca"), n, core)]
    else:
        striker = _budget(core, iterations_per_loop=core.iterations_per_loop // 2) if scale == "book" else core
        small = _budget(core, iterations_per_loop=5 if scale == "book" else 1, seeds=1)
        studies = [Study("core-kicker", ("kicker",), CH5_CORE_METHODS, n, core),
                   Study("core-striker2d", ("striker2d",), CH5_CORE_METHODS, n, striker),
                   Study("small", ("kicker", "striker2d"), CH5_ALL_METHODS, 1, small, first_seed=SMALL_SEED),
                   Study("pairs", ("walker", "panda"), ("poms", "mape-iso"), 1, small, first_seed=SMALL_SEED),
                   Study("mixing", ("kicker-mixed", "striker2d"), ("poms",), 1, small,
                         tuple({"mixing": m} for m in CH5_OTHER_MIXINGS), first_seed=SMALL_SEED),
                   Study("mixed", ("kicker-mixed",), ("poms", "poms-pca"), 1, small, first_seed=SMALL_SEED)]
    sigma = TABLE_5_1["kicker"][1]
    studies += [Study("sweep", ("kicker",), ("poms", "poms-pinv"), 1, small,
                      tuple({"sigma": sigma * f} for f in CH5_SWEEP_FACTORS), first_seed=SMALL_SEED),
                Study("param-noise", ("kicker",), ("poms",), 1, small, ({"param_noise": "variance"},),
                      first_seed=SMALL_SEED)]
    on_demand = () if scale == "full" else tuple(_diagnose_studies(
        scale, _budget(search_budget(scale), loops=search_budget(scale).loops * DIAGNOSE_FACTOR, seeds=n)))
    on_demand += () if scale == "full" else tuple(_thesis_kicker_studies(scale, n))
    return Chapter5Plan(scale, tuple(studies), on_demand)


#: the thesis' comparison on the Kicker at its budget (issue 41), in the order they are best run
THESIS_KICKER_STUDIES = ("thesis-kicker", "thesis-kicker-book")


def main_variants(file_stem: str, scale: str = "book") -> dict[str, str]:
    """``{method: variant}`` of a committed file's main line, for a study whose every run carries a label
    (``{}``: the methods' defaults). ``thesis-kicker``: MAPE-Iso, DDE and PoMS as the thesis ran it from
    ``thesis-kicker``, PoMS-pinv from ``thesis-kicker-book`` (the book's PoMS there is the correction
    beside the faithful line, not the main one)."""
    if file_stem != "thesis-kicker":
        return {}
    plan = select(chapter5_plan(scale), list(THESIS_KICKER_STUDIES))
    out = {c.method: variant_tag(c) for c, _ in chapter5_jobs(select(plan, ["thesis-kicker"]))}
    out.update({c.method: variant_tag(c) for c, _ in chapter5_jobs(select(plan, ["thesis-kicker-book"]))
                if c.method not in out})
    return out


def thesis_kicker_budget(scale: str, seeds: int = 5) -> SearchBudget:
    """The thesis' budget of one Kicker run (§5.4.2): 2000 initial policies, then 50 loops of 100
    iterations x 200 children, 1,002,000 evaluations, the model retrained after every loop, 5 seeds
    (``smoke``: the same shape, tiny)."""
    base = search_budget(scale)
    if _scale.validate(scale) == "smoke":
        return _budget(base, n_init=4 * base.n_init, iterations_per_loop=2 * base.iterations_per_loop, loops=3,
                       seeds=seeds)
    return _budget(base, n_init=2000, batch_size=200, iterations_per_loop=100, loops=50, seeds=seeds)


def _thesis_kicker_studies(scale: str, seeds: int) -> list[Study]:
    """The thesis' Kicker comparison at its budget (:func:`thesis_kicker_budget`; issue 41), each seed's
    runs from one initial population.

    ``thesis-kicker``: PoMS as the thesis ran it (the authors' bookkeeping and the thesis' training,
    :func:`thesis_training`: what made the thesis' figures), MAPE-Iso and DDE; ``thesis-kicker-book``:
    beside them, PoMS as the book runs it (the algorithms' wording, the book's training) and PoMS-pinv,
    the book's correction at a matched step, on the same seeds and budget."""
    budget = thesis_kicker_budget(scale, seeds)
    label = {"label": "thesis-budget"}
    thesis_poms = ("poms", {"bookkeeping": "authors", "train": thesis_training(scale)})
    return [Study("thesis-kicker", ("kicker",), ("mape-iso", "dde", "poms"), seeds, budget, (label,),
                  per_method=(thesis_poms,)),
            Study("thesis-kicker-book", ("kicker",), ("poms", "poms-pinv"), seeds, budget, (label,))]


#: the diagnosis studies run the core Kicker comparison's loops this many times (kicker-5x.json's budget)
DIAGNOSE_FACTOR = 5
#: the studies of "Why PoMS trails at this budget" (issue 39), in the order they are best run
DIAGNOSE_STUDIES = ("diagnose-control", "diagnose", "diagnose-shape", "diagnose-training", "diagnose-together")


def thesis_training(scale: str) -> TrainConfig:
    """The thesis' training of the autoencoder (§5.4.2, the authors' code): Adam at lr 1e-5, at most
    2 x 10^4 epochs, the slope rule after 100 (at ``smoke`` scale 10 epochs at most, to stay a test)."""
    if _scale.validate(scale) == "smoke":
        return TrainConfig(lr=1e-5, max_epochs=10, min_epochs=5, window=5)
    return TrainConfig(lr=1e-5, max_epochs=20_000, min_epochs=100, window=100)


def _diagnose_studies(scale: str, budget: SearchBudget) -> list[Study]:
    """Why PoMS trails MAPE-Iso at 100,500 evaluations on the Kicker (issue 39): book PoMS with *one*
    ingredient as the thesis or the authors' code had it, on the seeds and initial populations of the
    core comparison at :data:`DIAGNOSE_FACTOR` times its loops (``kicker-5x.json``, whose book PoMS and
    MAPE-Iso are the reference rows).

    ``diagnose``: (a) the authors' bookkeeping, (d) the held-out set of the cells found first;
    ``diagnose-shape``: (c) the thesis' loop shape (2000 initial policies, loops of 100 x 200) for PoMS
    *and* MAPE-Iso, to the first loop at or past the same evaluations; ``diagnose-training``: (b) the
    thesis' training (:func:`thesis_training`); ``diagnose-together``: (e) (a)-(c) at once;
    ``diagnose-control``: book PoMS itself, rerun by this code (``kicker-5x.json``'s PoMS ran an
    earlier build of the autoencoder's training, issue 38's unfused Adam: the same algorithm with
    other rounding), the reference every variant is paired with.
    """
    evaluations = budget.evaluations
    shape = _budget(budget, n_init=2000 if scale != "smoke" else 4 * budget.n_init,
                    iterations_per_loop=2 * budget.iterations_per_loop)
    per_loop = shape.batch_size * shape.iterations_per_loop
    shape = _budget(shape, loops=-(-(evaluations - shape.n_init) // per_loop))  # at or past the same budget
    training = {"train": thesis_training(scale), "label": "thesis-training"}
    return [Study("diagnose-control", ("kicker",), ("poms",), budget.seeds, budget, ({"label": "rerun"},)),
            Study("diagnose", ("kicker",), ("poms",), budget.seeds, budget,
                  ({"held_out": "found"}, {"bookkeeping": "authors"})),
            Study("diagnose-shape", ("kicker",), ("poms", "mape-iso"), budget.seeds, shape,
                  ({"label": "thesis-shape"},)),
            Study("diagnose-training", ("kicker",), ("poms",), budget.seeds, budget, (training,)),
            Study("diagnose-together", ("kicker",), ("poms",), budget.seeds, shape,
                  ({"bookkeeping": "authors", "train": thesis_training(scale), "label": "thesis-shape-training"},))]


#: the thesis' evaluations between two retrainings (§5.4.2: 100 iterations x 200 offspring per loop)
THESIS_LOOP_EVALUATIONS = 100 * 200


def select(plan: Chapter5Plan, studies=None, budget_factor: int = 1, multiplies: str = "loops") -> Chapter5Plan:
    """A plan with only the ``studies`` named (all if ``None``), each run ``budget_factor`` times as
    long by running ``budget_factor`` times as many loops (the same loops, retraining after each, the
    same initial population): runs beyond a scale's budget, e.g. the Kicker's core comparison at 5x
    the book's (``python -m thesislib chapter5 --study core-kicker --budget-factor 5 --run``). A loop
    never grows, so the model is retrained at least every :data:`THESIS_LOOP_EVALUATIONS` evaluations,
    as in the thesis. ``multiplies="iterations"`` rebuilds the plan of a results file written before
    (provenance without ``budget_factor_multiplies``), whose factor lengthened each loop instead."""
    if multiplies not in ("loops", "iterations"):
        raise ValueError(f"multiplies must be 'loops' or 'iterations'; got {multiplies!r}")
    check_budget_factor(budget_factor)
    pool = plan.studies if studies is None else plan.studies + plan.on_demand
    chosen = chosen_names(pool, studies, 5, plan.scale)
    field = "loops" if multiplies == "loops" else "iterations_per_loop"
    kept = tuple(replace(s, budget=replace(s.budget, **{field: getattr(s.budget, field) * budget_factor}))
                 for s in pool if s.name in chosen)
    return Chapter5Plan(plan.scale, kept)


def chapter5_jobs(plan: Chapter5Plan) -> list[tuple[RunConfig, int]]:
    """The runs behind chapter 5's notebook, as ``[(RunConfig, loops), ...]`` (also ``python -m thesislib chapter5``);
    every run has its own folder name (:func:`thesislib.qd.io.runs.run_name`)."""
    jobs, names = [], {}
    for study in plan.studies:
        for env in study.envs:
            for method in study.methods:
                for variant in study.variants:
                    for seed in range(study.first_seed, study.first_seed + study.seeds):
                        config = run_config(env, method, seed, study.budget, **study.overrides(method, variant))
                        name = run_name(config)
                        if name in names:
                            raise ValueError(f"two studies of the plan ({names[name]}, {study.name}) make run {name}")
                        names[name] = study.name
                        jobs.append((config, study.budget.loops))
    return jobs


def planned_jobs(provenance: dict, studies=None) -> list[tuple[RunConfig, int]] | None:
    """The jobs of the plans a runs folder's ``chapter5 --run`` calls ran (``provenance.json`` as a dict):
    each call records its plan, and a study made in parts (calls of other studies into one folder)
    plans their union, each run at the most loops any plan gives it. Calls recorded before calls kept
    their own plan count with the folder's last plan; ``None`` if no plan is recorded at all.

    ``studies``: only the jobs of these studies of the plans (one folder's studies committed as several
    files); a name no recorded plan holds is a ``ValueError`` that lists those it holds."""
    calls = provenance.get("calls", [])
    plans = [c["plan"] for c in calls if "plan" in c]
    if "studies" in provenance and len(plans) < len(calls):
        plans.append({k: provenance[k] for k in ("scale", "studies", "budget_factor", "budget_factor_multiplies",
                                                 "seeds") if k in provenance})
    if not plans:
        return None
    if studies is not None:
        held = list(dict.fromkeys(name for plan in plans for name in plan["studies"]))
        unknown = [name for name in studies if name not in held]
        if unknown:
            raise ValueError(f"study {', '.join(map(repr, unknown))}: the folder's recorded plans hold "
                             f"{', '.join(held)}")
    jobs: dict[str, tuple[RunConfig, int]] = {}
    for plan in plans:
        names = [name for name in plan["studies"] if studies is None or name in studies]
        if not names:
            continue
        chosen = select(chapter5_plan(plan["scale"], seeds=plan["seeds"]), names, plan["budget_factor"],
                        plan.get("budget_factor_multiplies", "iterations"))
        for config, loops in chapter5_jobs(chosen):
            name = run_name(config)
            jobs[name] = (config, max(loops, jobs[name][1])) if name in jobs else (config, loops)
    return list(jobs.values())


def _run_search(job):
    return run_search(*job)


def run_searches(jobs, executor: cf.Executor | None = None) -> list[dict]:
    """Run ``[(config, loops), ...]``, side by side on ``executor`` if given (results in job order).

    Runs train torch models: give a process pool the ``spawn`` start method
    (:func:`thesislib.evaluation.pool.process_pool`), since forking a process whose torch thread pool is
    already running can deadlock the children.
    """
    return list(map(_run_search, jobs) if executor is None else executor.map(_run_search, jobs))
