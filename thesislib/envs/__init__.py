"""Simulated environments of the thesis.

* :mod:`.striker_oneshot`  the MuJoCo one-shot striker, 2 and 5 links (chapter 3)
* :mod:`.bipeds`           Bipedal-Walker and Bipedal-Kicker on gymnasium's Box2D walker (chapters 4-5)
* :mod:`.striker2d`        the 2D-Striker (Box2D)
* :mod:`.panda_striker`    the Panda-Striker (PyBullet)
* :mod:`.registry`         names, gymnasium ids and policy shapes of the chapter 4-5 environments
* :mod:`.descriptors`      behaviour-descriptor grids and the 17 wall-bounce codes
* :mod:`.pictures`, :mod:`.render`  frames, rollout strips and the striker's top view

Gymnasium ids are registered on import of :mod:`thesislib.envs.gym_envs`.
The Box2D and PyBullet modules are imported only when used.
"""

from .registry import ENVIRONMENTS, env_info, make_env
from .striker_oneshot import PuckProperties, StrikerOneShot, TrialOutcome, joint_limits

__all__ = ["ENVIRONMENTS", "env_info", "make_env", "PuckProperties", "StrikerOneShot", "TrialOutcome", "joint_limits"]
