"""A process pool that survives a lost worker.

A long search sends thousands of batches to its workers, and on a reader's
machine a worker can die: the kernel's OOM killer, a simulator that segfaults,
a stray ``kill``. A plain ``concurrent.futures.ProcessPoolExecutor`` is then
broken for good (``BrokenProcessPool``), and the whole run stops.
:class:`WorkerPool` is a process pool that can *restart*: it rebuilds the
workers, and :func:`run_chunks` (through which :func:`thesislib.evaluation.evaluate`
sends every batch to an executor) re-runs the chunks the dead worker took with it. Episodes are deterministic, so the
batch's results are the ones an undisturbed pool would have given. Each restart is counted
(:attr:`WorkerPool.restarts`, and ``EvaluationBatch.restarts`` per batch). A
second loss in one batch may be a policy that crashes its simulator every time:
the lost policies then run one at a time, and one that kills its worker twice
becomes a failed evaluation; a batch with more than ``max_restarts`` such
policies stops with :class:`WorkerLost`, one line naming what happened.

Workers start with ``spawn`` (forking after torch has run can deadlock them) and
ignore SIGINT, so Ctrl-C reaches the main process alone, which stops the run
cleanly (:mod:`thesislib.cli`). A Dask cluster needs none of this: its
scheduler re-runs the tasks of a lost worker by itself.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import signal
from concurrent.futures.process import BrokenProcessPool
from typing import Callable

__all__ = ["WorkerPool", "WorkerLost", "process_pool", "run_chunks"]

class WorkerLost(RuntimeError):
    """Workers kept dying: the batch could not be finished."""


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class WorkerPool(cf.Executor):
    """A ``spawn`` process pool with :meth:`restart` (see the module docstring).

    Args:
        workers: number of worker processes.
        max_restarts: restarts allowed within one batch before :class:`WorkerLost`.
    """

    def __init__(self, workers: int = 2, max_restarts: int = 3):
        if int(workers) < 1:
            raise ValueError(f"workers must be a positive integer; got {workers!r}")
        if int(max_restarts) < 0:
            raise ValueError(f"max_restarts must be 0 or more; got {max_restarts!r}")
        self._max_workers = int(workers)  # the name ProcessPoolExecutor uses; evaluate() sizes chunks by it
        self.max_restarts = int(max_restarts)
        self.restarts = 0
        self._pool = self._new()

    def _new(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self._max_workers, mp_context=multiprocessing.get_context("spawn"),
                                      initializer=_ignore_sigint)

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        return self._pool.submit(fn, *args, **kwargs)

    def map(self, fn, *iterables, timeout=None, chunksize=1):
        return self._pool.map(fn, *iterables, timeout=timeout, chunksize=chunksize)

    def restart(self) -> None:
        """Replace the (broken) workers by fresh ones."""
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._new()
        self.restarts += 1

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)


def process_pool(workers: int = 2) -> WorkerPool:
    """A :class:`WorkerPool` of ``workers`` processes (spawned, restarted if a worker dies).

    Runs set their own torch thread count while they run (``RunConfig.torch_threads``, default 1):
    with one thread per core instead, two Kicker PoMS runs side by side on two cores spent 66 % of
    their time outside rollouts instead of 7-8 % and took 2.5x as long
    (``benchmarks/poms_time_split.py``)."""
    return WorkerPool(workers)


def run_chunks(pool, fn: Callable, chunks: list, name: str, lost: Callable,
               done: Callable | None = None) -> tuple[list, int]:
    """``[fn(chunk) for chunk in chunks]`` on ``pool`` (any executor), re-running what a lost worker took.

    ``fn(chunk)`` returns one result per policy of ``chunk`` (a ``(b, P)`` array); ``lost(p)`` is the
    result of a policy that killed its worker twice; ``done(i)`` is called as chunk ``i`` completes;
    ``name`` (the environment) goes into the errors. Returns ``(results per chunk, pool restarts)``.

    A first loss restarts the pool and re-runs the lost chunks. A second one in the same batch may be
    a policy that crashes its worker every time (episodes are deterministic): the lost policies then
    run one at a time, so a worker that dies points at its policy. Such a policy gets a second try;
    if it kills a worker again it becomes ``lost(p)``. More than ``max_restarts`` such policies in one
    batch is :class:`WorkerLost`, as is a plain ``ProcessPoolExecutor`` that lost a worker (it cannot
    restart) or a Dask task that lost its worker on every try.
    """
    done = done or (lambda i: None)
    results: list = [None] * len(chunks)
    todo = list(range(len(chunks)))
    restarts = 0
    while todo:
        futures: dict = {}
        try:
            for i in todo:  # a pool broken by an earlier batch fails here already
                futures[pool.submit(fn, chunks[i])] = i
            for fut in cf.as_completed(futures):
                i = futures[fut]
                results[i] = fut.result()
                done(i)
            return results, restarts
        except BrokenProcessPool:
            for fut, i in futures.items():  # chunks that finished before the worker died keep their results
                if results[i] is None and fut.done() and not fut.cancelled() and fut.exception() is None:
                    results[i] = fut.result()
                    done(i)
            todo = [i for i in todo if results[i] is None]
            if not hasattr(pool, "restart"):
                raise WorkerLost(f"a worker of the process pool died while evaluating on {name}; a plain "
                                 f"ProcessPoolExecutor cannot recover: use thesislib.evaluation.pool.WorkerPool, which "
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
    blamed = 0
    for i in todo:  # one policy at a time: a worker that dies now names its policy
        out = []
        for p in chunks[i]:
            for _attempt in (1, 2):
                try:
                    out.extend(pool.submit(fn, p[None, :]).result())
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
                out.append(lost(p))
        results[i] = out
        done(i)
    return results, restarts
