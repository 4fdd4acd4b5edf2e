"""What a chapter-4 plan costs: its collections' evaluations (to a stop size: from the committed logs,
extrapolated past their end) and its models' training."""

from __future__ import annotations

import numpy as np

from ....envs.registry import env_class
from ....paths import REPO_ROOT
from .. import chapter4_files
from .calibrate import calibration, speedup
from .report import Estimate, where

__all__ = ["estimate_chapter4"]


def estimate_chapter4(plan, workers: int = 1, dask: bool = False, sizes: dict | None = None) -> Estimate:
    """The cost of a :class:`~thesislib.qd.studies.chapter4.Chapter4Plan` on ``workers`` workers.
    ``sizes``: ``{study name: final collection size}`` (default: :func:`_committed_size4`, from the
    committed collections on its task under ``book/precomputed/chapter4``, else the cells of the grid at
    most); a study with a stop size trains on collections of that size, whatever ``sizes`` says."""

    est = Estimate(f"chapter 4 at {plan.scale} scale, studies {', '.join(s.name for s in plan.studies)}",
                   max(1, int(workers)), where(dask))
    sizes = dict(sizes or {})
    for st in plan.studies:
        cal = calibration(st.env, dask, "ae-fc", st.budget.latent)
        speed = speedup(est.workers, cal["scaling_2"])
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
