"""Batch evaluation of policies on any ``concurrent.futures.Executor`` (thesis ch. 4-5's hot path).

``evaluate(env_name, params)`` runs one episode per parameter vector and
returns, per policy, its behaviour descriptor (continuous values and cell
index), the energy fitness, the episode length and a short trajectory. The
work goes wherever ``executor`` sends it:

* ``None``: in this process;
* a ``concurrent.futures.ProcessPoolExecutor`` (or any ``Executor``);
* a Dask ``distributed.Client`` (a ``LocalCluster`` or a scheduler address),
  through its ``concurrent.futures`` interface.

If a worker of a :class:`thesislib.pool.WorkerPool` dies mid-batch, the pool is
restarted and the lost chunks run again (:attr:`EvaluationBatch.restarts`
counts it); a Dask cluster re-runs a lost worker's tasks by itself.

Episodes are deterministic, so the results do not depend on the executor or
on how the batch is split. ``engine="lean"`` (the default) runs each episode in
one call of the environment's lean runner, ``engine="gymnasium"`` steps the
gymnasium environment; both give bit-identical evaluations
(:mod:`thesislib.envs.registry`). ``trace=False`` leaves the trajectories out,
which is what the search loops ask for: nothing reads them there, and they are
most of what a worker would send back. A simulator exception, or a parameter vector (or
action) with NaN or inf, gives a *failed* evaluation with its reason, counted
in :attr:`EvaluationBatch.n_failed`; it never stops the batch.

Energy fitness (§5.4): ``R = -sum_t sum_j |qdd_j(t)|``, with joint
accelerations from consecutive joint velocities.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import sys
import threading
from collections import Counter
from dataclasses import dataclass

import numpy as np

from .envs.lean_bipeds import NonFiniteAction
from .envs.registry import ENGINES, EnvInfo, env_info, instantiate
from .pool import maybe_die

__all__ = ["Evaluation", "EvaluationBatch", "rollout", "evaluate"]

_TRACE_EVERY = 5
# One environment per thread, name and engine: a Dask worker may run several threads, and two episodes
# must never share a simulator.
_LOCAL = threading.local()


def _cache() -> dict:
    cache = getattr(_LOCAL, "envs", None)
    if cache is None:
        cache = _LOCAL.envs = {}
    return cache
_NO_TRACE = np.zeros((0, 2))


@dataclass(frozen=True)
class Evaluation:
    """One policy's episode.

    Attributes:
        cell: archive cell index (-1 for a failed evaluation).
        descriptor: ``(k,)`` continuous behaviour values (NaN if failed).
        fitness: energy fitness ``-sum |qdd|`` (NaN if failed).
        length: episode length in steps.
        ok: the episode ran to its end.
        reason: why it failed, or ``None``.
        trace: ``(t, 2)`` every 5th position of the environment's trace point (``(0, 2)`` when
            not asked for, or failed).
    """

    cell: int
    descriptor: np.ndarray
    fitness: float
    length: int
    ok: bool
    reason: str | None
    trace: np.ndarray

    def same_as(self, other: "Evaluation") -> bool:
        """Exact equality of every field (for determinism checks)."""
        return (self.cell == other.cell and self.length == other.length and self.ok == other.ok
                and self.reason == other.reason
                and np.array_equal(self.descriptor, other.descriptor, equal_nan=True)
                and (self.fitness == other.fitness or (np.isnan(self.fitness) and np.isnan(other.fitness)))
                and np.array_equal(self.trace, other.trace))


@dataclass
class EvaluationBatch:
    """The evaluations of a batch, in input order, with array views for the archive."""

    env: str
    items: list[Evaluation]
    #: times the process pool lost a worker and was restarted during this batch (see :mod:`thesislib.pool`)
    restarts: int = 0

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i) -> Evaluation:
        return self.items[i]

    @property
    def cells(self) -> np.ndarray:
        """``(B,)`` cell indices (-1 for failed evaluations)."""
        return np.array([e.cell for e in self.items], dtype=np.int64)

    @property
    def descriptors(self) -> np.ndarray:
        """``(B, k)`` behaviour values."""
        return np.stack([e.descriptor for e in self.items])

    @property
    def fitness(self) -> np.ndarray:
        return np.array([e.fitness for e in self.items])

    @property
    def lengths(self) -> np.ndarray:
        return np.array([e.length for e in self.items], dtype=np.int64)

    @property
    def ok(self) -> np.ndarray:
        return np.array([e.ok for e in self.items], dtype=bool)

    @property
    def n_failed(self) -> int:
        return int((~self.ok).sum())

    @property
    def failure_reasons(self) -> Counter:
        return Counter(e.reason for e in self.items if not e.ok)


def _failed(reason: str, k: int) -> Evaluation:
    return Evaluation(-1, np.full(k, np.nan), float("nan"), 0, False, reason, np.zeros((0, 2)))


def rollout(env, info, params: np.ndarray, trace: bool = True) -> Evaluation:
    """Run one episode of the MLP policy ``params`` (P,) on ``env``; never raises for bad physics.

    ``env`` is either engine's environment (:func:`~thesislib.envs.registry.make_env`): one with an
    ``episode`` method runs the episode in one call, any other is stepped here (:func:`_stepped_episode`).
    Both then go through the same failure rules.
    """
    spec = info.policy
    k = len(env.descriptor.bins)
    if not np.all(np.isfinite(params)):
        return _failed("non-finite parameters", k)
    layers = spec.unflatten(params)
    run = env.episode if hasattr(env, "episode") else lambda *args: _stepped_episode(env, *args)
    try:
        values, accel, length, points = run(spec, layers, trace, _TRACE_EVERY)
    except NonFiniteAction:
        return _failed("non-finite action", k)
    except Exception as exc:  # a crashing simulator is one failed evaluation, not a failed batch
        _drop_cached(env)  # its state may be broken: build a fresh one next time
        return _failed(f"simulator error: {type(exc).__name__}: {exc}", k)
    if not np.all(np.isfinite(values)):
        return _failed("non-finite behaviour descriptor", k)
    return Evaluation(env.descriptor.index(values), values, -accel / info.dt, length, True, None,
                      np.asarray(points, dtype=np.float64) if trace else _NO_TRACE)


def _stepped_episode(env, spec, layers, keep_trace: bool, trace_every: int):
    """The reference engine: step ``env`` with the MLP; the same ``(values, accel, length, points)`` as ``episode``."""
    obs, _ = env.reset()
    prev = env.joint_speeds()
    accel = 0.0
    points = [env.trace()]
    zero = np.zeros(spec.act_dim)
    length = 0
    for t in range(env.max_steps):
        action = spec.act(layers, obs) if t < env.act_steps else zero
        if not math.isfinite(action.sum()):
            raise NonFiniteAction
        obs, _, terminated, truncated, _ = env.step(action)
        speeds = env.joint_speeds()
        accel += float(np.abs(speeds - prev).sum())
        prev = speeds
        length = t + 1
        if keep_trace and length % trace_every == 0:
            points.append(env.trace())
        if terminated or truncated:
            break
    values = env.behaviour()
    points.append(env.trace())
    return values, accel, length, points


def _drop_cached(env) -> None:
    cache = _cache()
    for key, cached in list(cache.items()):
        if cached is env:
            del cache[key]


def _run_chunk(info: EnvInfo, params: np.ndarray, engine: str = "lean", trace: bool = True) -> list[Evaluation]:
    """Worker: evaluate a ``(b, P)`` chunk with this thread's environment for ``info`` on ``engine``.

    The worker gets the :class:`EnvInfo` itself, not a name, so environments registered in the main
    process only (:func:`~thesislib.envs.registry.register_env`) work here too.
    """
    maybe_die(params)  # fault injection for the test suite; nothing unless THESISLIB_FAULT_KILL_WORKER is set
    key = (info.name, info.factory, info.lean, repr(sorted(info.kwargs.items())), engine)
    out = []
    for p in params:
        cache = _cache()
        env = cache.get(key)
        if env is None:
            env = cache[key] = instantiate(info, engine)
        out.append(rollout(env, info, p, trace))
    return out


_CHECKED_CLIENTS: set = set()


def _worker_problems() -> list[str]:
    """On a Dask worker: where it does not run the pinned numeric code (:mod:`thesislib.dispatch`)."""
    import numpy  # noqa: F401  (so that its OpenBLAS is read)

    from . import dispatch

    return dispatch.problems()


def _check_dask_workers(client) -> None:
    """One line, once per client, naming the Dask workers whose numeric code paths are not the pinned
    ones (a worker started without the pins in its environment follows its own CPU)."""
    if id(client) in _CHECKED_CLIENTS:
        return
    _CHECKED_CLIENTS.add(id(client))
    try:
        found = {addr: p for addr, p in client.run(_worker_problems).items() if p}
    except Exception:  # a worker that cannot answer is the scheduler's business, not this check's
        return
    if found:
        addr, problems = next(iter(found.items()))
        print(f"thesislib: {len(found)} Dask worker(s) do not run the pinned numeric code (e.g. {addr}: "
              f"{'; '.join(problems)}); their results follow their CPU. Start workers with "
              "`env $(python -m thesislib dispatch) dask worker ...`", file=sys.stderr)


def _as_executor(executor):
    if executor is None or isinstance(executor, cf.Executor):
        return executor
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover
        Client = ()
    if Client and isinstance(executor, Client):
        _check_dask_workers(executor)
        return executor.get_executor(pure=False)  # every batch is computed anew, as on a process pool
    raise TypeError(
        f"executor must be None, a concurrent.futures.Executor or a dask distributed.Client; "
        f"got {type(executor).__name__}"
    )


def evaluate(env: str, params, executor=None, chunksize: int | None = None, progress: bool = False,
             engine: str = "lean", trace: bool = True) -> EvaluationBatch:
    """Evaluate ``params`` ``(B, P)`` (or one ``(P,)`` vector) on environment ``env``.

    Args:
        env: an environment name or gymnasium id (see :mod:`thesislib.envs.registry`).
        engine: ``"lean"`` (default) or ``"gymnasium"``; both give the same evaluations.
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
    P = info.policy.check(params)
    P = P[None, :] if P.ndim == 1 else P
    pool = _as_executor(executor)
    n = P.shape[0]
    if n == 0:
        return EvaluationBatch(info.name, [])
    if chunksize is None:
        workers = getattr(pool, "_max_workers", None) or 2
        chunksize = max(1, int(np.ceil(n / (4 * workers)))) if pool is not None else n
    chunks = [P[i : i + chunksize] for i in range(0, n, int(chunksize))]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, desc=f"evaluating on {info.name}", unit="policy")
    results: list[list[Evaluation]] = [None] * len(chunks)  # type: ignore[list-item]
    if pool is None:
        for i, chunk in enumerate(chunks):
            results[i] = _run_chunk(info, chunk, engine, trace)
            if bar is not None:
                bar.update(len(chunk))
    else:
        restarts = _run_on_pool(pool, info, chunks, engine, trace, results, bar)
    if bar is not None:
        bar.close()
    return EvaluationBatch(info.name, [e for chunk in results for e in chunk],
                           restarts if pool is not None else 0)


def _run_on_pool(pool, info: EnvInfo, chunks, engine: str, trace: bool, results: list, bar) -> int:
    """Run ``chunks`` on ``pool`` into ``results``; re-run what a lost worker took (see :mod:`thesislib.pool`).

    A first loss restarts the pool and re-runs the lost chunks. A second one in the same batch may be
    a policy that crashes its worker every time (episodes are deterministic): the lost policies then
    run one at a time, so a worker that dies points at its policy. Such a policy gets a second try;
    if it kills a worker again it becomes a failed evaluation. More than ``max_restarts`` such
    policies in one batch is :class:`~thesislib.pool.WorkerLost`. Returns the pool restarts.
    """
    from concurrent.futures.process import BrokenProcessPool

    from .envs.registry import class_of
    from .pool import WorkerLost

    name = info.name
    todo = list(range(len(chunks)))
    restarts = 0
    while todo:
        futures: dict = {}
        try:
            for i in todo:  # a pool broken by an earlier batch fails here already
                futures[pool.submit(_run_chunk, info, chunks[i], engine, trace)] = i
            for fut in cf.as_completed(futures):
                i = futures[fut]
                results[i] = fut.result()
                if bar is not None:
                    bar.update(len(chunks[i]))
            return restarts
        except BrokenProcessPool:
            for fut, i in futures.items():  # chunks that finished before the worker died keep their results
                if results[i] is None and fut.done() and not fut.cancelled() and fut.exception() is None:
                    results[i] = fut.result()
                    if bar is not None:
                        bar.update(len(chunks[i]))
            todo = [i for i in todo if results[i] is None]
            if not hasattr(pool, "restart"):
                raise WorkerLost(f"a worker of the process pool died while evaluating on {name}; a plain "
                                 f"ProcessPoolExecutor cannot recover: use thesislib.pool.WorkerPool, which "
                                 f"restarts its workers") from None
            pool.restart()
            restarts += 1
            if restarts >= 2:
                break
        except BaseException as err:
            for fut in futures:  # leave nothing of an abandoned batch running
                fut.cancel()
            if type(err).__name__ == "KilledWorker":  # Dask gave up on a task after its allowed failures
                raise WorkerLost(f"the Dask cluster lost a worker on every try of a task on {name}: "
                                 f"{str(err).splitlines()[0]}") from None
            raise
    k = len(class_of(info).descriptor.bins)
    blamed = 0
    for i in todo:  # one policy at a time: a worker that dies now names its policy
        out = []
        for p in chunks[i]:
            for _attempt in (1, 2):
                try:
                    out.extend(pool.submit(_run_chunk, info, p[None, :], engine, trace).result())
                    break
                except BrokenProcessPool:
                    pool.restart()
                    restarts += 1
            else:
                blamed += 1
                if blamed > pool.max_restarts:
                    raise WorkerLost(f"{blamed} policies killed their process-pool worker twice each in one batch "
                                     f"on {name} (max_restarts={pool.max_restarts}); giving up (out of memory? or "
                                     f"workers that cannot start: a script needs `if __name__ == '__main__':`)")
                out.append(_failed("worker process died evaluating this policy (twice)", k))
        results[i] = out
        if bar is not None:
            bar.update(len(chunks[i]))
    return restarts
