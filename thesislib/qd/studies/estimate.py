"""What a plan costs before it runs: ``python -m thesislib chapter4|chapter5 --estimate``.

For the chosen scale, studies and budget factor it prints the evaluations per
environment, the evaluations per core-second measured on this machine, the
autoencoder training time, and the wall time on N local cores or N Dask workers.

Every rate comes from a short calibration on this machine (:func:`calibration`),
cached in ``$THESISLIB_CACHE`` (default ``~/.cache/thesislib``) under a key that
names the CPU, the core count, the rollout engine that runs and the library
versions, so a new machine or a rebuilt engine calibrates again:

* **evaluations per core-second**, per environment: the policies a short MAPE-Iso
  run evaluates (its random start and two batches of mutants), serial, timed
  around :func:`~thesislib.evaluation.evaluate`;
* **scaling**: one search batch (200 policies) on a process pool of 2 workers
  against 1 (and, with ``dask=True``, on a 2-worker Dask LocalCluster); N workers
  are assumed to keep the efficiency measured with 2 (one batch is split into
  chunks, one round trip per iteration): a cluster's own network is not measured;
* **training**: seconds per epoch per training policy of the environment's
  autoencoder (batch 64; chapter 4's four models each apart: an AE-CNN epoch
  costs about six AE-FC epochs), and one T(z) map, each after an untimed warm-up;
* **latent mutation** (chapter 5's latent methods): seconds per latent child of
  PoMS's Jacobian-scaled mutation (eq. 5.7) through the environment's
  autoencoder, one torch thread, in batches of 150 parents.

Each figure is the median of :data:`ROUNDS` rounds, each repeating its work for
:data:`ROUND_SECONDS` (the scaling: the ratio of the same batches run serially
and then on the workers, per round). Short single timings are not enough on a
shared machine: on this project's, one pooled Kicker batch (about 0.5 s) ran at
253 to 422 evaluations per second in five rounds in a row, and a first training
in a process took 4x the time of the next (calibration version 1 timed each
figure once).

The estimate's own model of a run: evaluations at the calibrated rate, spread
over the workers, plus each retraining (chapter 5: serially, in the run's
process; chapter 4: its model jobs, one collection per worker) on the archive
sizes given (chapter 4: the mean size the committed collections' logs give after
the study's evaluations, if any collection on its task is committed, else every
cell of the behaviour grid reached so far at most; chapter 5: the sizes its
committed runs show at the same evaluation counts, else the same bound). Chapter
5's retrainings take the epochs its committed runs of the same scale, method,
task and training (learning rate and epoch cap) stopped at (the slope rule); a
retraining later than any such run reached takes the epochs of the last one
recorded (a pilot's: ``--out`` may hold runs of the plan made so far, which count
as committed ones); without any such run, the cap. Chapter 4's are counted at the
cap, an upper bound. A latent method's children cost the calibrated mutation each,
at the share of latent children the committed (or made) runs of the method counted
(issue 39's accounting), else all of them (a bound).
A chapter-4 study with a stop size costs each collection the mean of the evaluations
its committed logs take to reach that size (past their end, extrapolated; see
:func:`_to_size`), each committed collection counted once.
"""

from __future__ import annotations

import functools
import json
import os
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import dispatch
from ...envs import compiled_box2d
from ...envs.registry import env_class, env_info
from ...evaluation import evaluate
from ...evaluation.pool import process_pool
from ...files import atomic_write_text
from ...manifold import TrainConfig, make_model, train, transformation_map
from ...paths import REPO_ROOT
from ...policies import init_uniform
from ...seeding import seeded_torch
from ..core.latent import LatentMutation
from ..io.precomputed import read as read_precomputed
from ..io.runs import RunsError, load_runs
from ..io.runs import variant as variant_tag
from ..methods.build import make_run
from ..methods.config import RunConfig
from ..methods.registry import METHODS, table_latent
from . import chapter4_files
from .chapter5 import search_budget

__all__ = ["Estimate", "calibration", "estimate_chapter4", "estimate_chapter5", "cache_path",
           "mutation_seconds_per_child"]

CALIBRATION_VERSION = 2  # 2: the median of ROUNDS rounds (1: one timing)
ROUNDS = 3
ROUND_SECONDS = 2.0  # each timed round repeats its work until it took this long
BATCH = 200


def cache_path() -> Path:
    base = os.environ.get("THESISLIB_CACHE", "").strip()
    return (Path(base) if base else Path.home() / ".cache" / "thesislib") / "calibration.json"


def machine_key() -> str:
    """What the calibration depends on: CPU, cores, the engine that runs, library versions."""
    cpu = dispatch.cpu()
    engine = "compiled" if compiled_box2d.available() else "lean"
    return json.dumps({"cpu": cpu.get("model") or cpu.get("arch"), "cores": os.cpu_count(), "engine": engine,
                       "python": platform.python_version(), "versions": dispatch.versions(),
                       "v": CALIBRATION_VERSION}, sort_keys=True)


def _load_cache() -> dict:
    path = cache_path()
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _store(key: str, name: str, value) -> None:

    data = _load_cache()
    data.setdefault(key, {})[name] = value
    path = cache_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(data, indent=1))


def _cached(name: str, measure):
    key = machine_key()
    entry = _load_cache().get(key, {})
    if name not in entry:  # a few seconds per figure, once per machine: say so on stderr
        print(f"thesislib: calibrating {name} on this machine (once; cached in {cache_path()})", file=sys.stderr,
              flush=True)
        _store(key, name, measure())
        entry = _load_cache().get(key, {})
    return entry[name]


def _policies(env: str, n: int = 40) -> np.ndarray:
    """What a search evaluates early on: random policies and mutants of the elites they give."""

    run = make_run(RunConfig(env=env, method="mape-iso", seed=12345, n_init=n, batch_size=n, iterations_per_loop=1))
    run.run_loops(1)
    params, _ = run.emitter.ask(run.archive, n, run.rng)
    init = run.init_rng

    return np.concatenate([init_uniform(run.info.policy, n, init), params])


def _repeated(work, seconds: float) -> tuple[float, int]:
    """``work()`` repeated until ``seconds`` have passed: ``(seconds taken, repeats)``."""
    n, t = 0, time.perf_counter()
    while True:
        work()
        n += 1
        if time.perf_counter() - t >= seconds:
            return time.perf_counter() - t, n


def _timed_rounds(work) -> list[tuple[float, int]]:
    """:data:`ROUNDS` rounds of ``work()``, each repeated for :data:`ROUND_SECONDS`."""
    return [_repeated(work, ROUND_SECONDS) for _ in range(ROUNDS)]


def _rate(env: str) -> float:
    """Evaluations per core-second on ``env`` (serial, the engine that runs here): the median of
    :data:`ROUNDS` timed rounds."""

    params = _policies(env)
    evaluate(env, params[:4], trace=False)  # warm up
    rounds = _timed_rounds(lambda: evaluate(env, params, trace=False))
    return float(np.median([n * len(params) / t for t, n in rounds]))


def _scaling(env: str, dask: bool) -> float:
    """Speed-up of 2 workers over 1 on one search batch (process pool, or a Dask LocalCluster): the
    median over :data:`ROUNDS` rounds of the ratio of the same batches run serially and on the
    workers, one after the other."""

    params = np.tile(_policies(env, 25), (BATCH // 50, 1))[:BATCH]

    def rounds(executor) -> float:
        evaluate(env, params[:8], executor, trace=False)  # the workers start and load the task
        ratios = []
        for _ in range(ROUNDS):
            serial, n = _repeated(lambda: evaluate(env, params, trace=False), ROUND_SECONDS)
            t = time.perf_counter()
            for _ in range(n):
                evaluate(env, params, executor, trace=False)
            ratios.append(serial / (time.perf_counter() - t))
        return float(np.median(ratios))

    if dask:
        from distributed import Client, LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            return rounds(client)
    with process_pool(2) as pool:
        return rounds(pool)


def _train_rate(env: str, model: str, latent: int) -> dict:
    """Seconds per epoch per training policy (batch 64) of ``model`` on ``env``'s policies, one torch
    thread, and seconds per T(z) point: each after one untimed warm-up (torch's first calls allocate
    and dispatch), the median of :data:`ROUNDS` timed rounds."""
    import torch

    spec = env_info(env).policy
    rows = 700
    X = np.random.default_rng(0).uniform(-1, 1, (int(rows / 0.7), spec.n_params))
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with seeded_torch(0):
            m = make_model(model, spec, latent)
        epochs = 2

        def epochs_of_training():
            train(m, X, TrainConfig(lr=1e-3, max_epochs=epochs, min_epochs=epochs, window=2))

        epochs_of_training()
        per_epoch_row = np.median([t / (n * epochs * rows) for t, n in _timed_rounds(epochs_of_training)])
        transformation_map(m, X[:200], n=5)
        per_point = np.median([t / (n * 81) for t, n in
                               _timed_rounds(lambda: transformation_map(m, X[:200], n=9))])
    finally:
        torch.set_num_threads(before)
    return {"seconds_per_epoch_row": float(per_epoch_row), "seconds_per_tz_point": float(per_point)}


def _mutation_rate(env: str, latent: int) -> float:
    """Seconds per latent child of PoMS's mutation (eq. 5.7, ``transpose``) through a Xavier-initialised
    AE-FC of ``env`` with ``latent`` codes, one torch thread, 150 parents a batch: the median of
    :data:`ROUNDS` timed rounds after one untimed batch."""
    import torch

    spec = env_info(env).policy
    parents = np.random.default_rng(0).uniform(-1, 1, (150, spec.n_params))
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with seeded_torch(0):
            m = make_model("ae-fc", spec, latent)
        mutate = LatentMutation(m, 0.01, "transpose")
        rng = np.random.default_rng(1)
        mutate(parents, rng)
        return float(np.median([t / (n * len(parents)) for t, n in _timed_rounds(lambda: mutate(parents, rng))]))
    finally:
        torch.set_num_threads(before)


def mutation_seconds_per_child(env: str, latent: int) -> float:
    """This machine's :func:`_mutation_rate` (measured once, then read from :func:`cache_path`)."""
    return _cached(f"mutation/{env}/{latent}", lambda: _mutation_rate(env, latent))


def calibration(env: str, dask: bool = False, model: str = "ae-fc", latent: int = 20) -> dict:
    """This machine's rates for ``env`` (measured once, then read from :func:`cache_path`)."""
    out = {"evaluations_per_core_second": _cached(f"rate/{env}", lambda: _rate(env)),
           "scaling_2": _cached(f"scaling/{env}/{'dask' if dask else 'pool'}", lambda: _scaling(env, dask))}
    out.update(_cached(f"train/{env}/{model}/{latent}", lambda: _train_rate(env, model, latent)))
    return out


def _speedup(workers: int, scaling_2: float) -> float:
    """Speed-up of ``workers`` over one core, at the efficiency measured with 2."""
    if workers <= 1:
        return 1.0
    return workers * min(1.0, scaling_2 / 2)


def _hours(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


@dataclass
class Estimate:
    """An estimate, by environment: evaluations, rate, evaluation and training seconds."""

    title: str
    workers: int
    where: str
    rows: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: ``[(study, evaluation seconds, training seconds), ...]`` (chapter 5)
    studies: list[tuple[str, float, float]] = field(default_factory=list)

    @property
    def wall_seconds(self) -> float:
        return sum(r["evaluation_seconds"] + r["training_seconds"] for r in self.rows)

    def text(self) -> str:
        lines = [self.title, f"on {self.workers} {self.where}:"]
        for r in self.rows:
            lines.append(f"  {r['env']}: {r['evaluations']:,} evaluations in {r['runs']} runs; "
                         f"{r['rate']:.0f} evaluations per core-second here, x{r['speedup']:.2f} on {self.workers} -> "
                         f"{_hours(r['evaluation_seconds'])}; training {_hours(r['training_seconds'])} "
                         f"({r['trainings']} trainings, epoch cap {r['epochs']}"
                         + (f"; of it {_hours(r['mutation_seconds'])} of latent mutation"
                            if r.get("mutation_seconds") else "") + ")")
        evals = sum(r["evaluation_seconds"] for r in self.rows)
        trains = sum(r["training_seconds"] for r in self.rows)
        lines.append(f"  wall time: about {_hours(evals)} of evaluations, plus at most {_hours(trains)} of training "
                     f"and latent mutation (epochs and archive sizes as noted): {_hours(evals)} to "
                     f"{_hours(evals + trains)}")
        if len(self.studies) > 1:
            lines += [f"    study {name}: {_hours(e)} of evaluations + {_hours(t)} of training and mutation = "
                      f"{_hours(e + t)}" for name, e, t in self.studies]
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _where(dask: bool) -> str:
    return "Dask workers" if dask else "local cores (process pool)"


def estimate_chapter4(plan, workers: int = 1, dask: bool = False, sizes: dict | None = None) -> Estimate:
    """The cost of a :class:`~thesislib.qd.studies.chapter4.Chapter4Plan` on ``workers`` workers.
    ``sizes``: ``{study name: final collection size}`` (default: :func:`_committed_size4`, from the
    committed collections on its task under ``book/precomputed/chapter4``, else the cells of the grid at
    most); a study with a stop size trains on collections of that size, whatever ``sizes`` says."""

    est = Estimate(f"chapter 4 at {plan.scale} scale, studies {', '.join(s.name for s in plan.studies)}",
                   max(1, int(workers)), _where(dask))
    sizes = dict(sizes or {})
    for st in plan.studies:
        cal = calibration(st.env, dask, "ae-fc", st.budget.latent)
        speed = _speedup(est.workers, cal["scaling_2"])
        per_collection = low = st.budget.evaluations
        if st.stop_size is not None:  # a collection stops once it holds stop_size elites
            low, per_collection = _committed_evaluations4(st) or (low, per_collection)
            size = st.stop_size
        else:
            size = sizes.get(st.name) or _committed_size4(st) or min(env_class(st.env).descriptor.n_cells,
                                                                     st.budget.evaluations)
        evaluations = st.collections * per_collection
        trainings = len(st.studied) * st.seeds * len(st.models)
        per_collection_models = 0.0  # each model at its own calibrated rate (an AE-CNN epoch is not an AE-FC's)
        for model in st.models:
            rates = cal if model == "ae-fc" else calibration(st.env, dask, model, st.budget.latent)
            per_collection_models += (st.budget.epochs * 0.7 * size * rates["seconds_per_epoch_row"]
                                      + st.budget.grid_points ** 2 * rates["seconds_per_tz_point"])
        # the model jobs run one collection per worker, each on one torch thread
        training = (len(st.studied) * st.seeds * per_collection_models
                    / min(est.workers, max(1, len(st.studied) * st.seeds)))
        est.rows.append({"env": f"{st.env} ({st.name})", "evaluations": evaluations, "runs": st.collections,
                         "rate": cal["evaluations_per_core_second"], "speedup": speed,
                         "evaluation_seconds": evaluations / (cal["evaluations_per_core_second"] * speed),
                         "training_seconds": training, "trainings": trainings, "epochs": st.budget.epochs})
        if st.stop_size is not None:
            est.notes.append(f"{st.name}: each collection stops once it holds {st.stop_size:,} elites; "
                             + (f"{per_collection:,} evaluations each (at least {low:,}): the mean the committed "
                                "collections' logs give, continued past their ends by a power law fitted to their "
                                "second half (at least: their last fifth's rate)"
                                if per_collection < st.budget.evaluations else
                                f"bounded by its budget of {st.budget.evaluations:,} evaluations"
                                + (f" (at least {low:,} each)" if low < per_collection else "")))
        est.notes.append(f"{st.name}: training assumed on collections of {size:,} elites at the epoch cap"
                         + ("" if st.stop_size is not None or _committed_size4(st) else
                            " (no committed chapter-4 study to read sizes from: a bound)"))
    return est


def _committed_logs4(env: str) -> list[np.ndarray]:
    """``(k, 2)`` logs (evaluations, size) of every committed chapter-4 collection on ``env``, each
    collection once: a log that another one continues (the same rows up to its end: the same
    collection, committed by a shorter study and continued by a longer one, as ``thousand``
    continues ``large``) is left out for the longer."""
    logs = []
    for path in sorted((REPO_ROOT / "book" / "precomputed" / "chapter4").glob("*.json")):
        try:
            entries, _, _ = chapter4_files.read_partial(path)  # a study made in parts: its finished collections
        except ValueError:
            continue
        logs += [np.asarray(e["log"], dtype=float) for e in entries if e["env"] == env]
    logs.sort(key=len, reverse=True)
    kept: list[np.ndarray] = []
    for log in logs:
        if not any(len(k) >= len(log) and np.array_equal(k[:len(log)], log) for k in kept):
            kept.append(log)
    return kept


def _tail_rate(log: np.ndarray) -> float:
    """Elites per evaluation over the last fifth of ``log`` (how the estimate continues it)."""
    k = int(0.8 * (len(log) - 1))
    return (log[-1, 1] - log[k, 1]) / max(log[-1, 0] - log[k, 0], 1.0)


def _committed_size4(study) -> int | None:
    """The mean size (training costs the sum over collections) the committed chapter-4 collections on
    ``study``'s task have after its evaluations (their logs; past a log's end, its last fifth's growth
    rate continued), or None without such files."""

    target, found = study.budget.evaluations, []
    for log in _committed_logs4(study.env):
        if log[-1, 0] >= target:
            found.append(float(np.interp(target, log[:, 0], log[:, 1])))
        else:
            found.append(float(log[-1, 1] + _tail_rate(log) * (target - log[-1, 0])))
    return min(int(round(np.mean(found))), env_class(study.env).descriptor.n_cells) if found else None


def _to_size(log: np.ndarray, size: int) -> tuple[float, float]:
    """Evaluations after which a collection with ``log`` holds ``size`` elites: where the log reaches it,
    that entry (twice); past its end, ``(linear, power)``: its last fifth's growth rate continued (growth
    slows down, so this is too early) and a power law ``size ~ evaluations^b`` fitted to its second half
    (too late on this project's collections: checked on one continued from 41,000 to 361,000 evaluations,
    which held 809 elites where the two gave 1,435 and 679). Either is ``inf`` where its model never gets
    there (a log that stopped growing); the caller orders the two."""
    if log[-1, 1] >= size:
        e = float(log[np.argmax(log[:, 1] >= size), 0])
        return e, e
    rate = _tail_rate(log)
    linear = float("inf") if rate <= 0 else log[-1, 0] + (size - log[-1, 1]) / rate
    half = log[len(log) // 2:]
    b = np.polyfit(np.log(half[:, 0]), np.log(np.maximum(half[:, 1], 1.0)), 1)[0] if len(half) > 1 else 0.0
    exponent = np.log(size / log[-1, 1]) / b if b > 0 else np.inf  # size ~ e^b: e grows by (ratio)^(1/b)
    power = float("inf") if exponent > 700 else float(log[-1, 0] * np.exp(exponent))
    return linear, power


def _committed_evaluations4(study) -> tuple[int, int] | None:
    """For a study with a stop size: the evaluations a committed collection on its task took (or, past
    its log's end, would take: :func:`_to_size`'s two extrapolations) to hold that many elites,
    ``(low, high)``, each capped at the study's budget and rounded up to its checkpoints, averaged over
    the committed collections (the mean, not the median: the study costs their sum) and rounded up to a
    checkpoint again; None without committed files."""
    per_loop = study.checkpoint_every * study.budget.batch_size

    def at_checkpoint(e: float) -> int:
        if not np.isfinite(e):
            return study.budget.evaluations
        loops = np.ceil(max(e - study.budget.n_init, 0.0) / per_loop)
        return int(min(study.budget.n_init + loops * per_loop, study.budget.evaluations))

    found = [sorted(_to_size(log, study.stop_size)) for log in _committed_logs4(study.env)]  # (earlier, later)
    if not found:
        return None
    return tuple(at_checkpoint(np.mean([at_checkpoint(f[i]) for f in found])) for i in (0, 1))


def estimate_chapter5(plan, workers: int = 1, dask: bool = False, runs_folder=None) -> Estimate:
    """The cost of a :class:`~thesislib.qd.studies.chapter5.Chapter5Plan` on ``workers`` workers (the runs
    one after another, each batch spread over the workers, the retrainings in the main process).
    ``runs_folder``: runs of the plan made so far (a pilot), read as committed runs are."""
    made = _runs_made(runs_folder)

    est = Estimate(f"chapter 5 at {plan.scale} scale, studies {', '.join(s.name for s in plan.studies)}",
                   max(1, int(workers)), _where(dask))
    by_env: dict[str, dict] = {}
    for st in plan.studies:
        for env in st.envs:
            base = env.replace("-mixed", "")
            cal = calibration(env, dask, "ae-fc", table_latent(base) if st.budget.latent is None else st.budget.latent)
            speed = _speedup(est.workers, cal["scaling_2"])
            row = by_env.setdefault(env, {"env": env, "evaluations": 0, "runs": 0,
                                          "rate": cal["evaluations_per_core_second"],
                                          "speedup": speed, "evaluation_seconds": 0.0, "training_seconds": 0.0,
                                          "trainings": 0, "epochs": st.budget.epochs})
            n_cells = env_class(env).descriptor.n_cells
            per_loop = st.budget.batch_size * st.budget.iterations_per_loop
            spent = [0.0, 0.0, 0.0]  # evaluations, training, latent mutation
            for method in st.methods:
                for variant in (st.overrides(method, v) for v in st.variants):
                    runs = st.seeds
                    row["runs"] += runs
                    row["evaluations"] += runs * st.budget.evaluations
                    spent[0] += runs * st.budget.evaluations / (row["rate"] * speed)
                    if METHODS[method].latent and METHODS[method].model != "pca" and \
                            METHODS[method].scalings[0] != "none":  # PoMS-no-jacobian: no Jacobian to compute
                        share = _latent_share(env, method, _variant_of(env, method, variant), made)
                        latent = table_latent(base) if st.budget.latent is None else st.budget.latent
                        children = runs * st.budget.loops * per_loop * share
                        spent[2] += children * mutation_seconds_per_child(env, latent)
                    if not (METHODS[method].uses_model and METHODS[method].model != "pca"):
                        continue
                    train = _training_key(variant.get("train"), plan.scale)
                    for loop in range(st.budget.loops + 1):  # after the initial batch and after each loop
                        size = _size5(env, st.budget.n_init + loop * per_loop, n_cells, made)
                        epochs = _epochs5(env, method, loop, plan.scale, train, made)
                        spent[1] += runs * epochs * 0.7 * size * cal["seconds_per_epoch_row"]
                        row["trainings"] += runs
            row["evaluation_seconds"] += spent[0]
            row["training_seconds"] += spent[1] + spent[2]
            row["mutation_seconds"] = row.get("mutation_seconds", 0.0) + spent[2]
            est.studies.append((st.name, spent[0], spent[1] + spent[2]))
    est.rows = list(by_env.values())
    est.notes.append("archive sizes at each retraining from the committed runs' logs where they reach that far, "
                     "else the evaluations so far (an upper bound); epochs per retraining as many as the committed "
                     "runs of the same scale, method, task and training stopped at (the slope rule; past the last "
                     "retraining they record, its epochs), else the epoch cap"
                     + (f"; the runs made so far in {runs_folder} count as committed" if made else ""))
    return est


def _training_key(train, scale: str) -> tuple[float, int]:
    """``(lr, max_epochs)`` of a run's training: ``train`` (a TrainConfig or its dict), else the scale's."""
    if train is None:
        budget = search_budget(scale)
        return (float(budget.lr), int(budget.epochs))
    get = train.get if isinstance(train, dict) else lambda k: getattr(train, k)
    return (float(get("lr")), int(get("max_epochs")))


def _runs_made(folder) -> tuple[dict, ...]:
    """What the estimate reads of the runs under ``folder`` (none if it is ``None`` or holds no run)."""
    if folder is None or not Path(folder).is_dir():
        return ()
    try:
        return tuple(_what_estimates_read(r) for r in load_runs(folder))
    except RunsError:
        return ()


def _variant_of(env: str, method: str, overrides: dict) -> str:
    """The variant name (:func:`~thesislib.qd.io.runs.variant`) of a study's variant ``overrides``."""
    return variant_tag(RunConfig(env=env, method=method, **overrides))


def _latent_share(env: str, method: str, variant_name: str = "", made=()) -> float:
    """The share of latent children in the committed (and ``made``) runs of ``method`` and its variant on
    ``env`` that counted them (issue 39's accounting; the median over runs), else 1 (every child: a
    bound; a mixing or a bookkeeping changes the share, so other variants' runs are not used)."""
    shares = [r["latent_share"] for r in _committed_runs5() + tuple(made)
              if (r["env"], r["method"], r.get("variant", "")) == (env, method, variant_name)
              and r.get("latent_share") is not None]
    return float(np.median(shares)) if shares else 1.0


def _epochs5(env: str, method: str, loop: int, scale: str, train: tuple[float, int], made=()) -> int:
    """The epochs the ``loop``-th retraining of a ``method`` run on ``env`` with training ``train``
    (:func:`_training_key`) takes: the median the committed runs (and ``made``) of the same scale, method,
    task and training record there; past the last retraining any of them records, the median of the
    last ones (loop 1 on: loop 0 has no held-out set); else the epoch cap."""
    recorded = [r["epochs"] for r in _committed_runs5() + tuple(made) if r["epochs"]
                and (r["env"], r["method"], r["scale"], r["train"]) == (env, method, scale, train)]
    cap = train[1]
    found = [epochs[loop] for epochs in recorded if len(epochs) > loop]
    if not found and loop > 0:
        found = [epochs[-1] for epochs in recorded if len(epochs) > 1]
    return min(int(np.median(found)), cap) if found else cap


def _size5(env: str, evaluations: int, n_cells: int, made=()) -> int:
    """The archive size a chapter-5 run has after ``evaluations`` (the committed runs' median, or a bound)."""
    found = [next(size for e, size in r["log"] if e >= evaluations) for r in _committed_runs5() + tuple(made)
             if r["env"] == env and r["log"][-1][0] >= evaluations]
    return int(np.median(found)) if found else min(n_cells, evaluations)


def _what_estimates_read(r: dict) -> dict:
    return {"env": r["env"], "method": r["method"], "scale": r["scale"], "variant": r.get("variant", ""),
            "train": _training_key(r.get("train"), r["scale"]),
            "log": [(e["evaluations"], e["size"]) for e in r["log"]],
            "epochs": [int(t["epochs"]) for t in r.get("reconstruction") or []],
            "latent_share": _share_of(r["log"], "latent")}


def _share_of(log: list[dict], kind: str) -> float | None:
    """The share of ``kind`` among a run's children after the initial batch (``None`` without counts)."""
    rows = [e.get("operators") for e in log if e.get("iteration", 0) > 0]
    if not rows or any(r is None for r in rows):
        return None
    made = sum(sum(c[0] for c in r.values()) for r in rows)
    return sum(r.get(kind, [0])[0] for r in rows) / made if made else None


@functools.cache
def _committed_runs5() -> tuple[dict, ...]:
    """What the estimate reads of every committed chapter-5 run, read once: ``env``, ``method``, ``scale``,
    ``log`` ``[(evaluations, size), ...]`` and ``epochs`` (of each retraining)."""
    runs5 = []
    for path in sorted((REPO_ROOT / "book" / "precomputed").glob("*.json")):
        try:
            runs, _ = read_precomputed(path)
        except ValueError:
            continue
        runs5.extend(_what_estimates_read(r) for r in runs)
    return tuple(runs5)
