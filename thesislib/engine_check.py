"""The compiled Box2D engine's self-check: its episodes against the lean engine's, bit for bit.

:mod:`thesislib.envs.build_compiled` runs :func:`self_check` on a new extension, in a child process,
before it installs it; ``tests/envs/test_lean_engine.py`` runs it on the installed one.
"""

from __future__ import annotations

import numpy as np

from .envs import compiled_box2d
from .envs.registry import env_info
from .evaluate import evaluate
from .policies import init_glorot, init_uniform

__all__ = ["self_check"]


def self_check(n: int = 4) -> str | None:
    """Run ``2 n`` policies (U(-1, 1) and Glorot) per Box2D task on the compiled engine and on the lean one;
    ``None`` if every evaluation is the same bit for bit, else what differs."""
    if not compiled_box2d.available():
        return f"the extension does not load ({compiled_box2d.UNAVAILABLE})"
    for name in ("walker", "kicker", "striker2d"):
        spec = env_info(name).policy
        rng = np.random.default_rng(22)
        params = np.concatenate([init_uniform(spec, n, rng), init_glorot(spec, n, rng)])
        lean, compiled = evaluate(name, params, engine="lean"), evaluate(name, params, engine="compiled")
        differ = [i for i, (a, b) in enumerate(zip(lean.items, compiled.items)) if not a.same_as(b)]
        if differ or lean.n_failed or compiled.n_failed:
            return (f"{name}: {len(differ)} of {len(params)} episodes differ, "
                    f"{lean.n_failed} + {compiled.n_failed} failed")
    return None
