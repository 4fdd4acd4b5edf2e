"""2D-Striker (thesis §5.4) on its two engines.

The task (sizes, arena, action rule, observation, end of an episode,
descriptor) is declared once, in :mod:`thesislib.envs.striker2d_task`. Each
engine here is the task's class plus the engine, the pattern of every Box2D
engine in :mod:`thesislib.envs`, and runs its episodes in the task's
:class:`~thesislib.envs.striker2d_task.Arena`:

:class:`Striker2DEnv` (``engine="gymnasium"``), ``Striker2DTask`` + ``gym.Env``
    a gymnasium environment, stepped one ``reset`` / ``step`` at a time by
    :func:`thesislib.envs.episode.stepped_episode`: the reference.
:class:`LeanStriker2D` (``engine="lean"``), ``Striker2DTask`` + ``episode``
    a whole episode in one call: the same world, the same velocity settings
    and steps, no observation once the policy has stopped acting.

The lean class does not subclass the gymnasium one: it is not a gymnasium
environment (no ``reset`` / ``step``, no state between calls); see
:mod:`thesislib.envs.lean_bipeds` for the reasons in full.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .episode import NonFiniteAction
from .striker2d_task import STOP, WIDTH, Arena, Striker2DTask

__all__ = ["Striker2DEnv", "LeanStriker2D"]

class Striker2DEnv(Striker2DTask, gym.Env):
    """2D-Striker on the gymnasium engine (the task: :class:`~thesislib.envs.striker2d_task.Striker2DTask`)."""

    def __init__(self):
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.act_dim,), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.obs_dim,), dtype=np.float64)
        self.steps = 0
        self._enter(Arena())

    def _enter(self, arena: Arena) -> None:
        self.arena = arena
        self.world, self.walls, self.puck, self.striker = arena.world, arena.walls, arena.puck, arena.striker

    @property
    def wall_hits(self) -> list[int]:
        """The walls the puck touched so far, in order (0..3 = S, E, N, W)."""
        return self.arena.wall_hits

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._enter(Arena())
        self.steps = 0
        return self.arena.observation(), {}

    def step(self, action):
        if self.steps < self.act_steps:
            command = self.command(np.asarray(action, dtype=np.float64).tolist())
        else:
            command = STOP
        self.arena.advance(*command)
        self.steps += 1
        return self.arena.observation(), 0.0, self.arena.puck_stopped(command), False, {}

    def joint_speeds(self) -> np.ndarray:
        """``(3,)`` the striker's vx, vy and angular velocity (its generalised velocities)."""
        return np.array(self.arena.striker_speeds())

    def highlighted_bodies(self) -> tuple:
        """The bodies a picture draws in orange: the puck."""
        return (self.puck,)

    def view_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The part of the world a picture shows: the whole 100 x 100 table."""
        return (0.0, WIDTH), (0.0, WIDTH)

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots: the puck position (normalised)."""
        return self.arena.trace()

    def behaviour(self) -> np.ndarray:
        """``(3,)`` wall-bounce code, final puck y and x (normalised)."""
        return self.arena.behaviour()


class LeanStriker2D(Striker2DTask):
    """2D-Striker on the lean engine (the task: :class:`~thesislib.envs.striker2d_task.Striker2DTask`)."""

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """One episode of the MLP ``layers``: ``(behaviour (3,), sum |dq|, length, trace points)``.

        Raises :class:`~thesislib.envs.episode.NonFiniteAction` if the policy outputs NaN or inf.
        """
        arena = Arena()
        advance, stopped, speeds_now, trace_point = arena.advance, arena.puck_stopped, arena.striker_speeds, arena.trace
        act, command, act_steps, max_steps = spec.act, self.command, self.act_steps, self.max_steps
        obs = arena.observation()
        prev = speeds_now()
        trace = [trace_point()] if keep_trace else None
        accel, length = 0.0, 0
        for t in range(max_steps):
            if t < act_steps:
                action = act(layers, obs).tolist()
                u, v, w = action
                if not math.isfinite(u + v + w):  # the reference's action.sum(): the same left-to-right sum
                    raise NonFiniteAction
                velocity = command(action)
            else:
                velocity = STOP
            advance(*velocity)
            length = t + 1
            terminated = stopped(velocity)
            speeds = speeds_now()
            accel += (abs(speeds[0] - prev[0]) + abs(speeds[1] - prev[1])) + abs(speeds[2] - prev[2])
            prev = speeds
            if keep_trace and length % trace_every == 0:
                trace.append(trace_point())
            if terminated or length == max_steps:
                break
            if length < act_steps:
                obs = arena.observation()
        values = arena.behaviour()
        if keep_trace:
            trace.append(trace_point())
        return values, accel, length, trace
