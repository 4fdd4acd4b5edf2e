"""2D-Striker (thesis §5.4): a box striker pushes a puck around a walled Box2D arena.

World units follow the authors' environment (facts file, B2): a 100 x 100
arena lined by four 1-unit walls (S, E, N, W), a puck of radius 2.5 starting
at the centre-bottom, and a 10 x 5 box striker below it. Positions in the
observation are normalised, ``x = (px - 50) / 50`` in [-1, 1] and
``y = (py - 25) / 50`` in [-0.5, 1.5]; velocities are in world units per second.

Observation (14): striker x, y, angle; puck x, y; striker vx, vy, angular
velocity; puck vx, vy; the puck's distance to the four walls. Action (3):
clipped to [-1, 1], scaled by (10, 10, 1) and set as the striker's linear and
angular velocity. The policy acts for 100 steps, then the striker stops; the
episode ends when the puck has stopped (or after 1000 steps).

Descriptor: the puck's final x, y (30 bins each) and the wall-bounce code of
the first two distinct walls it touched (17 values): 15,300 cells.

:class:`LeanStriker2D` runs a whole episode in one call (the lean engine):
the same world, the same velocity settings and steps, no observation once the
policy has stopped acting, scalar clipping instead of numpy's.
"""

from __future__ import annotations

import math

import Box2D
import gymnasium as gym
import numpy as np
from Box2D.b2 import circleShape, fixtureDef, polygonShape
from gymnasium import spaces

from .descriptors import GridDescriptor, wall_code
from .episode import NonFiniteAction

__all__ = ["Striker2DEnv", "LeanStriker2D"]

_W = 100.0
_FPS = 25.0
_PUCK_START = (50.0, 25.0)
_STRIKER_START = (50.0, 10.0)


def _norm(px: float, py: float) -> tuple[float, float]:
    return (px - 50.0) / 50.0, (py - 25.0) / 50.0


class _WallListener(Box2D.b2ContactListener):
    def __init__(self, env):
        super().__init__()
        self.env = env

    def BeginContact(self, contact):
        a, b = contact.fixtureA.body, contact.fixtureB.body
        env = self.env
        if env.puck in (a, b):
            other = b if a is env.puck else a
            if other in env.walls:
                env.wall_hits.append(env.walls.index(other))


class Striker2DEnv(gym.Env):
    """2D-Striker: 14-D observation, 3-D velocity action, 15,300-cell descriptor."""

    obs_dim, act_dim = 14, 3
    max_steps = 1000
    act_steps = 100
    descriptor = GridDescriptor(
        names=("wall code", "final puck y", "final puck x"),
        lows=(None, -0.465, -0.965),
        highs=(None, 1.465, 0.965),
        bins=(17, 30, 30),
    )

    def __init__(self):
        self._build_world()
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(14,), dtype=np.float64)
        self.steps = 0
        self.wall_hits: list[int] = []

    def _build_world(self) -> None:
        """A fresh world (walls only): every episode starts from exactly the same simulator state."""
        self.world = Box2D.b2World(gravity=(0, 0))
        self.world.contactListener = self._listener = _WallListener(self)
        half = _W / 2
        specs = [((half, 0.5), (half, 0.5)), ((_W - 0.5, half), (0.5, half)),  # S, E
                 ((half, _W - 0.5), (half, 0.5)), ((0.5, half), (0.5, half))]  # N, W
        self.walls = [
            self.world.CreateStaticBody(position=pos, fixtures=fixtureDef(shape=polygonShape(box=box), friction=0.1,
                                                                          restitution=0.0))
            for pos, box in specs
        ]
        self.puck = None
        self.striker = None

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._build_world()
        self.puck = self.world.CreateDynamicBody(
            position=_PUCK_START, linearDamping=0.05, bullet=True,
            fixtures=fixtureDef(shape=circleShape(radius=2.5), density=5.0, friction=0.9, restitution=0.1),
        )
        self.striker = self.world.CreateDynamicBody(
            position=_STRIKER_START, angle=0.0, linearDamping=0.05, angularDamping=0.5,
            fixtures=fixtureDef(shape=polygonShape(box=(5.0, 2.5)), density=5.0, friction=0.1),
        )
        self.steps = 0
        self.wall_hits = []
        return self._obs(), {}

    def _obs(self) -> np.ndarray:
        sx, sy = _norm(*self.striker.position)
        px, py = _norm(*self.puck.position)
        sv, pv = self.striker.linearVelocity, self.puck.linearVelocity
        return np.array([sx, sy, self.striker.angle, px, py, sv[0], sv[1], self.striker.angularVelocity,
                         pv[0], pv[1], py + 0.5, 1.0 - px, 1.5 - py, px + 1.0])

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0) * (10.0, 10.0, 1.0)
        if self.steps >= self.act_steps:
            a = np.zeros(3)
        self.striker.linearVelocity = (float(a[0]), float(a[1]))
        self.striker.angularVelocity = float(a[2])
        self.world.Step(1.0 / _FPS, 10, 10)
        self.steps += 1
        speed = math.hypot(*self.puck.linearVelocity)
        moved = math.hypot(self.puck.position[0] - _PUCK_START[0], self.puck.position[1] - _PUCK_START[1]) > 1e-6
        terminated = speed <= 0.009 and (moved or float(np.abs(a).sum()) <= 0.009)
        return self._obs(), 0.0, bool(terminated), False, {}

    def joint_speeds(self) -> np.ndarray:
        """``(3,)`` the striker's vx, vy and angular velocity (its generalised velocities)."""
        v = self.striker.linearVelocity
        return np.array([v[0], v[1], self.striker.angularVelocity])

    def highlighted_bodies(self) -> tuple:
        """The bodies a picture draws in orange: the puck."""
        return (self.puck,)

    def view_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The part of the world a picture shows: the whole 100 x 100 table."""
        return (0.0, 100.0), (0.0, 100.0)

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots: the puck position (normalised)."""
        return _norm(*self.puck.position)

    def behaviour(self) -> np.ndarray:
        """``(3,)`` wall-bounce code, final puck y and x (normalised)."""
        px, py = _norm(*self.puck.position)
        return np.array([wall_code(self.wall_hits), py, px])


class LeanStriker2D(Striker2DEnv):
    """2D-Striker on the lean engine: :meth:`episode` gives the reference's episode bit for bit."""

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """One episode of the MLP ``layers``: ``(behaviour (3,), sum |dq|, length, trace points)``.

        Raises :class:`~thesislib.envs.episode.NonFiniteAction` if the policy outputs NaN or inf.
        """
        obs, _ = self.reset()
        world, striker, puck = self.world, self.striker, self.puck
        x0, y0 = _PUCK_START
        act, act_steps, max_steps, dt = spec.act, self.act_steps, self.max_steps, 1.0 / _FPS
        prev = (*striker.linearVelocity, striker.angularVelocity)
        trace = [_norm(*puck.position)] if keep_trace else None
        accel, length = 0.0, 0
        for t in range(max_steps):
            if t < act_steps:
                u, v, w = act(layers, obs).tolist()
                if not math.isfinite(u + v + w):  # the reference's action.sum(): the same left-to-right sum
                    raise NonFiniteAction
                # np.clip to [-1, 1], then the scales (10, 10, 1)
                u = (-1.0 if u < -1.0 else 1.0 if u > 1.0 else u) * 10.0
                v = (-1.0 if v < -1.0 else 1.0 if v > 1.0 else v) * 10.0
                w = (-1.0 if w < -1.0 else 1.0 if w > 1.0 else w) * 1.0
            else:
                u = v = w = 0.0
            striker.linearVelocity = (u, v)
            striker.angularVelocity = w
            world.Step(dt, 10, 10)
            length = t + 1
            pvx, pvy = puck.linearVelocity
            px, py = puck.position
            moved = math.hypot(px - x0, py - y0) > 1e-6
            terminated = math.hypot(pvx, pvy) <= 0.009 and (moved or (abs(u) + abs(v)) + abs(w) <= 0.009)
            speeds = (*striker.linearVelocity, striker.angularVelocity)
            accel += (abs(speeds[0] - prev[0]) + abs(speeds[1] - prev[1])) + abs(speeds[2] - prev[2])
            prev = speeds
            if keep_trace and length % trace_every == 0:
                trace.append(_norm(px, py))
            if terminated or length == max_steps:
                break
            if length < act_steps:
                obs = self._obs()
        self.steps = length
        values = self.behaviour()
        if keep_trace:
            trace.append(self.trace())
        return values, accel, length, trace
