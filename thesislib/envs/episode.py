"""The reference engine's episode loop, and the failure every engine raises for a non-finite action.

:func:`stepped_episode` steps a gymnasium-style environment (``reset`` /
``step`` plus the small protocol of :mod:`thesislib.envs.protocol`) with the MLP
policy, and returns what an engine's one-call ``episode`` returns:
``(values, accel, length, points)``. Every engine raises
:class:`NonFiniteAction` when the policy outputs NaN or inf, so that
:func:`thesislib.evaluation.rollout.rollout` counts it the same way whatever ran it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["NonFiniteAction", "stepped_episode", "TRACE_EVERY"]

#: the trace keeps every ``TRACE_EVERY``-th position of the environment's trace point
TRACE_EVERY = 5


class NonFiniteAction(ArithmeticError):
    """The policy produced a NaN or infinite action (a failed evaluation, not a crash)."""


def stepped_episode(env, spec, layers, keep_trace: bool, trace_every: int):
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
