"""The Bipedal-Walker and Bipedal-Kicker tasks (thesis §5.4), declared once for both engines.

Everything that defines one of the two tasks is here: sizes, episode length,
the start state, the scaling or normalisation of the observation's absolute
positions (§5.4.1), when an episode ends, the Kicker's ball and its collision
filters, the point that trajectory plots draw and the behaviour descriptor.
Both tasks reuse gymnasium's ``BipedalWalker`` bodies, motors and 24-value
state, and change where and on what the walker starts:

Bipedal-Walker (:class:`WalkerTask`)
    gymnasium's (bumpy) terrain, generated from a fixed seed, with the walker
    placed in the *middle* of it so it can walk either way, and one fixed
    initial push. Observation: the 24 values plus the hull's absolute x, y
    (26). Episodes last up to 500 steps and end early on gymnasium's rules
    (hull touches the ground, leaves the terrain) or when the hull stands still.
    Descriptor: mean hull height (5 bins in [4.5, 6.2]), final hull x (100 bins
    over the terrain), and the fraction of steps each lower leg touches the
    ground (10 bins each): 50,000 cells.
Bipedal-Kicker (:class:`KickerTask`)
    flat ground and a ball dropped in front of the walker. Observation: the 24
    values, hull x, y, ball x, y, vx, vy (30). The policy acts for 100 steps,
    then the torques are zero until the ball stops (at most 500 steps).
    Descriptor: the ball's maximum height (50 bins in [4, 7]) and final x
    (200 bins over [46.67, 66.67], the right half): 10,000 cells.

Every episode starts from one fixed state, so a policy maps to exactly one
descriptor. Gymnasium seeds its terrain with PCG64, not gym 0.11's
RandomState, so the Walker's bumps differ from the authors' terrain.

How the engines use this module: each engine's class of a task inherits the
task class, ``WalkerEnv(WalkerTask, BipedEnv)`` in :mod:`thesislib.envs.bipeds`
(``engine="gymnasium"``) and ``LeanWalker(WalkerTask, LeanBiped)`` in
:mod:`thesislib.envs.lean_bipeds` (``engine="lean"``), so both read the same
class attributes and call the same rules; an engine adds only its simulation
loop. What changes from step to step of the descriptor is kept by the small
trackers :class:`Gait` and :class:`BallFlight`, which both engines feed. The
rules are written with the floating-point operations, and their order, that
the recorded results were computed with (``tests/data/qd_digests.json``).
"""

from __future__ import annotations

import math

import Box2D
import numpy as np
from gymnasium.envs.box2d import bipedal_walker as bw

from .descriptors import GridDescriptor

__all__ = ["TERRAIN_END", "START_Y", "DT", "BipedTask", "WalkerTask", "KickerTask", "Gait", "BallFlight",
           "ground_height"]

TERRAIN_END = bw.TERRAIN_STEP * bw.TERRAIN_LENGTH  # 93.33, the right end of gymnasium's terrain
START_Y = bw.TERRAIN_HEIGHT + 2 * bw.LEG_H  # 5.6, gymnasium's start height of the hull over flat ground
DT = 1.0 / bw.FPS  # seconds per step (gymnasium's 50 frames per second)


def ground_height(terrain_x, terrain_y, x: float) -> float:
    """The terrain's height at ``x``, interpolated between gymnasium's terrain points."""
    return float(np.interp(x, terrain_x, terrain_y))


class BipedTask:
    """What the Walker and the Kicker share: gymnasium's walker, up to 500 steps, one fixed start.

    Args (the task's options, §5.4.1):
        obs_scale: factor on the absolute positions in the observation (the mixed-scale Walker's 100).
        normalise: map the absolute positions to [0, 1] by :attr:`position_limits` instead.
    """

    act_dim = 4  # torques of the two hips and the two knees
    max_steps = 500
    act_steps = 500  # the policy acts on every step
    dt = DT
    start_x = TERRAIN_END / 2
    push = 0.0  # a fixed horizontal force on the hull at the start (0: none)
    terrain_seed = 100  # gymnasium's reset seed: the terrain and its random initial force
    #: ``(low, high)`` of each absolute position at the front of the observation's extra values
    position_limits: tuple = ()

    def __init__(self, obs_scale: float = 1.0, normalise: bool = False):
        self.obs_scale = float(obs_scale)
        self.normalise = bool(normalise)
        super().__init__()  # the engine's own set-up (next in the method resolution order)

    # -- the start state -------------------------------------------------------
    def set_start(self, world, hull, legs, ground_y: float) -> None:
        """The start state, made right after gymnasium's own reset, in this order (which decides Box2D's
        contact order, so both engines keep it):

        1. the walker (``hull`` and its four ``legs``) moved to :attr:`start_x`, standing on the ground
           (height ``ground_y``) as high as gymnasium's spawn stands over flat ground, at rest;
        2. the task's own bodies (:meth:`add_bodies`: the Kicker's ball);
        3. the fixed :attr:`push`.
        """
        dx = self.start_x - hull.position[0]
        dy = ground_y + (START_Y - bw.TERRAIN_HEIGHT) - hull.position[1]
        for body in (hull, *legs):
            x, y = body.position
            body.position = (x + dx, y + dy)
            body.linearVelocity = (0.0, 0.0)
            body.angularVelocity = 0.0
        self.add_bodies(world, (hull, *legs))
        if self.push:
            hull.ApplyForceToCenter((self.push, 0.0), True)

    def add_bodies(self, world, walker) -> None:
        """Bodies of the task besides the walker and the ground (none)."""

    # -- each step -------------------------------------------------------------
    def observation(self, state: np.ndarray, external: list) -> np.ndarray:
        """gymnasium's 24 ``state`` values (float32) followed by the task's ``external`` values (float64).

        The first ``len(position_limits)`` external values are absolute positions: mapped to [0, 1] by
        their limits (``normalise``), or multiplied by ``obs_scale``; the rest (velocities) are kept.
        ``external`` is changed in place.
        """
        if self.normalise:
            for i, (lo, hi) in enumerate(self.position_limits):
                external[i] = (external[i] - lo) / (hi - lo)
        else:
            for i in range(len(self.position_limits)):
                external[i] = self.obs_scale * external[i]
        return np.concatenate([state, external])

    def traced_body(self):
        """The body whose position trajectory plots draw."""
        raise NotImplementedError


class Gait:
    """The Walker's descriptor, step by step: hull heights and lower-leg ground contacts."""

    def __init__(self):
        self.sum_y = 0.0
        self.left = self.right = 0
        self.n = 0

    def add(self, hull_y: float, left_contact: bool, right_contact: bool) -> None:
        """One episode step: the hull's height and whether each lower leg touches the ground."""
        self.sum_y += hull_y
        self.left += left_contact
        self.right += right_contact
        self.n += 1

    def values(self, final_x: float) -> np.ndarray:
        """``(4,)`` mean hull y, final hull x, left and right lower-leg contact fractions."""
        n = max(self.n, 1)
        return np.array([self.sum_y / n, final_x, self.left / n, self.right / n])


class WalkerTask(BipedTask):
    """Bipedal-Walker: 26-D observation, 4-D torque action, 4-D gait descriptor (50,000 cells)."""

    obs_dim = 26
    descriptor = GridDescriptor(
        names=("mean hull y", "final hull x", "left contact", "right contact"),
        lows=(4.5, 0.0, 0.0, 0.0),
        highs=(6.2, TERRAIN_END, 1.0, 1.0),
        bins=(5, 100, 10, 10),
    )
    push = 3.0  # one fixed initial push (gymnasium draws it from U(-5, 5))
    #: normalisation limits of the hull's absolute x, y (``normalise=True``)
    position_limits = ((0.0, TERRAIN_END), (0.0, 10.0))

    @staticmethod
    def stands_still(vx: float, vy: float, steps: int) -> bool:
        """The Walker's own end of an episode (besides gymnasium's): after the first step, the hull's
        speed is at most 5e-4."""
        return vx * vx + vy * vy <= 2.5e-7 and steps > 1

    def traced_body(self):
        """The body whose position trajectory plots draw: the hull."""
        return self.hull


class BallFlight:
    """The Kicker's descriptor, step by step: the ball's highest point, and whether it was kicked up."""

    kick_speed = 0.1  # the ball counts as kicked once it rises faster than this

    def __init__(self, ball_y: float):
        self.max_y = ball_y
        self.kicked = False

    def add(self, ball_y: float, ball_vy: float) -> None:
        """One episode step: the ball's height and vertical velocity."""
        if ball_y > self.max_y:
            self.max_y = ball_y
        if ball_vy > self.kick_speed:
            self.kicked = True

    def values(self, final_x: float) -> np.ndarray:
        """``(2,)`` the ball's maximum height and final x."""
        return np.array([self.max_y, final_x])


class KickerTask(BipedTask):
    """Bipedal-Kicker: flat ground, a ball; 30-D observation, 4-D action, 2-D descriptor (10,000 cells)."""

    obs_dim = 30
    act_steps = 100
    start_x = bw.TERRAIN_STEP * 95  # 44.33
    ball_start = (bw.TERRAIN_STEP * 100, 4.0)  # (46.67, 4.0)
    ground_friction = 0.9  # of the flat ground
    descriptor = GridDescriptor(
        names=("max ball y", "final ball x"),
        lows=(4.0, TERRAIN_END / 2),
        highs=(7.0, TERRAIN_END / 2 + 20.0),
        bins=(50, 200),
    )
    #: normalisation limits of the hull's and the ball's absolute x, y (``normalise=True``)
    position_limits = ((0.0, TERRAIN_END), (0.0, 10.0), (0.0, TERRAIN_END), (0.0, 10.0))

    def add_bodies(self, world, walker) -> None:
        """The ball (:attr:`ball`), and collision filters that let the walker touch it.

        The walker's parts (category 2) collide with the ground (1) and the ball (4); the ball with the
        ground and the walker. gymnasium's lidar sees category 1 only: the ball is not in it.
        """
        for body in walker:
            for f in body.fixtures:
                f.filterData = Box2D.b2Filter(categoryBits=0x0002, maskBits=0x0005)
        self.ball = world.CreateDynamicBody(
            position=self.ball_start,
            fixtures=Box2D.b2FixtureDef(shape=Box2D.b2CircleShape(radius=1.0 / 3.0), density=0.5, friction=0.1,
                                        restitution=0.7, categoryBits=0x0004, maskBits=0x0003),
            linearDamping=1.0,
        )

    def kick_is_over(self, steps: int, kicked: bool, bx: float, by: float, vx: float, vy: float, hull) -> bool:
        """The end of a Kicker episode, once the policy has stopped acting (``steps > act_steps``): the
        ball has landed after a kick, or it rolls slower than 0.25 and has moved (or, if it never moved,
        the walker has come to rest). A fall or the hull touching the ball does not end a kick."""
        if steps <= self.act_steps:
            return False
        x0, y0 = self.ball_start
        landed = kicked and vy <= 0.0 and by <= y0 + 1e-3
        moved = abs(bx - x0) > 1e-5
        stopped = abs(vx) <= 0.25 and (moved or math.hypot(*hull.linearVelocity) <= 0.05)
        return stopped or landed

    def traced_body(self):
        """The body whose position trajectory plots draw: the ball."""
        return self.ball
