"""What a chapter-5 plan costs: its runs' evaluations, retrainings (archive sizes and epochs from the
committed runs and those made so far) and latent mutation."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ....envs.registry import env_class
from ....paths import REPO_ROOT
from ...io.precomputed import read as read_precomputed
from ...io.runs import RunsError, load_runs
from ...io.runs import variant as variant_tag
from ...methods.config import RunConfig
from ...methods.registry import METHODS, table_latent
from ..chapter5 import search_budget
from .calibrate import calibration, mutation_seconds_per_child, speedup
from .report import Estimate, hours, where

__all__ = ["estimate_chapter5"]


def estimate_chapter5(plan, workers: int = 1, dask: bool = False, runs_folder=None,
                      loops: int | None = None) -> Estimate:
    """The cost of a :class:`~thesislib.qd.studies.chapter5.Chapter5Plan` on ``workers`` workers (the runs
    one after another, each batch spread over the workers, the retrainings in the main process).
    ``runs_folder``: runs of the plan made so far (a pilot), read as committed runs are; the estimate then
    also prices what is left of the plan and sets the runs' recorded time beside its own price of the same
    loops (:attr:`Estimate.check`). ``loops``: every run stopped at that loop (``--loops``: a stage)."""
    made = _runs_made(runs_folder)
    title = f"chapter 5 at {plan.scale} scale, studies {', '.join(s.name for s in plan.studies)}"
    est = Estimate(title + (f", every run to loop {loops}" if loops is not None else ""), max(1, int(workers)),
                   where(dask))
    by_env: dict[str, dict] = {}
    left = [0.0, 0.0]  # evaluation and training seconds of what the made runs have not done yet
    core = [0.0, 0.0]  # one core's seconds of the whole plan and of what is left (every run on one core)
    for st in plan.studies:
        target = st.budget.loops if loops is None else min(int(loops), st.budget.loops)
        for env in st.envs:
            base = env.replace("-mixed", "")
            latent = table_latent(base) if st.budget.latent is None else st.budget.latent
            cal = calibration(env, dask, "ae-fc", latent)
            speed = speedup(est.workers, cal["scaling_2"])
            row = by_env.setdefault(env, {"env": env, "evaluations": 0, "runs": 0,
                                          "rate": cal["evaluations_per_core_second"],
                                          "speedup": speed, "evaluation_seconds": 0.0, "training_seconds": 0.0,
                                          "trainings": 0, "epochs": st.budget.epochs, "mutation_seconds": 0.0})
            spent = [0.0, 0.0, 0.0]  # evaluations, training, latent mutation
            for method in st.methods:
                for overrides in (st.overrides(method, v) for v in st.variants):
                    cost = _RunCost(env, st, method, overrides, plan.scale, cal, latent, made)
                    ev, tr, mu = cost.seconds(target)
                    runs = st.seeds
                    row["runs"] += runs
                    row["evaluations"] += runs * cost.evaluations(target)
                    row["trainings"] += runs * cost.trainings(target)
                    if cost.trains:
                        row["epochs"] = max(row["epochs"], cost.train[1])  # the largest cap of the row's trainings
                    spent[0] += runs * ev / speed
                    spent[1] += runs * tr
                    spent[2] += runs * mu
                    core[0] += runs * (ev + tr + mu)
                    seeds = range(st.first_seed, st.first_seed + st.seeds)
                    reached = {r["seed"]: r for r in made if (r["env"], r["method"], r["variant"]) ==
                               (env, method, cost.variant) and r["seed"] in seeds}
                    for seed in seeds:
                        so_far = cost.seconds(min(reached[seed]["loops"], target)) if seed in reached else (0, 0, 0)
                        left[0] += (ev - so_far[0]) / speed
                        left[1] += (tr + mu) - (so_far[1] + so_far[2])
                        core[1] += (ev + tr + mu) - sum(so_far)
                    if reached:
                        est.check.append(_check_line(method, cost, list(reached.values())))
            row["evaluation_seconds"] += spent[0]
            row["training_seconds"] += spent[1] + spent[2]
            row["mutation_seconds"] += spent[2]
            est.studies.append((st.name, spent[0], spent[1] + spent[2]))
    est.rows = list(by_env.values())
    if made:
        est.left = (max(left[0], 0.0), max(left[1], 0.0))
    est.core_seconds = (core[0], max(core[1], 0.0) if made else None)
    est.notes.append("archive sizes at each retraining from the committed runs' logs where they reach that far, "
                     "else the evaluations so far (an upper bound); epochs per retraining as many as the committed "
                     "runs of the same scale, method, task and training stopped at, their mean (the slope rule; past "
                     "the last retraining they record, the mean of their retrainings), else the epoch cap"
                     + (f"; the runs made so far in {runs_folder} count as committed" if made else ""))
    return est


class _RunCost:
    """What one run of ``method`` (``overrides`` of a study ``st``) on ``env`` costs on one core, stopped at
    any loop: evaluations at the calibrated rate, a retraining after the initial batch and after each loop
    (``0.7 x archive size`` training rows x epochs x the calibrated seconds per epoch-row), and its latent
    children's mutation (eq. 5.7's Jacobian, at the counted share of latent children)."""

    def __init__(self, env, st, method, overrides, scale, cal, latent, made):
        self.env, self.budget, self.cal, self.made = env, st.budget, cal, made
        self.method, self.scale = method, scale
        self.variant = _variant_of(env, method, overrides)
        self.per_loop = st.budget.batch_size * st.budget.iterations_per_loop
        self.n_cells = env_class(env).descriptor.n_cells
        spec = METHODS[method]
        self.trains = spec.uses_model and spec.model != "pca"
        self.mutates = spec.latent and spec.model != "pca" and spec.scalings[0] != "none"  # PoMS-no-jacobian:
        # no Jacobian to compute
        self.train = _training_key(overrides.get("train"), scale)
        if self.mutates:
            self.child_seconds = mutation_seconds_per_child(env, latent) * _latent_share(env, method, self.variant,
                                                                                        made)

    def evaluations(self, loops: int) -> int:
        return self.budget.n_init + loops * self.per_loop

    def trainings(self, loops: int) -> int:
        return loops + 1 if self.trains else 0

    @functools.cache
    def seconds(self, loops: int) -> tuple[float, float, float]:
        """``(evaluation, training, latent mutation)`` seconds on one core for the run stopped at ``loops``."""
        evaluation = self.evaluations(loops) / self.cal["evaluations_per_core_second"]
        mutation = loops * self.per_loop * self.child_seconds if self.mutates else 0.0
        training = 0.0
        for loop in range(self.trainings(loops)):
            size = _size5(self.env, self.budget.n_init + loop * self.per_loop, self.n_cells, self.made)
            epochs = _epochs5(self.env, self.method, loop, self.scale, self.train, self.made)
            training += epochs * 0.7 * size * self.cal["seconds_per_epoch_row"]
        return evaluation, training, mutation


def _check_line(method: str, cost: _RunCost, runs: list[dict]) -> str:
    """The runs of one method made so far: their recorded core time beside this estimate's price of the
    same loops on one core (the rates are this machine's calibration; the epochs and sizes partly the
    runs' own)."""
    recorded = sum(sum(r["timing"].values()) for r in runs)
    priced = sum(sum(cost.seconds(r["loops"])) for r in runs)  # the loops their time covers
    loops = sorted({r["loops"] for r in runs})
    reach = f"loop {loops[0]}" if len(loops) == 1 else f"loops {loops[0]} to {loops[-1]}"
    label = method + (f" ({cost.variant})" if cost.variant else "")
    ratio = f" (x{recorded / priced:.2f})" if priced > 0 else ""
    rates = [cost.evaluations(r["loops"]) / r["timing"]["rollouts"] for r in runs if r["timing"].get("rollouts")]
    pace = (f"; rollouts at {min(rates):.0f} to {max(rates):.0f} evaluations per second (calibrated: "
            f"{cost.cal['evaluations_per_core_second']:.0f})" if rates else "")
    return (f"{label}: {len(runs)} run{'s' if len(runs) > 1 else ''} made, at {reach}: recorded {hours(recorded)}, "
            f"priced {hours(priced)} on one core{ratio}{pace}")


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
    (:func:`_training_key`) takes: the mean the committed runs (and ``made``) of the same scale, method,
    task and training record there; past the last retraining any of them records, the mean of all their
    retrainings from loop 1 on (loop 0 has no held-out set); else the epoch cap. The mean, not the
    median: under the slope rule one retraining in ten can take ten to a hundred times the others
    (issue 39's row (b): 100 epochs at most retrainings, 831 to 20,000 at a few), and the study's cost
    is their sum."""
    recorded = [r["epochs"] for r in _committed_runs5() + tuple(made) if r["epochs"]
                and (r["env"], r["method"], r["scale"], r["train"]) == (env, method, scale, train)]
    cap = train[1]
    found = [epochs[loop] for epochs in recorded if len(epochs) > loop]
    if not found and loop > 0:
        found = [e for epochs in recorded for e in epochs[1:]]
    return min(int(round(np.mean(found))), cap) if found else cap


def _size5(env: str, evaluations: int, n_cells: int, made=()) -> int:
    """The archive size a chapter-5 run has after ``evaluations`` (the committed runs' median, or a bound)."""
    found = [next(size for e, size in r["log"] if e >= evaluations) for r in _committed_runs5() + tuple(made)
             if r["env"] == env and r["log"][-1][0] >= evaluations]
    return int(np.median(found)) if found else min(n_cells, evaluations)


def _what_estimates_read(r: dict) -> dict:
    return {"env": r["env"], "method": r["method"], "scale": r["scale"], "variant": r.get("variant", ""),
            "seed": r.get("seed"), "loops": r.get("loops"), "timing": dict(r.get("timing") or {}),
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
