"""One policy's episode, the worker side of :func:`thesislib.evaluation.evaluate`.

:func:`rollout` runs the MLP policy of one parameter vector on an environment of
either engine and applies the failure rules: NaN or inf parameters, a
non-finite action (:class:`~thesislib.envs.episode.NonFiniteAction`), a simulator
exception or a non-finite behaviour give a failed
:class:`~thesislib.evaluation.outcomes.Evaluation` with its reason, never an exception.
:func:`run_chunk` evaluates a ``(b, P)`` chunk with this thread's cached
environment: what a pool worker or a Dask task runs.

Energy fitness (§5.4): ``R = -sum_t sum_j |qdd_j(t)|``, with joint
accelerations from consecutive joint velocities (``-accel / dt``).
"""

from __future__ import annotations

import threading

import numpy as np

from ..envs.episode import TRACE_EVERY, NonFiniteAction, stepped_episode
from ..envs.registry import EnvInfo, instantiate
from .outcomes import Evaluation, failed

__all__ = ["rollout", "run_chunk"]

_NO_TRACE = np.zeros((0, 2))
# One environment per thread, name and engine: a Dask worker may run several threads, and two episodes
# must never share a simulator.
_LOCAL = threading.local()


def _cache() -> dict:
    cache = getattr(_LOCAL, "envs", None)
    if cache is None:
        cache = _LOCAL.envs = {}
    return cache


def rollout(env, info, params: np.ndarray, trace: bool = True) -> Evaluation:
    """Run one episode of the MLP policy ``params`` (P,) on ``env``; never raises for bad physics.

    ``env`` is either engine's environment (:func:`~thesislib.envs.registry.make_env`): one with an
    ``episode`` method runs the episode in one call, any other is stepped
    (:func:`~thesislib.envs.episode.stepped_episode`). Both then go through the same failure rules.
    """
    spec = info.policy
    k = len(env.descriptor.bins)
    if not np.all(np.isfinite(params)):
        return failed("non-finite parameters", k)
    layers = spec.unflatten(params)
    run = env.episode if hasattr(env, "episode") else lambda *args: stepped_episode(env, *args)
    try:
        values, accel, length, points = run(spec, layers, trace, TRACE_EVERY)
    except NonFiniteAction:
        return failed("non-finite action", k)
    except Exception as exc:  # a crashing simulator is one failed evaluation, not a failed batch
        _drop_cached(env)  # its state may be broken: build a fresh one next time
        return failed(f"simulator error: {type(exc).__name__}: {exc}", k)
    if not np.all(np.isfinite(values)):
        return failed("non-finite behaviour descriptor", k)
    return Evaluation(env.descriptor.index(values), values, -accel / info.dt, length, True, None,
                      np.asarray(points, dtype=np.float64) if trace else _NO_TRACE)


def _drop_cached(env) -> None:
    cache = _cache()
    for key, cached in list(cache.items()):
        if cached is env:
            del cache[key]


def run_chunk(info: EnvInfo, params: np.ndarray, engine: str = "compiled", trace: bool = True) -> list[Evaluation]:
    """Worker: evaluate a ``(b, P)`` chunk with this thread's environment for ``info`` on ``engine``.

    The worker gets the :class:`EnvInfo` itself, not a name, so environments registered in the main
    process only (:func:`~thesislib.envs.registry.register_env`) work here too.
    """
    key = (info.name, info.factory, info.lean, info.compiled, repr(sorted(info.kwargs.items())), engine)
    out = []
    for p in params:
        cache = _cache()
        env = cache.get(key)
        if env is None:
            env = cache[key] = instantiate(info, engine)
        out.append(rollout(env, info, p, trace))
    return out
