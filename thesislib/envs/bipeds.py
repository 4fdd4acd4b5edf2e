"""Bipedal-Walker and Bipedal-Kicker on the gymnasium engine (``engine="gymnasium"``, thesis §5.4).

The tasks themselves (sizes, start state, observation, end of an episode, the
Kicker's ball, descriptor) are declared in :mod:`thesislib.envs.biped_tasks`;
this module runs them as gymnasium environments, one ``reset`` / ``step`` at a
time, on gymnasium's ``BipedalWalker``: :class:`WalkerEnv` is
``WalkerTask`` + :class:`BipedEnv`, :class:`KickerEnv` is ``KickerTask`` +
:class:`BipedEnv`. It is the *reference engine*: easy to read, and the source of
every number the book reported before the lean engine
(:mod:`thesislib.envs.lean_bipeds`) existed. :meth:`BipedEnv.gymnasium_start`
tells the lean engine what gymnasium's reset builds (the terrain, the random
initial force), so that it can replay it.
"""

from __future__ import annotations

from typing import NamedTuple

import Box2D
import gymnasium as gym
import numpy as np
from gymnasium.envs.box2d import bipedal_walker as bw

from .biped_tasks import BallFlight, Gait, KickerTask, WalkerTask, ground_height

__all__ = ["BipedEnv", "WalkerEnv", "KickerEnv", "GymnasiumStart"]


class GymnasiumStart(NamedTuple):
    """What gymnasium's reset (seeded with the task's ``terrain_seed``) builds before the walker."""

    fixtures: list  # a Box2D.b2FixtureDef per terrain edge, in the order reset creates their bodies
    terrain_x: list  # the terrain's points
    terrain_y: list
    force: float  # the random horizontal force reset then applies to the hull


class BipedEnv(bw.BipedalWalker):
    """The gymnasium engine of a biped task (the task class comes first in a subclass's bases).

    A fixed start state (the task's :meth:`~thesislib.envs.biped_tasks.BipedTask.set_start`), per-step
    bookkeeping, and joint speeds for the energy fitness.
    """

    def __init__(self):
        self._resetting = False
        super().__init__(render_mode=None)
        self.steps = 0

    @property
    def resetting(self) -> bool:
        """True while gymnasium's ``reset`` steps the world once (that step is gymnasium's, not an episode's)."""
        return self._resetting

    def view_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The part of the world a picture shows: a window that follows the hull."""
        x = self.hull.position[0]
        return (x - 7, x + 9), (1.5, 9.0)

    @classmethod
    def gymnasium_start(cls) -> GymnasiumStart:
        """The terrain and the random initial force of every episode, for the lean engine to replay.

        Runs this class's terrain and cloud generators on a generator seeded like :meth:`reset`
        (``terrain_seed``), then draws the initial force as gymnasium's ``reset`` does right after them.
        """
        env = cls()
        gym.Env.reset(env, seed=env.terrain_seed)
        env.world = Box2D.b2World()
        env._generate_terrain(False)
        env._generate_clouds()
        force = env.np_random.uniform(-bw.INITIAL_RANDOM, bw.INITIAL_RANDOM)
        fixtures = []
        for body in reversed(env.terrain):  # the generators reverse their list after creating the bodies
            (f,) = body.fixtures
            shape = Box2D.b2EdgeShape(vertices=[tuple(v) for v in f.shape.vertices])
            fixtures.append(Box2D.b2FixtureDef(shape=shape, friction=f.friction, density=f.density,
                                               restitution=f.restitution, categoryBits=f.filterData.categoryBits,
                                               maskBits=f.filterData.maskBits, groupIndex=f.filterData.groupIndex))
        return GymnasiumStart(fixtures, list(env.terrain_x), list(env.terrain_y), force)

    def reset(self, *, seed=None, options=None):
        # The terrain and the start are fixed: every episode uses the same seed. A fresh
        # Box2D world each episode keeps episodes independent of what ran before (a reused
        # world's broad-phase tree changes contact order, and with it the trajectory).
        self.terrain, self.legs, self.joints, self.hull = [], [], [], None
        self._drop_extra()
        self.world = Box2D.b2World()
        self._resetting = True  # gymnasium's reset steps once; that step is gymnasium's own
        try:
            super().reset(seed=self.terrain_seed)
        finally:
            self._resetting = False
        self.set_start(self.world, self.hull, self.legs, ground_height(self.terrain_x, self.terrain_y, self.start_x))
        self._show_extra()
        for leg in (self.legs[1], self.legs[3]):
            leg.ground_contact = False
        self.game_over = False
        self.prev_shaping = None
        self.steps = -1  # the settling step below is not an episode step
        obs, *_ = self.step(np.zeros(4))
        self.steps = 0
        self._start_tracking()
        return obs, {}

    def _drop_extra(self) -> None:
        """Forget the task's own bodies (their world is about to go)."""

    def _show_extra(self) -> None:
        """Colours of the task's own bodies, and gymnasium's list of bodies to draw."""

    def _start_tracking(self) -> None:
        """Start the descriptor's bookkeeping, after the settling step."""

    def joint_speeds(self) -> np.ndarray:
        """``(4,)`` hip and knee angular speeds (rad/s), for the energy fitness."""
        return np.array([j.speed for j in self.joints])

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots: the task's traced body (hull or ball)."""
        x, y = self.traced_body().position
        return float(x), float(y)


class WalkerEnv(WalkerTask, BipedEnv):
    """Bipedal-Walker on the gymnasium engine (the task: :class:`~thesislib.envs.biped_tasks.WalkerTask`)."""

    def _start_tracking(self):
        self._gait = Gait()

    def step(self, action):
        if self._resetting:
            return super().step(action)
        obs, reward, terminated, truncated, info = super().step(action)
        x, y = self.hull.position
        if self.steps >= 0:
            self.steps += 1
            self._gait.add(y, self.legs[1].ground_contact, self.legs[3].ground_contact)
            vx, vy = self.hull.linearVelocity
            if self.stands_still(vx, vy, self.steps):
                terminated = True
        return self.observation(obs, [x, y]), reward, terminated, truncated, info

    def behaviour(self) -> np.ndarray:
        """``(4,)`` mean hull y, final hull x, left and right lower-leg contact fractions."""
        return self._gait.values(self.hull.position[0])


class KickerEnv(KickerTask, BipedEnv):
    """Bipedal-Kicker on the gymnasium engine (the task: :class:`~thesislib.envs.biped_tasks.KickerTask`)."""

    def _generate_terrain(self, hardcore):
        """Flat ground at gymnasium's terrain height, with the task's ``ground_friction``."""
        self.terrain, self.terrain_x, self.terrain_y, self.terrain_poly = [], [], [], []
        xs = np.arange(bw.TERRAIN_LENGTH) * bw.TERRAIN_STEP
        for i in range(bw.TERRAIN_LENGTH - 1):
            edge = [(xs[i], bw.TERRAIN_HEIGHT), (xs[i + 1], bw.TERRAIN_HEIGHT)]
            self.fd_edge.shape.vertices = edge
            self.fd_edge.friction = self.ground_friction
            t = self.world.CreateStaticBody(fixtures=self.fd_edge)
            t.color1 = t.color2 = (76, 255 if i % 2 == 0 else 204, 76)
            self.terrain.append(t)
            self.terrain_poly.append((edge + [(edge[1][0], 0), (edge[0][0], 0)], (102, 153, 76)))
        self.terrain_x = list(xs)
        self.terrain_y = [bw.TERRAIN_HEIGHT] * bw.TERRAIN_LENGTH
        self.terrain.reverse()

    def _drop_extra(self):
        self.ball = None

    def _show_extra(self):
        self.ball.color1 = self.ball.color2 = (230, 159, 0)
        self.drawlist = self.terrain + self.legs + [self.hull, self.ball]

    def _start_tracking(self):
        self._flight = BallFlight(float(self.ball.position[1]))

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
            self._flight.add(by, vy)
            terminated = self.kick_is_over(self.steps, self._flight.kicked, bx, by, vx, vy, self.hull)
        return self.observation(obs, [*self.hull.position, bx, by, vx, vy]), reward, terminated, truncated, info

    def highlighted_bodies(self) -> tuple:
        """The bodies a picture draws in orange: the ball."""
        return (self.ball,)

    def behaviour(self) -> np.ndarray:
        """``(2,)`` the ball's maximum height and final x."""
        return self._flight.values(float(self.ball.position[0]))
