"""A puck pushed across a table: the smallest environment that MAP-Elites and PoMS can search.

This module is written as a reader's own would be: nothing in it is specific
to ``thesislib`` except the behaviour grid. It is a gymnasium environment with
the members of :class:`thesislib.envs.protocol.QDEnvironment`, and becomes a
name for the search once registered::

    from thesislib.envs.registry import register_env
    register_env("puck", "thesislib.examples.sliding_puck:SlidingPuck", friction=0.8)

The puck (unit mass) starts at rest in the centre of a 2 x 2 table with walls.
For the first ``act_steps`` steps the policy sets the force on it (each
component clipped to [-1, 1]); then it slides, slowed by friction, bouncing off
the walls, until it stops. Observation (4): position and velocity. The
behaviour is where it stops: a 50 x 50 grid over the table (random policies
reach about a sixth of it; the edges and corners take search).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from thesislib.envs.descriptors import GridDescriptor

__all__ = ["SlidingPuck"]


class SlidingPuck(gym.Env):
    """Push for ``act_steps`` steps, then slide: 4-D observation, 2-D force, 2,500-cell descriptor."""

    obs_dim, act_dim = 4, 2
    max_steps, act_steps = 300, 20
    dt = 0.05  # seconds per step
    descriptor = GridDescriptor(names=("final x", "final y"), lows=(-1.0, -1.0), highs=(1.0, 1.0), bins=(50, 50))

    def __init__(self, friction: float = 0.8, restitution: float = 0.6):
        if not friction > 0:
            raise ValueError(f"friction must be positive; got {friction!r}")
        if not 0 <= restitution <= 1:
            raise ValueError(f"restitution must be in [0, 1]; got {restitution!r}")
        self.friction, self.restitution = float(friction), float(restitution)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        self.reset()

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos, self.vel, self.steps = [0.0, 0.0], [0.0, 0.0], 0
        return self._obs(), {}

    def _obs(self) -> np.ndarray:
        return np.array([*self.pos, *self.vel])

    def step(self, action):
        force = [min(max(float(a), -1.0), 1.0) for a in action] if self.steps < self.act_steps else [0.0, 0.0]
        for i in (0, 1):
            v = self.vel[i] + (force[i] - self.friction * self.vel[i]) * self.dt
            x = self.pos[i] + v * self.dt
            if abs(x) > 1.0:  # bounce off the wall at +-1
                x, v = math.copysign(2.0, x) - x, -self.restitution * v
            self.pos[i], self.vel[i] = x, v
        self.steps += 1
        stopped = self.steps > self.act_steps and math.hypot(*self.vel) < 1e-3
        return self._obs(), 0.0, stopped, False, {}

    def joint_speeds(self) -> np.ndarray:
        """``(2,)`` the puck's velocity (the energy fitness penalises its changes)."""
        return np.array(self.vel)

    def trace(self) -> tuple[float, float]:
        return float(self.pos[0]), float(self.pos[1])

    def behaviour(self) -> np.ndarray:
        """``(2,)`` where the puck stopped."""
        return np.array(self.pos)
