"""The MuJoCo one-shot striker of thesis §3.4.1 (2 and 5 links).

A planar arm of ``n_links`` equal links, with a fingertip at its end, starts in
a fixed pose below a puck. A *trial* is one movement: every joint is driven
from the start pose to ``start + displacement`` along a straight line in
joint space over a fixed time (100 control steps of 0.02 s), by position
actuators. The fingertip may hit the puck, which then slides on the table; it
may also hit one of the three walls, which stops the movement. The trial's
outcome is where the puck went, in polar coordinates about its start: angle
in degrees (0 = straight ahead, +y; positive towards -x) and distance in cm.

Geometry and dynamics follow the authors' model (facts file, part A1),
rewritten here as MJCF: timestep 0.01 s (RK4), hinge joints with armature 1
and damping 1, an effective position gain of 100 N m/rad (their gear 10 and
action x 10), a 2.5 cm puck on x/y slides (armature 1, damping 0.1, +-0.3 m),
and contacts only between the fingertip and the puck or the walls.

Two choices, both switchable:

``outcome="fixed-time"`` (default)
    the puck's position at t = 2 s, the end of the movement, as in the
    authors' code. ``outcome="rest"`` keeps simulating with the arm held until
    the puck stops (the thesis' wording: "final resting position").
``fail_on_wall=False`` (default)
    a trial fails when the puck did not move; a wall contact only stops the
    arm (the puck keeps sliding until the outcome time). ``True`` also counts
    every wall contact as a failure, as the thesis text says.

The chapter notebook measures what each choice changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "JOINT_RANGES",
    "START_POSE",
    "TrialOutcome",
    "PuckProperties",
    "StrikerOneShot",
    "joint_limits",
    "striker_xml",
]

#: Initial joint angles (radians) of the authors' models.
START_POSE = {2: (-1.0, 2.0), 5: (-1.2, 2.5, 0.0, -2.5, 1.2)}
#: Displacement range of the base joint and of every other joint (radians), thesis §3.4.1.1.
JOINT_RANGES = (math.pi / 2, math.pi)
_LINK = {2: (0.15, 0.16), 5: (0.07, 0.08)}  # link length, fingertip offset on the last link
_CONTROL_STEPS = 100
_FRAME_SKIP = 2
_MOVE_EPS = 1e-4  # the puck "moved" when it is more than 0.1 mm from its start


def joint_limits(n_links: int) -> np.ndarray:
    """``(n_links,)`` half-ranges of the displacement of each joint: pi/2 for joint 0, pi for the others."""
    return np.array([JOINT_RANGES[0]] + [JOINT_RANGES[1]] * (n_links - 1))


@dataclass(frozen=True)
class PuckProperties:
    """The puck's dynamics, changed by the transfer experiment.

    Attributes:
        friction: sliding friction coefficient of the puck's contact with the fingertip.
        damping: viscous damping of the puck's slide joints (N s/m); it is what slows the puck down.
        mass_scale: factor on the puck's inertia. The authors' model gives the slides an
            armature of 1 kg next to the puck's 65 g, so the armature is the puck's
            effective mass; both are scaled together.
    """

    friction: float = 1.0
    damping: float = 0.1
    mass_scale: float = 1.0

    def __post_init__(self):
        for name in ("friction", "damping", "mass_scale"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"PuckProperties.{name} must be a positive number; got {value!r}")


@dataclass(frozen=True)
class TrialOutcome:
    """What one trial did.

    Attributes:
        success: the trial counts as successful (the puck moved; see ``fail_on_wall``).
        angle: puck direction in degrees about its start (0 = +y, positive towards -x).
        distance: puck distance from its start in cm.
        puck_moved: the puck left its start position.
        wall_contact: the fingertip touched a wall (which stopped the arm).
        steps: control steps of the movement executed before it ended or was stopped.
        puck_xy: final puck position in metres, shape ``(2,)``.
        error: a simulator failure, if one happened (then ``success`` is False).
    """

    success: bool
    angle: float
    distance: float
    puck_moved: bool
    wall_contact: bool
    steps: int
    puck_xy: tuple[float, float] = (0.0, 0.0)
    error: str | None = None
    path: np.ndarray | None = field(default=None, repr=False, compare=False)


def striker_xml(n_links: int, puck: PuckProperties = PuckProperties()) -> str:
    """The MJCF model of the ``n_links`` striker (2 or 5)."""
    if n_links not in START_POSE:
        raise ValueError(f"n_links must be one of {sorted(START_POSE)}; got {n_links!r}")
    length, tip = _LINK[n_links]
    puck_mass = (4.0 / 3.0) * math.pi * 0.025**3 * 1000.0 * puck.mass_scale
    chain_open, chain_close = [], []
    for i in range(n_links):
        pos = "0 -0.22 0.01" if i == 0 else f"0 {length} 0"
        limit = "-1.5708 1.5708" if i == 0 else "-3.1416 3.1416"
        rgba = ("0.0 0.45 0.7 1", "0.9 0.6 0.0 1", "0.0 0.62 0.45 1", "0.8 0.47 0.65 1", "0.34 0.71 0.91 1")[i]
        chain_open.append(
            f'<body name="link{i}" pos="{pos}">'
            f'<joint name="joint{i}" type="hinge" axis="0 0 1" range="{limit}"/>'
            f'<geom name="link{i}_geom" type="capsule" fromto="0 0 0 0 {length} 0" size="0.01" rgba="{rgba}"/>'
        )
        chain_close.append("</body>")
    fingertip = (
        f'<body name="fingertip" pos="0 {tip} 0">'
        '<geom name="fingertip" type="sphere" size="0.01" contype="1" conaffinity="1" rgba="0.2 0.2 0.2 1"/></body>'
    )
    actuators = "".join(f'<position joint="joint{i}" kp="100" ctrllimited="false"/>' for i in range(n_links))
    arm = "".join(chain_open) + fingertip + "".join(reversed(chain_close))
    return f"""
<mujoco model="striker_oneshot_{n_links}link">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="0" conaffinity="0" friction="1 0.1 0.1" density="1000"/>
  </default>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="table" type="plane" pos="0 0 -0.03" size="0.4 0.4 0.01" rgba="0.93 0.93 0.93 1"/>
    <geom name="wall_S" type="capsule" fromto="-0.16 -0.25 0.01 0.16 -0.25 0.01" size="0.02" conaffinity="1"
          rgba="0.1 0.1 0.1 1"/>
    <geom name="wall_E" type="capsule" fromto="0.16 -0.25 0.01 0.16 0 0.01" size="0.02" conaffinity="1"
          rgba="0.1 0.1 0.1 1"/>
    <geom name="wall_W" type="capsule" fromto="-0.16 -0.25 0.01 -0.16 0 0.01" size="0.02" conaffinity="1"
          rgba="0.1 0.1 0.1 1"/>
    {arm}
    <body name="puck" pos="0 0 0">
      <joint name="puck_x" type="slide" axis="1 0 0" range="-0.3 0.3" armature="{puck.mass_scale:.9g}"
             damping="{puck.damping:.9g}"/>
      <joint name="puck_y" type="slide" axis="0 1 0" range="-0.3 0.3" armature="{puck.mass_scale:.9g}"
             damping="{puck.damping:.9g}"/>
      <geom name="puck" type="sphere" size="0.025" mass="{puck_mass:.9g}" contype="2" conaffinity="3"
            friction="{puck.friction:.9g} 0.1 0.1" rgba="0.0 0.3 0.9 1"/>
    </body>
  </worldbody>
  <actuator>{actuators}</actuator>
</mujoco>
"""


class StrikerOneShot:
    """The one-shot striker simulation: one call of :meth:`run_trial` is one trial.

    Args:
        n_links: 2 or 5.
        puck: the puck's dynamics (friction, damping, mass).
        outcome: ``"fixed-time"`` (puck position at t = 2 s) or ``"rest"`` (where it stops).
        fail_on_wall: also count a wall contact as a failed trial (thesis wording).
        rest_speed: with ``outcome="rest"``, the puck is at rest below this speed (m/s).
        max_rest_time: with ``outcome="rest"``, stop simulating after this many seconds.

    The simulation is deterministic: the same displacement gives the same outcome.
    """

    OUTCOMES = ("fixed-time", "rest")

    def __init__(
        self,
        n_links: int = 2,
        puck: PuckProperties | None = None,
        outcome: str = "fixed-time",
        fail_on_wall: bool = False,
        rest_speed: float = 1e-3,
        max_rest_time: float = 60.0,
    ):
        import mujoco

        if outcome not in self.OUTCOMES:
            raise ValueError(f"outcome must be one of {', '.join(self.OUTCOMES)}; got {outcome!r}")
        self.n_links = int(n_links)
        self.puck = puck if puck is not None else PuckProperties()
        self.outcome = outcome
        self.fail_on_wall = bool(fail_on_wall)
        self.rest_speed = float(rest_speed)
        self.max_rest_time = float(max_rest_time)
        self._mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(striker_xml(self.n_links, self.puck))
        self.data = mujoco.MjData(self.model)
        self.start_pose = np.array(START_POSE[self.n_links])
        self.limits = joint_limits(self.n_links)
        name = lambda kind, n: mujoco.mj_name2id(self.model, kind, n)  # noqa: E731
        self._fingertip = name(mujoco.mjtObj.mjOBJ_GEOM, "fingertip")
        self._walls = np.array([name(mujoco.mjtObj.mjOBJ_GEOM, w) for w in ("wall_S", "wall_E", "wall_W")])
        self._puck_qpos = np.array(
            [self.model.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ("puck_x", "puck_y")]
        )
        self._puck_dof = np.array(
            [self.model.jnt_dofadr[name(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ("puck_x", "puck_y")]
        )
        self.dt = self.model.opt.timestep * _FRAME_SKIP
        self.trials_run = 0
        self.sim_errors = 0

    # -- pickling (a search sent to a worker process takes its simulator along) ------------
    def __getstate__(self) -> dict:
        """The constructor's arguments and the counters: the MuJoCo model is rebuilt from them (each
        trial resets the simulation, so nothing else carries over)."""
        return {"n_links": self.n_links, "puck": self.puck, "outcome": self.outcome,
                "fail_on_wall": self.fail_on_wall, "rest_speed": self.rest_speed,
                "max_rest_time": self.max_rest_time, "trials_run": self.trials_run, "sim_errors": self.sim_errors}

    def __setstate__(self, state: dict) -> None:
        counters = {k: state[k] for k in ("trials_run", "sim_errors")}
        self.__init__(**{k: v for k, v in state.items() if k not in counters})
        self.trials_run, self.sim_errors = counters["trials_run"], counters["sim_errors"]

    @property
    def n_params(self) -> int:
        return self.n_links

    def check_displacement(self, displacement) -> np.ndarray:
        """``displacement`` as a float array of shape ``(n_links,)``, or a clear error."""
        d = np.asarray(displacement, dtype=np.float64).reshape(-1)
        if d.shape[0] != self.n_links:
            raise ValueError(f"displacement must have {self.n_links} values (one per joint); got {d.shape[0]}")
        if not np.all(np.isfinite(d)):
            raise ValueError("displacement contains NaN or inf")
        over = np.abs(d) > self.limits + 1e-9
        if np.any(over):
            j = int(np.flatnonzero(over)[0])
            raise ValueError(
                f"displacement[{j}] = {d[j]:.4g} is outside the joint range +-{self.limits[j]:.4g} rad "
                f"(joint 0: +-pi/2, other joints: +-pi)"
            )
        return d

    def _reset(self) -> None:
        mj = self._mj
        mj.mj_resetData(self.model, self.data)
        self.data.qpos[: self.n_links] = self.start_pose
        self.data.ctrl[:] = self.start_pose
        mj.mj_forward(self.model, self.data)

    def _touches_wall(self) -> bool:
        ncon = self.data.ncon
        if ncon == 0:
            return False
        g = self.data.contact.geom[:ncon]
        tip = (g[:, 0] == self._fingertip) | (g[:, 1] == self._fingertip)
        wall = np.isin(g[:, 0], self._walls) | np.isin(g[:, 1], self._walls)
        return bool(np.any(tip & wall))

    def run_trial(self, displacement, record_path: bool = False) -> TrialOutcome:
        """Execute one trial with joint ``displacement`` (radians, shape ``(n_links,)``).

        A simulator error is caught and reported in :attr:`TrialOutcome.error` (and
        counted in :attr:`sim_errors`), never raised.
        """
        d = self.check_displacement(displacement)
        self.trials_run += 1
        try:
            return self._simulate(d, record_path)
        except Exception as exc:  # a crashing simulator is a failed, counted trial
            self.sim_errors += 1
            return TrialOutcome(False, 0.0, 0.0, False, False, 0, error=f"{type(exc).__name__}: {exc}")

    def _simulate(self, d: np.ndarray, record_path: bool) -> TrialOutcome:
        mj, model, data = self._mj, self.model, self.data
        self._reset()
        ramp = np.linspace(0.0, 1.0, _CONTROL_STEPS)
        path = [data.qpos[self._puck_qpos].copy()] if record_path else None
        wall = False
        steps = 0
        for i in range(_CONTROL_STEPS):
            data.ctrl[:] = self.start_pose + ramp[i] * d
            mj.mj_step(model, data, _FRAME_SKIP)
            steps = i + 1
            if record_path:
                path.append(data.qpos[self._puck_qpos].copy())
            if self._touches_wall():
                wall = True
                break
        if wall:  # the arm stops where it is; the puck slides on until the outcome time
            data.ctrl[:] = data.qpos[: self.n_links]
            remaining = _CONTROL_STEPS - steps
            for _ in range(remaining):
                mj.mj_step(model, data, _FRAME_SKIP)
                if record_path:
                    path.append(data.qpos[self._puck_qpos].copy())
        if self.outcome == "rest":
            t_end = data.time + self.max_rest_time
            while data.time < t_end and np.linalg.norm(data.qvel[self._puck_dof]) > self.rest_speed:
                mj.mj_step(model, data, 10 * _FRAME_SKIP)
                if record_path:
                    path.append(data.qpos[self._puck_qpos].copy())
        if not np.all(np.isfinite(data.qpos)):
            raise FloatingPointError("simulation diverged (non-finite state)")
        x, y = (float(v) for v in data.qpos[self._puck_qpos])
        radius = math.hypot(x, y)
        moved = radius > _MOVE_EPS
        success = moved and not (self.fail_on_wall and wall)
        angle = math.degrees(math.atan2(-x, y)) if moved else 0.0
        return TrialOutcome(
            success=success,
            angle=angle,
            distance=100.0 * radius if moved else 0.0,
            puck_moved=moved,
            wall_contact=wall,
            steps=steps,
            puck_xy=(x, y),
            path=np.asarray(path) if record_path else None,
        )

    def run_test(self, displacement, target_angle: float, target_distance: float) -> tuple[TrialOutcome, float]:
        """Run a test trial; returns the outcome and the puck's distance to the target in cm.

        The target sits at ``target_distance`` cm in direction ``target_angle`` degrees.
        """
        out = self.run_trial(displacement)
        a = math.radians(target_angle)
        tx, ty = -target_distance / 100.0 * math.sin(a), target_distance / 100.0 * math.cos(a)
        px, py = out.puck_xy
        return out, 100.0 * math.hypot(px - tx, py - ty)

    def fingertip_xy(self) -> np.ndarray:
        """Fingertip position (m) in the start pose, shape ``(2,)``."""
        self._reset()
        return self.data.geom_xpos[self._fingertip][:2].copy()
