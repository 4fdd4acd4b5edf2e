"""Batch evaluation of policies on any ``concurrent.futures.Executor`` (thesis ch. 4-5's hot path).

``evaluate(env_name, params)`` runs one episode per parameter vector and
returns, per policy, its behaviour descriptor (continuous values and cell
index), the energy fitness, the episode length and a short trajectory. The
work goes wherever ``executor`` sends it:

* ``None``: in this process;
* a ``concurrent.futures.ProcessPoolExecutor`` (or any ``Executor``);
* a Dask ``distributed.Client`` (a ``LocalCluster`` or a scheduler address),
  through its ``concurrent.futures`` interface.

If a worker of a :class:`thesislib.evaluation.pool.WorkerPool` dies mid-batch, the pool is
restarted and the lost chunks run again (:func:`thesislib.evaluation.pool.run_chunks`;
:attr:`EvaluationBatch.restarts` counts it); a Dask cluster re-runs a lost
worker's tasks by itself.

Episodes are deterministic, so the results do not depend on the executor or
on how the batch is split. Three engines give bit-identical evaluations
(:mod:`thesislib.envs.registry`): ``engine="compiled"`` (the default, the
fastest) runs the Box2D tasks' episode loop in C++
(:mod:`thesislib.envs.compiled_box2d`; where the extension is not built, the
lean engine runs and one line says so), ``"lean"`` runs each episode in one
Python call, ``"gymnasium"`` steps the gymnasium environment. ``trace=False`` leaves the trajectories out,
which is what the search loops ask for: nothing reads them there, and they are
most of what a worker would send back. A simulator exception, or a parameter vector (or
action) with NaN or inf, gives a *failed* evaluation with its reason, counted
in :attr:`EvaluationBatch.n_failed`; it never stops the batch.

This module only dispatches: the episode and its failure rules are
:mod:`thesislib.evaluation.rollout`'s, the result types :mod:`thesislib.evaluation.outcomes`', the
executors :mod:`thesislib.evaluation.executors`' and the recovery :mod:`thesislib.evaluation.pool`'s.
"""

from __future__ import annotations

import functools

import numpy as np

from ..envs.registry import ENGINES, class_of, env_info
from .executors import as_executor, worker_count
from .outcomes import Evaluation, EvaluationBatch, failed
from .pool import run_chunks
from .rollout import rollout, run_chunk

__all__ = ["Evaluation", "EvaluationBatch", "rollout", "evaluate"]


def evaluate(env: str, params, executor=None, chunksize: int | None = None, progress: bool = False,
             engine: str = "compiled", trace: bool = True) -> EvaluationBatch:
    """Evaluate ``params`` ``(B, P)`` (or one ``(P,)`` vector) on environment ``env``.

    Args:
        env: an environment name or gymnasium id (see :mod:`thesislib.envs.registry`).
        engine: ``"compiled"`` (default), ``"lean"`` or ``"gymnasium"``; all give the same evaluations.
        trace: keep each episode's trajectory (:attr:`Evaluation.trace`); ``False`` sends less back.
        executor: ``None`` (in process), a ``concurrent.futures.Executor`` or a dask ``Client``.
        chunksize: policies per task (default: the batch split into about 4 tasks per worker).
        progress: show a tqdm progress bar (works in notebooks and terminals).

    Raises:
        ValueError: unknown environment or engine, or parameter vectors of the wrong length.
        TypeError: ``executor`` is not an executor.
    """
    info = env_info(env)
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(map(repr, ENGINES))}; got {engine!r}")
    if engine == "compiled":  # where it is not built, say so here (once), not in every worker
        getattr(class_of(info, engine), "check_built", lambda: True)()
    P = info.policy.check(params)
    P = P[None, :] if P.ndim == 1 else P
    pool = as_executor(executor)
    n = P.shape[0]
    if n == 0:
        return EvaluationBatch(info.name, [])
    if chunksize is None:
        chunksize = max(1, int(np.ceil(n / (4 * worker_count(pool))))) if pool is not None else n
    chunks = [P[i : i + chunksize] for i in range(0, n, int(chunksize))]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, desc=f"evaluating on {info.name}", unit="policy")
    fn = functools.partial(run_chunk, info, engine=engine, trace=trace)
    done = (lambda i: bar.update(len(chunks[i]))) if bar is not None else (lambda i: None)
    restarts = 0
    if pool is None:
        results = []
        for i, chunk in enumerate(chunks):
            results.append(fn(chunk))
            done(i)
    else:
        def lost(p):  # a policy that killed its worker twice
            return failed("worker process died evaluating this policy (twice)", len(class_of(info).descriptor.bins))

        results, restarts = run_chunks(pool, fn, chunks, info.name, lost, done)
    if bar is not None:
        bar.close()
    return EvaluationBatch(info.name, [e for chunk in results for e in chunk], restarts)
