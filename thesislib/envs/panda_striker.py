"""Panda-Striker (thesis §5.4): a 7-DOF Franka Panda strikes a ball in a walled tray (PyBullet).

The Panda model comes from ``pybullet_data``; the table, the tray's four walls
and the ball are built from PyBullet primitives with the sizes and contact
parameters of the authors' assets (facts file, B2): time step 0.0165 s with 4
sub-steps, a 2.5 kg ball of radius 2.5 cm with restitution 1 starting at
(0, 0.55) on the table, table and walls with lateral friction 0.8 and
restitution 0.5. The arm starts with its hand just behind the ball (inverse
kinematics of the hand to (0, 0.5, 0.01), pointing down).

Observation (24): 7 joint positions, 7 joint velocities, hand position (3)
and orientation (Euler, 3), ball x, y and vx, vy. Action (7): target joint
velocities (velocity control). The policy acts for 100 steps, then the joints
are held still; the episode ends when the ball has stopped after moving away
from its start, or after 1000 steps. The original tests the ball's distance
from the *origin* instead of from its start, which is 0.55 m away, so its
episodes all ended after one step; here the test measures from the start.

Descriptor: like the 2D-Striker, the ball's final x, y (30 bins each over
x in [-0.46, 0.46], y in [0.32, 1.41]) and the 17-valued wall-bounce code.
"""

from __future__ import annotations

import math
import os

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .descriptors import GridDescriptor, wall_code

__all__ = ["PandaStrikerEnv"]

_BALL_START = (0.0, 0.55, 0.0)
_REST_POSE = (0.0, -0.215, 0.0, -2.57, 0.0, 2.356, 2.356)
_HAND = 8
_ARM = tuple(range(7))
# inner faces of the tray walls (x from -0.51 to 0.51, y from 0.27 to 1.46)
_TRAY = {"S": ((0.0, 0.26, 0.025), (0.53, 0.01, 0.05)), "E": ((0.52, 0.865, 0.025), (0.01, 0.605, 0.05)),
         "N": ((0.0, 1.47, 0.025), (0.53, 0.01, 0.05)), "W": ((-0.52, 0.865, 0.025), (0.01, 0.605, 0.05))}


class PandaStrikerEnv(gym.Env):
    """Panda-Striker: 24-D observation, 7-D joint-velocity action, 15,300-cell descriptor."""

    obs_dim, act_dim = 24, 7
    dt = 0.0165  # seconds per control step (the time unit of the energy fitness)
    max_steps = 1000
    act_steps = 100
    descriptor = GridDescriptor(
        names=("wall code", "final ball y", "final ball x"),
        lows=(None, 0.32, -0.46),
        highs=(None, 1.41, 0.46),
        bins=(17, 30, 30),
    )

    def __init__(self):
        import pybullet as p
        import pybullet_data

        self._p = p
        self.client = p.connect(p.DIRECT)
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setPhysicsEngineParameter(fixedTimeStep=0.0165, numSubSteps=4, numSolverIterations=5,
                                    deterministicOverlappingPairs=1, physicsClientId=c)
        data = pybullet_data.getDataPath()
        p.loadURDF(os.path.join(data, "plane.urdf"), (0, 0, -0.65), physicsClientId=c)
        table_shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=(1.0, 1.0, 0.025), physicsClientId=c)
        self.table = p.createMultiBody(0, table_shape, basePosition=(0, 0.6, -0.05), physicsClientId=c)
        self.walls = []
        for name in ("S", "E", "N", "W"):
            pos, half = _TRAY[name]
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            self.walls.append(p.createMultiBody(0, shape, basePosition=pos, physicsClientId=c))
        for body in [self.table, *self.walls]:
            p.changeDynamics(body, -1, lateralFriction=0.8, restitution=0.5, rollingFriction=0.005, physicsClientId=c)
        self.robot = p.loadURDF(os.path.join(data, "franka_panda/panda.urdf"), (0, 0, 0),
                                p.getQuaternionFromEuler((0, 0, math.pi / 2)), useFixedBase=True, physicsClientId=c)
        ball_shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.025, physicsClientId=c)
        self.ball = p.createMultiBody(2.5, ball_shape, basePosition=_BALL_START, physicsClientId=c)
        p.changeDynamics(self.ball, -1, restitution=1.0, physicsClientId=c)
        for j, q in zip(_ARM, _REST_POSE):
            p.resetJointState(self.robot, j, q, physicsClientId=c)
        target = p.calculateInverseKinematics(self.robot, _HAND, (0.0, 0.5, 0.01),
                                              p.getQuaternionFromEuler((0.0, -math.pi, math.pi / 2)),
                                              physicsClientId=c)
        self.start_pose = np.array(target[:7])
        for j, q in zip(_ARM, self.start_pose):
            p.resetJointState(self.robot, j, q, physicsClientId=c)
        self._state = p.saveState(physicsClientId=c)
        self.action_space = spaces.Box(-np.inf, np.inf, shape=(7,), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(24,), dtype=np.float64)
        self.steps = 0
        self.wall_hits: list[int] = []
        self._touching = [False] * 4

    def close(self):
        if getattr(self, "client", None) is not None:
            try:
                self._p.disconnect(physicsClientId=self.client)
            except Exception:
                pass
            self.client = None

    def __del__(self):
        self.close()

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        p, c = self._p, self.client
        p.restoreState(self._state, physicsClientId=c)
        p.setJointMotorControlArray(self.robot, _ARM, p.VELOCITY_CONTROL, targetVelocities=[0.0] * 7,
                                    physicsClientId=c)
        self.steps = 0
        self.wall_hits = []
        self._touching = [False] * 4
        return self._obs(), {}

    def _joints(self) -> tuple[np.ndarray, np.ndarray]:
        states = self._p.getJointStates(self.robot, _ARM, physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def _obs(self) -> np.ndarray:
        p, c = self._p, self.client
        q, dq = self._joints()
        self._dq = dq  # what joint_speeds() reports until the next step: read once, not twice
        hand = p.getLinkState(self.robot, _HAND, physicsClientId=c)
        pos, vel = p.getBasePositionAndOrientation(self.ball, physicsClientId=c)[0], \
            p.getBaseVelocity(self.ball, physicsClientId=c)[0]
        self._ball_xy, self._ball_v = (pos[0], pos[1]), (vel[0], vel[1])
        return np.concatenate([q, dq, hand[4], p.getEulerFromQuaternion(hand[5]), self._ball_xy, self._ball_v])

    def step(self, action):
        p, c = self._p, self.client
        a = np.asarray(action, dtype=np.float64)
        if self.steps >= self.act_steps:
            a = np.zeros(7)
        p.setJointMotorControlArray(self.robot, _ARM, p.VELOCITY_CONTROL, targetVelocities=a.tolist(),
                                    physicsClientId=c)
        p.stepSimulation(physicsClientId=c)
        self.steps += 1
        for i, wall in enumerate(self.walls):  # a new contact with a wall is one bounce
            touching = bool(p.getContactPoints(self.ball, wall, physicsClientId=c))
            if touching and not self._touching[i]:
                self.wall_hits.append(i)
            self._touching[i] = touching
        obs = self._obs()
        speed = math.hypot(*self._ball_v)
        moved = math.hypot(self._ball_xy[0] - _BALL_START[0], self._ball_xy[1] - _BALL_START[1]) > 1e-3
        terminated = speed <= 0.009 and (moved or (self.steps > self.act_steps))
        return obs, 0.0, bool(terminated), False, {}

    def joint_speeds(self) -> np.ndarray:
        """``(7,)`` the arm's joint velocities (rad/s), as read for the last observation."""
        return self._dq

    def render_rgb(self, width: int = 320, height: int = 240) -> np.ndarray:
        """The scene as an ``(height, width, 3)`` uint8 image, by PyBullet's software renderer (no OpenGL)."""
        p = self._p
        view = p.computeViewMatrix(cameraEyePosition=(0.0, -0.6, 1.3), cameraTargetPosition=(0.0, 0.75, -0.1),
                                   cameraUpVector=(0, 0, 1), physicsClientId=self.client)
        proj = p.computeProjectionMatrixFOV(fov=55, aspect=width / height, nearVal=0.05, farVal=5.0,
                                            physicsClientId=self.client)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER,
                                            physicsClientId=self.client)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[..., :3].copy()

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots: the ball position (m)."""
        return float(self._ball_xy[0]), float(self._ball_xy[1])

    def behaviour(self) -> np.ndarray:
        """``(3,)`` wall-bounce code, final ball y and x (m)."""
        return np.array([wall_code(self.wall_hits), self._ball_xy[1], self._ball_xy[0]])
