"""This machine's rates, measured once and cached: evaluations per core-second, the 2-worker speed-up,
training and latent-mutation seconds (see :mod:`thesislib.qd.studies.estimate` for what each measures)."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from .... import dispatch
from ....envs import compiled_box2d
from ....envs.registry import env_info
from ....evaluation import evaluate
from ....evaluation.pool import process_pool
from ....files import atomic_write_text
from ....manifold import TrainConfig, make_model, train, transformation_map
from ....policies import init_uniform
from ....seeding import seeded_torch
from ...core.latent import LatentMutation
from ...methods.build import make_run
from ...methods.config import RunConfig

__all__ = ["CALIBRATION_VERSION", "ROUNDS", "ROUND_SECONDS", "BATCH", "cache_path", "machine_key", "calibration",
           "mutation_seconds_per_child", "speedup"]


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


def speedup(workers: int, scaling_2: float) -> float:
    """Speed-up of ``workers`` over one core, at the efficiency measured with 2."""
    if workers <= 1:
        return 1.0
    return workers * min(1.0, scaling_2 / 2)
