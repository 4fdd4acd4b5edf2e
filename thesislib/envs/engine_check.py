"""The compiled Box2D engine's self-check: its episodes against the lean engine's, bit for bit.

:mod:`thesislib.envs.build_compiled` runs :func:`check_extension` on a new extension in a child
process before it installs it; ``tests/envs/test_lean_engine.py`` runs :func:`self_check` on the
installed one. Both engines live in this package, so the check runs their ``episode`` methods
directly (what :func:`thesislib.evaluation.rollout.rollout` calls for either), below the evaluation
package that uses them.
"""

from __future__ import annotations

import importlib.util
import sys

import numpy as np

from ..policies import init_glorot, init_uniform
from .episode import TRACE_EVERY
from .registry import env_info, instantiate

__all__ = ["self_check", "check_extension", "EXTENSION_MODULE"]

#: the module name the compiled engine imports its extension under
EXTENSION_MODULE = "thesislib.envs._box2d_episodes"


def _episode(env, spec, params: np.ndarray) -> tuple:
    """One episode's outputs (descriptor values, summed |acceleration|, length, trace) as arrays."""
    values, accel, length, points = env.episode(spec, spec.unflatten(params), True, TRACE_EVERY)
    return np.asarray(values, dtype=np.float64), float(accel), int(length), np.asarray(points, dtype=np.float64)


def _same(a: tuple, b: tuple) -> bool:
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b))


def self_check(n: int = 4) -> str | None:
    """Run ``2 n`` policies (U(-1, 1) and Glorot) per Box2D task on the compiled engine and on the lean one;
    ``None`` if every episode is the same bit for bit, else what differs."""
    from . import compiled_box2d  # noqa: PLC0415 -- imported here so check_extension can load a new build first

    if not compiled_box2d.available():
        return f"the extension does not load ({compiled_box2d.UNAVAILABLE})"
    for name in ("walker", "kicker", "striker2d"):
        info = env_info(name)
        rng = np.random.default_rng(22)
        params = np.concatenate([init_uniform(info.policy, n, rng), init_glorot(info.policy, n, rng)])
        lean, compiled = instantiate(info, "lean"), instantiate(info, "compiled")
        differ, failed = [], []
        for i, p in enumerate(params):
            try:
                if not _same(_episode(lean, info.policy, p), _episode(compiled, info.policy, p)):
                    differ.append(i)
            except Exception as err:  # a crash of either engine is a failed check, said plainly
                failed.append(f"{i}: {type(err).__name__}: {err}")
        if differ or failed:
            return (f"{name}: {len(differ)} of {len(params)} episodes differ"
                    + (f", {len(failed)} failed ({failed[0]})" if failed else ""))
    return None


def check_extension(path: str) -> str | None:
    """:func:`self_check` on the extension built at ``path`` rather than the installed one: it is loaded
    under :data:`EXTENSION_MODULE` before the compiled engine imports it, so this must run in a fresh
    process (:func:`thesislib.envs.build_compiled.build` runs it in a spawned child)."""
    if "thesislib.envs.compiled_box2d" in sys.modules:
        return "the compiled engine was imported before the new extension could be loaded: check it in a fresh process"
    spec = importlib.util.spec_from_file_location(EXTENSION_MODULE, path)
    if spec is None or spec.loader is None:
        return f"{path} is not a loadable extension"
    ext = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ext)
    sys.modules[EXTENSION_MODULE] = ext
    return self_check()
