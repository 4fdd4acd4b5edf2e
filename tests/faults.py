"""Fault injection for the test suite, kept out of the library's production path.

A worker that should die does so on a marker file: :data:`MARKER_VARIABLE` holds a path prefix
``P``. A worker that starts a chunk claims one file ``P.<k>`` (by deleting it: atomic, so each file
kills exactly one worker) and exits at once, as if killed. A file ``P.policy`` holding a number kills
every worker that gets a policy whose first parameter equals it, every time (a policy that crashes the
simulator).

The hook is installed in worker processes only, by the test's own executors: :class:`FaultyPool` (a
:class:`~thesislib.evaluation.pool.WorkerPool` whose workers start with :func:`install`), :func:`plain_pool` (a
plain ``ProcessPoolExecutor`` likewise) and :class:`FaultPlugin` (a Dask worker plugin). :func:`install`
wraps :func:`thesislib.evaluation.rollout.run_chunk` in the worker, which is the function every evaluation task
names; the library itself has no fault hook.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal

from thesislib.evaluation import rollout
from thesislib.evaluation.pool import WorkerPool

MARKER_VARIABLE = "THESISLIB_TEST_KILL_WORKER"


def maybe_die(params) -> None:
    """Exit this worker at once if a marker file says so (see the module docstring)."""
    prefix = os.environ.get(MARKER_VARIABLE)
    if not prefix:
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


def install() -> None:
    """In a worker process: every chunk first asks :func:`maybe_die`."""
    real = getattr(rollout.run_chunk, "__wrapped__", rollout.run_chunk)

    def run_chunk(info, params, *args, **kwargs):
        maybe_die(params)
        return real(info, params, *args, **kwargs)

    run_chunk.__wrapped__ = real
    rollout.run_chunk = run_chunk


def _start_worker() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as WorkerPool's own workers do
    install()


class FaultyPool(WorkerPool):
    """A :class:`~thesislib.evaluation.pool.WorkerPool` whose workers obey the marker files."""

    def _new(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self._max_workers, mp_context=multiprocessing.get_context("spawn"),
                                      initializer=_start_worker)


def plain_pool(workers: int = 2) -> cf.ProcessPoolExecutor:
    """A plain spawn ``ProcessPoolExecutor`` whose workers obey the marker files (it cannot restart)."""
    return cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=install)


try:
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # pragma: no cover
    WorkerPlugin = object


class FaultPlugin(WorkerPlugin):
    """A Dask worker plugin: the worker's chunks obey the marker files."""

    name = "thesislib-test-faults"

    def setup(self, worker) -> None:
        install()
