"""Chapter 4's measurements of finished collections: the autoencoder studies and the collection diagnostics.

:func:`model_study` trains one autoencoder (AE-FC, AE-CNN, VAE or Lipschitz AE) on
one finished collection, read from its checkpoint, and returns what chapter 4
plots and judges: the training and held-out losses per epoch (Fig. 4.7) and
T(z) (eq. 4.2) over the latent plane (Figs. 4.5-4.6), summarised. It is what the
notebook does per collection and model, as a job of its own: :func:`run_model_jobs`
writes one small JSON file per job, skips jobs whose file exists (so a second call
resumes), and records a job that fails and goes on.

:func:`collection_diagnostics` gives a collection's size curve, its mean distance
to neighbours (Fig. 4.3) and the spread of its parameter correlations (Fig. 4.4),
the latter also over a fixed number of elites, since it shrinks with the sample
size even between independent parameters.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ...envs.registry import env_info
from ...files import atomic_write_text, one_line
from ...manifold import make_model, train, transformation_map
from ...seeding import seeded_torch
from ..core.metrics import correlation_spread, neighbour_distance_map, parameter_correlation
from ..io import checkpoints
from .chapter4 import Chapter4Study, collection_finished, train_config

__all__ = ["model_study", "run_model_jobs", "collection_diagnostics"]


def _round(values, digits: int = 6) -> list[float]:
    return [float(f"{float(v):.{digits}g}") for v in values]


def model_study(archive, model_name: str, study: Chapter4Study) -> dict:
    """Train ``model_name`` on ``archive``'s elites at ``study``'s budget (torch's generator seeded 0 for
    the initial weights, as in the notebook); the losses per epoch and T(z) summarised."""
    spec = env_info(study.env).policy
    t0 = time.perf_counter()
    with seeded_torch(0):
        model = make_model(model_name, spec, study.budget.latent)
    history = train(model, archive.params, train_config(study.budget), order=archive.ids)
    t_train = time.perf_counter() - t0
    T = transformation_map(model, archive.params, n=study.budget.grid_points)[0]
    logT = np.log10(np.maximum(T, 1e-300))
    return {"model": model_name, "size": int(archive.size), "epochs": len(history.test),
            "stopped_early": bool(history.stopped_early), "train": _round(history.train), "test": _round(history.test),
            "median_T": float(np.median(T)),
            "log10_T_quantiles": _round(np.quantile(logT, [0.05, 0.25, 0.5, 0.75, 0.95])),
            "train_seconds": round(t_train, 2), "seconds": round(time.perf_counter() - t0, 2)}


def _collection_jobs(args) -> list[tuple[str, bool, dict | None]]:
    """The model jobs of one collection (in a worker): ``[(name, ok, summary or {"error": line}), ...]``;
    each result file written as its job finishes. One torch thread: the same numbers on any machine."""
    import torch

    root, folder, todo, study = args
    torch.set_num_threads(1)
    try:
        run = checkpoints.resume(Path(root) / folder)
        if not collection_finished(run, study):
            raise ValueError(f"the collection is unfinished for study {study.name} (loop {run.loop}, "
                             f"{run.archive.size} elites): "
                             "run its collection job first")
    except Exception as err:
        return [(f"{folder} {m}", False, {"error": one_line(err)}) for m, _ in todo]
    out = []
    for model, result in todo:
        try:
            summary = model_study(run.archive, model, study)
            target = Path(root) / result
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(target, json.dumps(summary, separators=(",", ":")))
        except Exception as err:  # this job's own fault (a failed training, a full disk): recorded, the others go on
            out.append((f"{folder} {model}", False, {"error": one_line(err)}))
            continue
        out.append((f"{folder} {model}", True, summary))
    return out


def run_model_jobs(jobs, root, executor=None, report: Callable[[str, bool], None] | None = None
                   ) -> tuple[int, list[str]]:
    """Run :func:`~thesislib.qd.studies.chapter4.model_jobs`' ``jobs`` on the collections in ``root``,
    one collection per task on ``executor`` (anything with ``submit``; ``None``: here); returns
    ``(done, failed lines)``. A job whose result file exists is skipped (counted as done); a collection
    that is missing or unfinished fails its jobs, with the reason; the others go on."""
    root = Path(root)
    report = report or (lambda line, ok: None)
    done, failed, groups = 0, [], {}
    for folder, model, result, study in jobs:
        if (root / result).exists():
            done += 1
            continue
        groups.setdefault(folder, (study, []))[1].append((model, result))
    tasks = [(str(root), folder, todo, study) for folder, (study, todo) in groups.items()]
    if executor is None:
        results = map(_collection_jobs, tasks)
    else:
        futures = [executor.submit(_collection_jobs, t) for t in tasks]
        results = (f.result() for f in futures)
    k = done
    for lines in results:
        for name, ok, summary in lines:
            k += 1
            if ok:
                done += 1
                report(f"[{k}/{len(jobs)}] {name}: {summary['epochs']} epochs, median T {summary['median_T']:.2e}, "
                       f"{summary['seconds']:.0f} s", True)
            else:
                failed.append(f"{name}: {summary['error']}")
                report(f"[{k}/{len(jobs)}] {name}: FAILED ({summary['error']})", False)
    return done, failed


def collection_diagnostics(archive, log, n_equal: int, seed: int) -> dict:
    """A collection's size per iteration, neighbour distance and correlation spread; ``n_equal``: the number
    of elites the equal-size spread is taken over (drawn with generator seed ``seed``)."""
    nd = neighbour_distance_map(archive)
    with np.errstate(invalid="ignore"):
        sigma_all = correlation_spread(parameter_correlation(archive))
        sigma_equal = correlation_spread(parameter_correlation(archive, elites=n_equal, seed=seed))
    return {"size": int(archive.size), "n_cells": int(archive.descriptor.n_cells),
            "log": [[int(e.evaluations), int(e.size)] for e in log],
            "neighbour_distance": float(np.nanmean(nd)) if np.isfinite(nd).any() else None,
            "with_neighbours": int(np.isfinite(nd).sum()), "sigma": float(sigma_all),
            "sigma_equal": float(sigma_equal), "n_equal": int(n_equal)}
