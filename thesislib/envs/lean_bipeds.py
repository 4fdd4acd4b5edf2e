"""Bipedal-Walker and Bipedal-Kicker on the lean engine (``engine="lean"``): the same Box2D calls, far less Python.

The tasks are declared in :mod:`thesislib.envs.biped_tasks`; the reference
engine (``engine="gymnasium"``, :mod:`thesislib.envs.bipeds`) runs them on
gymnasium's ``BipedalWalker`` class, one ``reset`` / ``step`` at a time. Most of
its time goes to Python around the physics: gymnasium's step body, ``np.clip``
on Python scalars, rebuilding the terrain through pybox2d's keyword layer, the
reward shaping nobody uses.

The classes here run a *whole episode* in one call (``episode``) and make
exactly the Box2D calls that shape the physics, with the same arguments and in
the same order as the reference:

* the world: the reference's terrain and gymnasium's random initial force (the
  same PCG64 draw), read once per process from the reference class
  (:meth:`~thesislib.envs.bipeds.BipedEnv.gymnasium_start`, so the Walker keeps
  gymnasium's seeded bumps), then the hull, legs and joints; gymnasium's own
  zero-action step; the task's start state (the move to the start position, the
  Kicker's collision filters and ball, the fixed push); the settling step;
* each step: the eight motor settings (speed and torque limit of the four
  joints), ``World.Step(1/50, 180, 60)``, and, only when the policy will read
  the observation, the ten lidar rays and the 24 values of gymnasium's state,
  rounded to float32 exactly as gymnasium rounds them.

What is skipped changes no simulator state: reward shaping, the per-step
observation once the Kicker's acting phase is over (no lidar, no policy), the
numpy round trips. Ray casts read the world without changing it, and
gymnasium's lidar keeps only ground fixtures (category bit 1: the terrain's
edges; the walker's parts and the ball have other bits), so the rays are cast
into a second world that holds the same terrain alone, built once per
process: the closest hit is the same edge at the same fraction, with one Python
callback per edge hit instead of one per leg as well. Contacts still go through
a listener with gymnasium's rules (the hull touching anything ends a Walker
episode; a lower leg's contact flag follows its *last* begin/end event),
because those flags are inputs of the policy and of the Walker's descriptor.
``tests/envs/test_lean_engine.py`` checks that both engines give bit-identical
:class:`~thesislib.evaluation.outcomes.Evaluation` records on random, Glorot and evolved
policies.

The engine pattern (the same for every lean class, :class:`LeanStriker2D
<thesislib.envs.striker2d.LeanStriker2D>` too): a lean class is its task's class
plus the lean machinery, ``LeanWalker(WalkerTask, LeanBiped)``, as the
gymnasium one is ``WalkerEnv(WalkerTask, BipedEnv)``. Both engines therefore
read one declaration of the task's constants and call the same rules (start
state, observation, end, ball, descriptor). A lean class does not subclass its
gymnasium class: it is not a gymnasium environment (no ``reset`` / ``step``, no
per-step state between calls, its own world), and inheriting gymnasium's
machinery would give it methods and attributes that do not describe it. What
it needs from the reference engine, the terrain gymnasium's reset generates,
it asks for through the public :meth:`~thesislib.envs.bipeds.BipedEnv.gymnasium_start`.
"""

from __future__ import annotations

import functools
import math

import Box2D
import numpy as np
from Box2D import _Box2D
from gymnasium.envs.box2d import bipedal_walker as bw

from . import bipeds
from .biped_tasks import DT, START_Y, BallFlight, Gait, KickerTask, WalkerTask, ground_height
from .episode import NonFiniteAction

__all__ = ["LeanWalker", "LeanKicker", "forward"]

_FPS = bw.FPS
_DT = DT  # gymnasium's World.Step time step, the task's dt
_VEL_ITERS, _POS_ITERS = 6 * 30, 2 * 30  # gymnasium's solver iterations
_INIT_X = bw.TERRAIN_STEP * bw.TERRAIN_STARTPAD / 2  # gymnasium's spawn point, before our move
_INIT_Y = bw.TERRAIN_HEIGHT + 2 * bw.LEG_H
# Offsets of the ten lidar end points from the hull centre, as gymnasium computes them.
_RAYS = [(math.sin(1.5 * i / 10.0) * bw.LIDAR_RANGE, math.cos(1.5 * i / 10.0) * bw.LIDAR_RANGE) for i in range(10)]
_VX_SCALE = bw.VIEWPORT_W / bw.SCALE  # state[2] = 0.3 * vx * _VX_SCALE / FPS
_VY_SCALE = bw.VIEWPORT_H / bw.SCALE
_HIP, _KNEE, _TORQUE = bw.SPEED_HIP, bw.SPEED_KNEE, bw.MOTORS_TORQUE
_TERRAIN_END_X = (bw.TERRAIN_LENGTH - bw.TERRAIN_GRASS) * bw.TERRAIN_STEP  # gymnasium ends the episode here

# Raw SWIG entry points: the same C++ calls as pybox2d's properties, without the Python property layer.
_get_pos = _Box2D.b2Body___GetPosition
_get_vel = _Box2D.b2Body___GetLinearVelocity
_get_angle = _Box2D.b2Body___GetAngle
_get_omega = _Box2D.b2Body___GetAngularVelocity
_joint_angle = _Box2D.b2RevoluteJoint___GetJointAngle
_joint_speed = _Box2D.b2RevoluteJoint___GetJointSpeed
_set_speed = _Box2D.b2RevoluteJoint___SetMotorSpeed
_set_torque = _Box2D.b2RevoluteJoint___SetMaxMotorTorque
_create_body = _Box2D.b2World___CreateBody
_create_fixture = _Box2D.b2Body___CreateFixture
_step = _Box2D.b2World_Step
_raycast = _Box2D.b2World_RayCast
_x, _y = _Box2D.b2Vec2_x_get, _Box2D.b2Vec2_y_get


def _xy(vec) -> tuple[float, float]:
    return _x(vec), _y(vec)


def forward(spec, layers):
    """``obs (obs_dim,) -> action (act_dim,)`` for the MLP ``layers``: :meth:`MLPSpec.act`, unrolled.

    The same numpy operations in the same order, so the same bits, without the loop.
    """
    if len(layers) == 3:
        (W0, b0), (W1, b1), (W2, b2) = layers
        tanh = np.tanh
        return lambda obs: tanh(tanh(obs @ W0 + b0) @ W1 + b1) @ W2 + b2
    return lambda obs: spec.act(layers, obs)


def _abs_change(speeds, prev) -> float:
    """``sum_j |speeds_j - prev_j|`` over 4 joints, summed left to right as numpy sums 4 values (the reference)."""
    return ((abs(speeds[0] - prev[0]) + abs(speeds[1] - prev[1])) + abs(speeds[2] - prev[2])) + abs(speeds[3] - prev[3])


@functools.cache
def _recipe(reference: type) -> dict:
    """What every episode of the gymnasium class ``reference`` shares: its terrain fixtures, gymnasium's random
    force, the ground's height at the start, and the terrain alone in a world for the lidar."""
    start = reference.gymnasium_start()
    if not all(fd.filter.categoryBits & 1 for fd in start.fixtures):
        raise RuntimeError(f"{reference.__name__}: a terrain fixture is not in gymnasium's ground category")
    # The lidar only ever reports ground fixtures (category bit 1): the terrain. A world holding the
    # terrain alone, never stepped, gives every ray the same closest hit as the episode's world, with
    # one callback per hit edge instead of one per leg and ball as well.
    lidar_world = Box2D.b2World()
    static = Box2D.b2BodyDef()
    for fd in start.fixtures:
        _create_fixture(_create_body(lidar_world, static), fd)
    return {"fixtures": start.fixtures, "force": start.force, "lidar_world": lidar_world,
            "ground_at_start": ground_height(start.terrain_x, start.terrain_y, reference.start_x)}


class _Contacts(Box2D.b2ContactListener):
    """gymnasium's contact rules, on this episode's bodies (see the module docstring)."""

    def __init__(self, hull, lower_left, lower_right):
        super().__init__()
        self.hull, self.lower = hull, (lower_left, lower_right)
        self.game_over = False
        self.ground = [False, False]

    def BeginContact(self, contact):
        a, b = contact.fixtureA.body, contact.fixtureB.body
        if self.hull == a or self.hull == b:
            self.game_over = True
        for i, leg in enumerate(self.lower):
            if leg in (a, b):
                self.ground[i] = True

    def EndContact(self, contact):
        a, b = contact.fixtureA.body, contact.fixtureB.body
        for i, leg in enumerate(self.lower):
            if leg in (a, b):
                self.ground[i] = False


class _Lidar(Box2D.b2RayCastCallback):
    """gymnasium's lidar callback, on the terrain-only world (see ``_recipe``): the closest edge along the ray."""

    fraction = 1.0

    def ReportFixture(self, fixture, point, normal, fraction):
        self.fraction = fraction
        return fraction


def _motors(joints, action) -> None:
    """gymnasium's torque control, joint by joint: speed = max speed x sign(a), torque limit = 80 x clip(|a|, 0, 1)."""
    j0, j1, j2, j3 = joints
    a0, a1, a2, a3 = action
    m0, m1, m2, m3 = abs(a0), abs(a1), abs(a2), abs(a3)
    _set_speed(j0, _HIP * (1.0 if a0 > 0 else -1.0 if a0 < 0 else 0.0))
    _set_torque(j0, _TORQUE * (m0 if m0 < 1.0 else 1.0))
    _set_speed(j1, _KNEE * (1.0 if a1 > 0 else -1.0 if a1 < 0 else 0.0))
    _set_torque(j1, _TORQUE * (m1 if m1 < 1.0 else 1.0))
    _set_speed(j2, _HIP * (1.0 if a2 > 0 else -1.0 if a2 < 0 else 0.0))
    _set_torque(j2, _TORQUE * (m2 if m2 < 1.0 else 1.0))
    _set_speed(j3, _KNEE * (1.0 if a3 > 0 else -1.0 if a3 < 0 else 0.0))
    _set_torque(j3, _TORQUE * (m3 if m3 < 1.0 else 1.0))


_ZERO = (0.0, 0.0, 0.0, 0.0)


class LeanBiped:
    """The lean engine of a biped task (the task class comes first in a subclass's bases).

    ``reference`` is the gymnasium engine's class of the same task: the lean engine replays its reset
    (terrain, random initial force; :func:`_recipe`).
    """

    reference: type

    def __init__(self):
        self._recipe = _recipe(self.reference)
        self._static = Box2D.b2BodyDef()  # static, at the origin: the terrain's body definition
        self._lidar = _Lidar()

    # -- the world -------------------------------------------------------
    def _build(self):
        """A fresh world in the reference's start state, up to (not including) the settling step."""
        world = Box2D.b2World()
        static = self._static
        for fd in self._recipe["fixtures"]:
            _create_fixture(_create_body(world, static), fd)
        hull = world.CreateDynamicBody(position=(_INIT_X, _INIT_Y), fixtures=bw.HULL_FD)
        hull.ApplyForceToCenter((self._recipe["force"], 0), True)
        legs, joints = [], []
        for i in (-1, +1):
            leg = world.CreateDynamicBody(position=(_INIT_X, _INIT_Y - bw.LEG_H / 2 - bw.LEG_DOWN), angle=i * 0.05,
                                          fixtures=bw.LEG_FD)
            joints.append(world.CreateJoint(bw.revoluteJointDef(
                bodyA=hull, bodyB=leg, localAnchorA=(0, bw.LEG_DOWN), localAnchorB=(0, bw.LEG_H / 2),
                enableMotor=True, enableLimit=True, maxMotorTorque=bw.MOTORS_TORQUE, motorSpeed=i,
                lowerAngle=-0.8, upperAngle=1.1)))
            legs.append(leg)
            lower = world.CreateDynamicBody(position=(_INIT_X, _INIT_Y - bw.LEG_H * 3 / 2 - bw.LEG_DOWN),
                                            angle=i * 0.05, fixtures=bw.LOWER_FD)
            joints.append(world.CreateJoint(bw.revoluteJointDef(
                bodyA=leg, bodyB=lower, localAnchorA=(0, -bw.LEG_H / 2), localAnchorB=(0, bw.LEG_H / 2),
                enableMotor=True, enableLimit=True, maxMotorTorque=bw.MOTORS_TORQUE, motorSpeed=1,
                lowerAngle=-1.6, upperAngle=-0.1)))
            legs.append(lower)
        contacts = _Contacts(hull, legs[1], legs[3])
        world.contactListener = contacts
        _motors(joints, _ZERO)  # gymnasium's reset ends with one zero-action step
        _step(world, _DT, _VEL_ITERS, _POS_ITERS)
        self.world, self.hull, self.legs, self.joints, self.contacts = world, hull, legs, joints, contacts
        self.set_start(world, hull, legs, self._recipe["ground_at_start"])
        contacts.ground[:] = [False, False]
        contacts.game_over = False
        _motors(joints, _ZERO)  # the settling step; its observation is the first one the policy sees
        _step(world, _DT, _VEL_ITERS, _POS_ITERS)

    def _state(self, speeds) -> np.ndarray:
        """gymnasium's 24 state values, rounded to float32; ``speeds`` are the 4 joint speeds."""
        hull, (j0, j1, j2, j3), ground = self.hull, self.joints, self.contacts.ground
        vel, pos = _get_vel(hull), _get_pos(hull)
        px, py = _x(pos), _y(pos)
        world, lidar = self._recipe["lidar_world"], self._lidar
        p1 = (px, py)
        fractions = []
        for ox, oy in _RAYS:
            lidar.fraction = 1.0
            _raycast(world, lidar, p1, (px + ox, py - oy))
            fractions.append(lidar.fraction)
        return np.array([
            _get_angle(hull), 2.0 * _get_omega(hull) / _FPS,
            0.3 * _x(vel) * _VX_SCALE / _FPS, 0.3 * _y(vel) * _VY_SCALE / _FPS,
            _joint_angle(j0), speeds[0] / _HIP, _joint_angle(j1) + 1.0, speeds[1] / _KNEE,
            1.0 if ground[0] else 0.0,
            _joint_angle(j2), speeds[2] / _HIP, _joint_angle(j3) + 1.0, speeds[3] / _KNEE,
            1.0 if ground[1] else 0.0,
            *fractions,
        ], dtype=np.float32)

    def _speeds(self) -> tuple[float, float, float, float]:
        j0, j1, j2, j3 = self.joints
        return _joint_speed(j0), _joint_speed(j1), _joint_speed(j2), _joint_speed(j3)

    def handles(self) -> dict:
        """What a compiled loop needs to build and run this task's episode as :meth:`_build` and the
        episode loop do (:mod:`thesislib.envs.compiled_box2d`): gymnasium's fixtures, spawn point, random
        force and constants, the task's start, and the lidar's world."""
        return {"terrain": list(self._recipe["fixtures"]), "hull_fd": bw.HULL_FD, "leg_fd": bw.LEG_FD,
                "lower_fd": bw.LOWER_FD, "force": float(self._recipe["force"]), "init_x": _INIT_X, "init_y": _INIT_Y,
                "leg_h": bw.LEG_H, "leg_down": bw.LEG_DOWN, "start_x": float(self.start_x),
                "ground_at_start": float(self._recipe["ground_at_start"]),
                "start_y_offset": START_Y - bw.TERRAIN_HEIGHT, "push": float(self.push),
                "kicker": isinstance(self, KickerTask),
                "ball_start": tuple(map(float, getattr(self, "ball_start", (0, 0)))),
                "lidar_world": self._recipe["lidar_world"], "dt": _DT, "fps": float(_FPS), "hip": float(_HIP),
                "knee": float(_KNEE), "torque": float(_TORQUE), "vx_scale": _VX_SCALE, "vy_scale": _VY_SCALE,
                "vel_iters": _VEL_ITERS, "pos_iters": _POS_ITERS, "rays": _RAYS, "normalise": self.normalise,
                "obs_scale": self.obs_scale, "limits": [tuple(map(float, lim)) for lim in self.position_limits],
                "obs_dim": self.obs_dim, "terrain_end_x": _TERRAIN_END_X}

class LeanWalker(WalkerTask, LeanBiped):
    """Bipedal-Walker on the lean engine (the task: :class:`~thesislib.envs.biped_tasks.WalkerTask`)."""

    reference = bipeds.WalkerEnv

    def _obs(self, speeds) -> np.ndarray:
        return self.observation(self._state(speeds), list(_xy(_get_pos(self.hull))))

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """One episode of the MLP ``layers``: ``(behaviour (4,), sum |dq|, length, trace points)``.

        Raises :class:`NonFiniteAction` if the policy outputs NaN or inf.
        """
        self._build()
        hull, joints, contacts, world = self.hull, self.joints, self.contacts, self.world
        traced = self.traced_body()
        prev = self._speeds()
        obs = self._obs(prev)
        trace = [_xy(_get_pos(traced))] if keep_trace else None
        gait = Gait()
        accel, length = 0.0, 0
        policy, max_steps = forward(spec, layers), self.max_steps
        for t in range(max_steps):
            action = policy(obs).tolist()
            a0, a1, a2, a3 = action
            if not math.isfinite(a0 + a1 + a2 + a3):  # the reference's action.sum(): the same left-to-right sum
                raise NonFiniteAction
            _motors(joints, action)
            _step(world, _DT, _VEL_ITERS, _POS_ITERS)
            speeds = self._speeds()
            pos = _get_pos(hull)
            px, py = _x(pos), _y(pos)
            length = t + 1
            gait.add(py, contacts.ground[0], contacts.ground[1])
            vel = _get_vel(hull)
            vx, vy = _x(vel), _y(vel)
            # gymnasium's ends (the hull touched something, the walker left the terrain), then the task's
            terminated = (contacts.game_over or px < 0 or px > _TERRAIN_END_X or self.stands_still(vx, vy, length))
            accel += _abs_change(speeds, prev)
            prev = speeds
            if keep_trace and length % trace_every == 0:
                trace.append(_xy(_get_pos(traced)))
            if terminated or length == max_steps:
                break
            obs = self._obs(speeds)
        values = gait.values(_x(_get_pos(hull)))
        if keep_trace:
            trace.append(_xy(_get_pos(traced)))
        return values, accel, length, trace


if LeanWalker.act_steps != LeanWalker.max_steps:  # its episode loop lets the policy act on every step
    raise RuntimeError("LeanWalker assumes the Walker's policy acts for the whole episode")


class LeanKicker(KickerTask, LeanBiped):
    """Bipedal-Kicker on the lean engine (the task: :class:`~thesislib.envs.biped_tasks.KickerTask`)."""

    reference = bipeds.KickerEnv

    def _obs(self, speeds) -> np.ndarray:
        external = [*_xy(_get_pos(self.hull)), *_xy(_get_pos(self.ball)), *_xy(_get_vel(self.ball))]
        return self.observation(self._state(speeds), external)

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """One episode: ``(behaviour (2,), sum |dq|, length, trace points)``; see :meth:`LeanWalker.episode`.

        The policy (and the lidar and observation it reads) runs only for the
        first ``act_steps`` steps; afterwards the torques are zero.
        """
        self._build()
        hull, ball, joints, world = self.hull, self.ball, self.joints, self.world
        traced = self.traced_body()
        act_steps, max_steps = self.act_steps, self.max_steps
        prev = self._speeds()
        obs = self._obs(prev)
        trace = [_xy(_get_pos(traced))] if keep_trace else None
        flight = BallFlight(_y(_get_pos(ball)))
        accel, length = 0.0, 0
        policy = forward(spec, layers)
        for t in range(max_steps):
            if t < act_steps:
                action = policy(obs).tolist()
                a0, a1, a2, a3 = action
                if not math.isfinite(a0 + a1 + a2 + a3):
                    raise NonFiniteAction
                _motors(joints, action)
            else:
                if t == act_steps:
                    # From here on nothing reads the contact flags (they only feed the observation),
                    # and a listener changes no physics: drop it, and its per-contact Python calls.
                    world.contactListener = None
                _motors(joints, _ZERO)
            _step(world, _DT, _VEL_ITERS, _POS_ITERS)
            speeds = self._speeds()
            pos, vel = _get_pos(ball), _get_vel(ball)
            bx, by, vx, vy = _x(pos), _y(pos), _x(vel), _y(vel)
            length = t + 1
            flight.add(by, vy)
            terminated = self.kick_is_over(length, flight.kicked, bx, by, vx, vy, hull)
            accel += _abs_change(speeds, prev)
            prev = speeds
            if keep_trace and length % trace_every == 0:
                trace.append(_xy(_get_pos(traced)))
            if terminated or length == max_steps:
                break
            if length < act_steps:
                obs = self._obs(speeds)
        values = flight.values(_x(_get_pos(ball)))
        if keep_trace:
            trace.append(_xy(_get_pos(traced)))
        return values, accel, length, trace
