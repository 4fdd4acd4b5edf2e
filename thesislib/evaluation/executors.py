"""Where evaluations run: in process, on a restartable process pool, or on a Dask cluster.

:func:`as_executor` turns what a caller passes as ``executor`` (``None``, any
``concurrent.futures.Executor``, a Dask ``Client``) into something with
``submit``; a Dask client is asked once whether its workers run the pinned
numeric code (:mod:`thesislib.dispatch`), and one line names those that do not.

:func:`open_executor` is a context manager that gives ``None`` (serial), a
:class:`~thesislib.evaluation.pool.WorkerPool` (``workers > 1``) or a Dask ``Client``
(``scheduler``), and closes it on exit. An interrupted block abandons the
pool's queued work instead of waiting for it. A scheduler that does not answer
within ``connect_timeout`` seconds is :class:`SchedulerUnreachable`, one line.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import sys

from .. import dispatch
from .pool import process_pool

__all__ = ["SchedulerUnreachable", "open_executor", "as_executor", "worker_count"]


class SchedulerUnreachable(ValueError):
    """The Dask scheduler did not answer within the connection timeout."""


@contextlib.contextmanager
def open_executor(workers: int = 1, scheduler: str | None = None, connect_timeout: float = 10.0):
    """The executor of ``scheduler`` / ``workers`` (``None``: serial), closed on exit."""
    if scheduler:
        from distributed import Client  # optional (environment.txt): only for a cluster

        try:
            executor = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError) as err:
            raise SchedulerUnreachable(f"no Dask scheduler answered at {scheduler} within "
                                       f"{connect_timeout:g} s ({type(err).__name__})") from None
    elif workers and workers > 1:
        executor = process_pool(workers)  # spawn, restarted if a worker dies (thesislib.evaluation.pool)
    else:
        executor = None
    try:
        yield executor
    except BaseException:
        if executor is not None and not hasattr(executor, "close"):  # abandon the batch: cancel what is queued
            executor.shutdown(wait=True, cancel_futures=True)
            executor = None
        raise
    finally:
        if executor is not None:
            (executor.close if hasattr(executor, "close") else executor.shutdown)()


_CHECKED_CLIENTS: set = set()


def _worker_problems() -> list[str]:
    """On a Dask worker: where it does not run the pinned numeric code (:mod:`thesislib.dispatch`)."""
    import numpy  # noqa: F401  (so that its OpenBLAS is read; the worker may not have loaded it yet)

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


def worker_count(executor) -> int:
    """How many tasks ``executor`` (what :func:`as_executor` returned) runs at once: a pool's workers,
    a Dask cluster's worker threads as the scheduler counts them now; 1 in process."""
    if executor is None:
        return 1
    client = getattr(executor, "_client", None)  # distributed's ClientExecutor
    if client is not None:
        try:
            return max(1, sum(client.nthreads().values()))
        except Exception:  # a scheduler that cannot answer now: the batch still runs, in fewer tasks
            return 1
    return max(1, int(getattr(executor, "_max_workers", 1) or 1))


def as_executor(executor):
    """``None`` or an executor with ``submit`` for ``executor`` (a Dask ``Client`` gives its executor view)."""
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
