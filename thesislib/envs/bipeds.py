"""Bipedal-Walker and Bipedal-Kicker (thesis §5.4), built on gymnasium's Box2D walker.

Both reuse gymnasium's ``BipedalWalker`` bodies, motors and 24-value
observation, and change where and on what the walker starts:

Bipedal-Walker
    gymnasium's (bumpy) terrain, generated from a fixed seed, with the walker
    placed in the *middle* of it so it can walk either way, and one fixed
    initial push. Observation: the 24 values plus the hull's absolute x, y
    (26). Episodes last up to 500 steps and end early on gymnasium's rules
    (hull touches the ground, leaves the terrain) or when the hull stands still.
    Descriptor: mean hull height (5 bins in [4.5, 6.2]), final hull x (100 bins
    over the terrain), and the fraction of steps each lower leg touches the
    ground (10 bins each): 50,000 cells.
Bipedal-Kicker
    flat ground and a ball dropped in front of the walker. Observation: the 24
    values, hull x, y, ball x, y, vx, vy (30). The policy acts for 100 steps,
    then the torques are zero until the ball stops (at most 500 steps).
    Descriptor: the ball's maximum height (50 bins in [4, 7]) and final x
    (200 bins over [46.67, 66.67], the right half): 10,000 cells.

Every episode starts from one fixed state, so a policy maps to exactly one
descriptor. Gymnasium seeds its terrain with PCG64, not gym 0.11's
RandomState, so the Walker's bumps differ from the authors' terrain.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium.envs.box2d import bipedal_walker as bw

from .descriptors import GridDescriptor

__all__ = ["WalkerEnv", "KickerEnv", "TERRAIN_END"]

TERRAIN_END = bw.TERRAIN_STEP * bw.TERRAIN_LENGTH  # 93.33
_START_Y = bw.TERRAIN_HEIGHT + 2 * bw.LEG_H  # 5.6, gymnasium's start height over flat ground
_DT = 1.0 / bw.FPS


class _BipedBase(bw.BipedalWalker):
    """Shared machinery: a fixed start state, per-step bookkeeping, joint speeds for the energy fitness."""

    max_steps = 500
    act_steps = 500
    start_x = TERRAIN_END / 2
    push = 0.0
    terrain_seed = 100

    def __init__(self, obs_scale: float = 1.0, normalise: bool = False):
        self._resetting = False
        super().__init__(render_mode=None)
        self.obs_scale = float(obs_scale)
        self.normalise = bool(normalise)
        self.steps = 0

    # -- start state -----------------------------------------------------

    def view_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The part of the world a picture shows: a window that follows the hull."""
        x = self.hull.position[0]
        return (x - 7, x + 9), (1.5, 9.0)

    def _bodies(self):
        return [self.hull, *self.legs]

    def _ground_height(self, x: float) -> float:
        return float(np.interp(x, self.terrain_x, self.terrain_y))

    def reset(self, *, seed=None, options=None):
        # The terrain and the start are fixed: every episode uses the same seed. A fresh
        # Box2D world each episode keeps episodes independent of what ran before (a reused
        # world's broad-phase tree changes contact order, and with it the trajectory).
        import Box2D

        self.terrain, self.legs, self.joints, self.hull = [], [], [], None
        self._drop_extra()
        self.world = Box2D.b2World()
        self._resetting = True  # gymnasium's reset steps once; that step is gymnasium's own
        try:
            super().reset(seed=self.terrain_seed)
        finally:
            self._resetting = False
        dx = self.start_x - self.hull.position[0]
        dy = self._ground_height(self.start_x) + (_START_Y - bw.TERRAIN_HEIGHT) - self.hull.position[1]
        for body in self._bodies():
            body.position = (body.position[0] + dx, body.position[1] + dy)
            body.linearVelocity = (0.0, 0.0)
            body.angularVelocity = 0.0
        for leg in (self.legs[1], self.legs[3]):
            leg.ground_contact = False
        self.game_over = False
        self.prev_shaping = None
        self._extra_reset()
        if self.push:
            self.hull.ApplyForceToCenter((self.push, 0.0), True)
        self.steps = -1  # the settling step below is not an episode step
        obs, *_ = self.step(np.zeros(4))
        self.steps = 0
        self._start_tracking()
        return obs, {}

    def _extra_reset(self) -> None:
        pass

    def _drop_extra(self) -> None:
        pass

    def _start_tracking(self) -> None:
        pass

    def joint_speeds(self) -> np.ndarray:
        """``(4,)`` hip and knee angular speeds (rad/s), for the energy fitness."""
        return np.array([j.speed for j in self.joints])


class WalkerEnv(_BipedBase):
    """Bipedal-Walker: 26-D observation, 4-D torque action, 4-D gait descriptor (50,000 cells)."""

    obs_dim, act_dim = 26, 4
    descriptor = GridDescriptor(
        names=("mean hull y", "final hull x", "left contact", "right contact"),
        lows=(4.5, 0.0, 0.0, 0.0),
        highs=(6.2, TERRAIN_END, 1.0, 1.0),
        bins=(5, 100, 10, 10),
    )
    push = 3.0  # one fixed initial push (gymnasium draws it from U(-5, 5))
    #: normalisation limits of the unbounded absolute positions (``normalise=True``)
    position_limits = ((0.0, TERRAIN_END), (0.0, 10.0))

    def _start_tracking(self):
        self._sum_y = 0.0
        self._left = self._right = 0
        self._n = 0

    def step(self, action):
        if self._resetting:
            return super().step(action)
        obs, reward, terminated, truncated, info = super().step(action)
        x, y = self.hull.position
        if self.steps >= 0:
            self.steps += 1
            self._sum_y += y
            self._left += self.legs[1].ground_contact
            self._right += self.legs[3].ground_contact
            self._n += 1
            vx, vy = self.hull.linearVelocity
            if vx * vx + vy * vy <= 2.5e-7 and self.steps > 1:  # the hull stands still (speed <= 5e-4)
                terminated = True
        if self.normalise:
            (x0, x1), (y0, y1) = self.position_limits
            x, y = (x - x0) / (x1 - x0), (y - y0) / (y1 - y0)
        else:
            x, y = self.obs_scale * x, self.obs_scale * y
        return np.concatenate([obs, (x, y)]), reward, terminated, truncated, info

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots: the hull position."""
        return float(self.hull.position[0]), float(self.hull.position[1])

    def behaviour(self) -> np.ndarray:
        """``(4,)`` mean hull y, final hull x, left and right lower-leg contact fractions."""
        n = max(self._n, 1)
        return np.array([self._sum_y / n, self.hull.position[0], self._left / n, self._right / n])


class KickerEnv(_BipedBase):
    """Bipedal-Kicker: flat ground, a ball; 30-D observation, 4-D action, 2-D descriptor (10,000 cells)."""

    obs_dim, act_dim = 30, 4
    act_steps = 100
    start_x = bw.TERRAIN_STEP * 95  # 44.33
    ball_start = (bw.TERRAIN_STEP * 100, 4.0)  # (46.67, 4.0)
    descriptor = GridDescriptor(
        names=("max ball y", "final ball x"),
        lows=(4.0, TERRAIN_END / 2),
        highs=(7.0, TERRAIN_END / 2 + 20.0),
        bins=(50, 200),
    )
    position_limits = ((0.0, TERRAIN_END), (0.0, 10.0), (0.0, TERRAIN_END), (0.0, 10.0))

    def _generate_terrain(self, hardcore):
        """Flat ground at gymnasium's terrain height, friction 0.9."""
        self.terrain, self.terrain_x, self.terrain_y, self.terrain_poly = [], [], [], []
        xs = np.arange(bw.TERRAIN_LENGTH) * bw.TERRAIN_STEP
        for i in range(bw.TERRAIN_LENGTH - 1):
            edge = [(xs[i], bw.TERRAIN_HEIGHT), (xs[i + 1], bw.TERRAIN_HEIGHT)]
            self.fd_edge.shape.vertices = edge
            self.fd_edge.friction = 0.9
            t = self.world.CreateStaticBody(fixtures=self.fd_edge)
            t.color1 = t.color2 = (76, 255 if i % 2 == 0 else 204, 76)
            self.terrain.append(t)
            self.terrain_poly.append((edge + [(edge[1][0], 0), (edge[0][0], 0)], (102, 153, 76)))
        self.terrain_x = list(xs)
        self.terrain_y = [bw.TERRAIN_HEIGHT] * bw.TERRAIN_LENGTH
        self.terrain.reverse()

    def _drop_extra(self):
        self.ball = None

    def _extra_reset(self):
        import Box2D
        from Box2D.b2 import circleShape, fixtureDef

        # the walker collides with the ground (1) and the ball (4); the ball with both (1, 2)
        for body in self._bodies():
            for f in body.fixtures:
                f.filterData = Box2D.b2Filter(categoryBits=0x0002, maskBits=0x0005)
        self.ball = self.world.CreateDynamicBody(
            position=self.ball_start,
            fixtures=fixtureDef(shape=circleShape(radius=1.0 / 3.0), density=0.5, friction=0.1, restitution=0.7,
                                categoryBits=0x0004, maskBits=0x0003),
            linearDamping=1.0,
        )
        self.ball.color1 = self.ball.color2 = (230, 159, 0)
        self.drawlist = self.terrain + self.legs + [self.hull, self.ball]

    def _start_tracking(self):
        self._max_y = float(self.ball.position[1])
        self._kicked = False

    def step(self, action):
        if self._resetting:
            return super().step(action)
        if self.steps >= self.act_steps:
            action = np.zeros(4)
        obs, reward, _, truncated, info = super().step(action)
        self.game_over = False  # a fall or the hull touching the ball does not end a kick
        bx, by = self.ball.position
        vx, vy = self.ball.linearVelocity
        terminated = False
        if self.steps >= 0:
            self.steps += 1
            self._max_y = max(self._max_y, float(by))
            moved = abs(bx - self.ball_start[0]) > 1e-5
            if vy > 0.1:
                self._kicked = True
            landed = self._kicked and vy <= 0.0 and by <= self.ball_start[1] + 1e-3
            stopped = abs(vx) <= 0.25 and (moved or math.hypot(*self.hull.linearVelocity) <= 0.05)
            terminated = (self.steps > self.act_steps and stopped) or (landed and self.steps > self.act_steps)
        extra = np.array([*self.hull.position, bx, by, vx, vy])
        if self.normalise:
            for i, (lo, hi) in enumerate(self.position_limits):
                extra[i] = (extra[i] - lo) / (hi - lo)
        else:
            extra[:4] *= self.obs_scale
        return np.concatenate([obs, extra]).astype(np.float64), reward, terminated, truncated, info

    def highlighted_bodies(self) -> tuple:
        """The bodies a picture draws in orange: the ball."""
        return (self.ball,)

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots: the ball position."""
        return float(self.ball.position[0]), float(self.ball.position[1])

    def behaviour(self) -> np.ndarray:
        """``(2,)`` the ball's maximum height and final x."""
        return np.array([self._max_y, float(self.ball.position[0])])
