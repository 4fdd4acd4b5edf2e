"""A process pool that survives a lost worker.

A long search sends thousands of batches to its workers, and on a reader's
machine a worker can die: the kernel's OOM killer, a simulator that segfaults,
a stray ``kill``. A plain ``concurrent.futures.ProcessPoolExecutor`` is then
broken for good (``BrokenProcessPool``), and the whole run stops.
:class:`WorkerPool` is a process pool that :func:`thesislib.evaluate.evaluate`
can *restart*: it rebuilds the workers and re-runs the chunks the dead worker
took with it. Episodes are deterministic, so the batch's results are the ones an
undisturbed pool would have given. Each restart is counted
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
import os
import signal

__all__ = ["WorkerPool", "WorkerLost", "FAULT_MARKER_VARIABLE", "process_pool"]

#: Fault injection for the test suite: a path prefix ``P``. A worker that starts a chunk claims one
#: file ``P.<k>`` (by deleting it: atomic, so each file kills exactly one worker) and exits at once, as
#: if killed. A file ``P.policy`` holding a number kills every worker that gets a policy whose first
#: parameter equals it, every time (a policy that crashes the simulator). Unset: nothing happens.
FAULT_MARKER_VARIABLE = "THESISLIB_FAULT_KILL_WORKER"


class WorkerLost(RuntimeError):
    """Workers kept dying: the batch could not be finished."""


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def maybe_die(params) -> None:
    """The fault-injection hook (see :data:`FAULT_MARKER_VARIABLE`); a no-op in the main process."""
    prefix = os.environ.get(FAULT_MARKER_VARIABLE)
    if not prefix or multiprocessing.parent_process() is None:
        return
    folder, stem = os.path.split(prefix)
    try:
        names = sorted(os.listdir(folder or "."))
    except OSError:
        return
    for name in names:
        if name == f"{stem}.policy":
            with open(os.path.join(folder, name), encoding="utf-8") as fh:
                value = float(fh.read())
            if any(float(p[0]) == value for p in params):
                os._exit(70)
        elif name.startswith(f"{stem}.") and name[len(stem) + 1:].isdigit():
            try:
                os.unlink(os.path.join(folder, name))
            except OSError:
                continue  # another worker claimed it first
            os._exit(70)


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
