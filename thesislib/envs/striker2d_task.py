"""The 2D-Striker task (thesis §5.4), declared once for both engines.

A box striker pushes a puck around a walled Box2D arena. World units follow the
authors' environment (facts file, B2): a 100 x 100 arena lined by four 1-unit
walls (S, E, N, W), a puck of radius 2.5 starting at the centre-bottom, and a
10 x 5 box striker below it. Positions in the observation are normalised,
``x = (px - 50) / 50`` in [-1, 1] and ``y = (py - 25) / 50`` in [-0.5, 1.5]
(:func:`table_xy`); velocities are in world units per second.

Observation (14): striker x, y, angle; puck x, y; striker vx, vy, angular
velocity; puck vx, vy; the puck's distance to the four walls. Action (3):
clipped to [-1, 1], scaled by (10, 10, 1) and set as the striker's linear and
angular velocity (:meth:`Striker2DTask.command`). The policy acts for 100 steps,
then the striker stops; the episode ends when the puck has stopped (or after
1000 steps).

Descriptor: the puck's final x, y (30 bins each) and the wall-bounce code of
the first two distinct walls it touched (17 values): 15,300 cells.

How the engines use this module (:mod:`thesislib.envs.striker2d`): each
engine's class inherits :class:`Striker2DTask` (sizes, descriptor, the action
rule), ``Striker2DEnv(Striker2DTask, gym.Env)`` and
``LeanStriker2D(Striker2DTask)``, and runs its episodes in an :class:`Arena`:
the world in its start state, with the observation, the end of an episode, the
trace point and the behaviour read from it. The rules are written with the
floating-point operations, and their order, that the recorded results were
computed with (``tests/data/qd_digests.json``).
"""

from __future__ import annotations

import math

import Box2D
import numpy as np
from Box2D.b2 import circleShape, fixtureDef, polygonShape

from .descriptors import GridDescriptor, wall_code

__all__ = ["WIDTH", "FPS", "DT", "PUCK_START", "STRIKER_START", "ACTION_SCALES", "STOP", "table_xy",
           "Striker2DTask", "Arena"]

WIDTH = 100.0  # the arena is WIDTH x WIDTH, walls included
FPS = 25.0
DT = 1.0 / FPS  # seconds per step
PUCK_START = (50.0, 25.0)
STRIKER_START = (50.0, 10.0)
ACTION_SCALES = (10.0, 10.0, 1.0)  # action -> striker vx, vy, angular velocity
STOP = (0.0, 0.0, 0.0)  # the striker's velocity once the policy has stopped acting (after act_steps)


def table_xy(px: float, py: float) -> tuple[float, float]:
    """World position -> the observation's normalised table coordinates."""
    return (px - 50.0) / 50.0, (py - 25.0) / 50.0


class Striker2DTask:
    """2D-Striker: 14-D observation, 3-D velocity action, 15,300-cell descriptor."""

    obs_dim, act_dim = 14, 3
    max_steps = 1000
    act_steps = 100
    dt = DT
    descriptor = GridDescriptor(
        names=("wall code", "final puck y", "final puck x"),
        lows=(None, -0.465, -0.965),
        highs=(None, 1.465, 0.965),
        bins=(17, 30, 30),
    )

    @staticmethod
    def command(action) -> tuple[float, float, float]:
        """The striker's ``(vx, vy, angular velocity)`` for a policy action of 3 floats: each clipped to
        [-1, 1], then times :data:`ACTION_SCALES` (what ``np.clip(a, -1, 1) * (10, 10, 1)`` gives)."""
        u, v, w = action
        su, sv, sw = ACTION_SCALES
        return ((-1.0 if u < -1.0 else 1.0 if u > 1.0 else u) * su,
                (-1.0 if v < -1.0 else 1.0 if v > 1.0 else v) * sv,
                (-1.0 if w < -1.0 else 1.0 if w > 1.0 else w) * sw)


class _WallListener(Box2D.b2ContactListener):
    """Records the wall the puck touches, at each begin of a contact, in the arena's ``wall_hits``."""

    def __init__(self, arena):
        super().__init__()
        self.arena = arena

    def BeginContact(self, contact):
        a, b = contact.fixtureA.body, contact.fixtureB.body
        arena = self.arena
        if arena.puck in (a, b):
            other = b if a is arena.puck else a
            if other in arena.walls:
                arena.wall_hits.append(arena.walls.index(other))


class Arena:
    """One episode's world in the 2D-Striker's start state: walls, puck, striker, and the walls touched.

    A fresh world per episode: every episode starts from exactly the same simulator state.
    """

    def __init__(self):
        self.world = Box2D.b2World(gravity=(0, 0))
        self.wall_hits: list[int] = []  # wall ids (0..3 = S, E, N, W) in the order the puck touched them
        self.walls: list = []
        self.puck = self.striker = None
        self.world.contactListener = self._listener = _WallListener(self)
        half = WIDTH / 2
        specs = [((half, 0.5), (half, 0.5)), ((WIDTH - 0.5, half), (0.5, half)),  # S, E
                 ((half, WIDTH - 0.5), (half, 0.5)), ((0.5, half), (0.5, half))]  # N, W
        self.walls = [
            self.world.CreateStaticBody(position=pos, fixtures=fixtureDef(shape=polygonShape(box=box), friction=0.1,
                                                                          restitution=0.0))
            for pos, box in specs
        ]
        self.puck = self.world.CreateDynamicBody(
            position=PUCK_START, linearDamping=0.05, bullet=True,
            fixtures=fixtureDef(shape=circleShape(radius=2.5), density=5.0, friction=0.9, restitution=0.1),
        )
        self.striker = self.world.CreateDynamicBody(
            position=STRIKER_START, angle=0.0, linearDamping=0.05, angularDamping=0.5,
            fixtures=fixtureDef(shape=polygonShape(box=(5.0, 2.5)), density=5.0, friction=0.1),
        )

    def advance(self, vx: float, vy: float, omega: float) -> None:
        """One step: the striker's velocity set to ``(vx, vy, omega)`` (see :meth:`Striker2DTask.command`),
        then the world stepped by :data:`DT`."""
        self.striker.linearVelocity = (vx, vy)
        self.striker.angularVelocity = omega
        self.world.Step(DT, 10, 10)

    def observation(self) -> np.ndarray:
        """``(14,)`` the observation (see the module docstring)."""
        sx, sy = table_xy(*self.striker.position)
        px, py = table_xy(*self.puck.position)
        sv, pv = self.striker.linearVelocity, self.puck.linearVelocity
        return np.array([sx, sy, self.striker.angle, px, py, sv[0], sv[1], self.striker.angularVelocity,
                         pv[0], pv[1], py + 0.5, 1.0 - px, 1.5 - py, px + 1.0])

    def puck_stopped(self, command: tuple[float, float, float]) -> bool:
        """The end of an episode, after a step with the striker's velocity ``command``: the puck is (nearly)
        still, and it has moved from its start or the striker was not commanded to move."""
        if not math.hypot(*self.puck.linearVelocity) <= 0.009:
            return False
        px, py = self.puck.position
        u, v, w = command
        moved = math.hypot(px - PUCK_START[0], py - PUCK_START[1]) > 1e-6
        return moved or (abs(u) + abs(v)) + abs(w) <= 0.009

    def striker_speeds(self) -> tuple[float, float, float]:
        """The striker's vx, vy and angular velocity (its generalised velocities, for the energy fitness)."""
        v = self.striker.linearVelocity
        return v[0], v[1], self.striker.angularVelocity

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots: the puck position (normalised)."""
        return table_xy(*self.puck.position)

    def behaviour(self) -> np.ndarray:
        """``(3,)`` wall-bounce code, final puck y and x (normalised)."""
        px, py = table_xy(*self.puck.position)
        return np.array([wall_code(self.wall_hits), py, px])
