"""Simulated environments of the thesis.

* :mod:`.striker_oneshot`  the MuJoCo one-shot striker, 2 and 5 links (chapter 3)
* :mod:`.biped_tasks`      Bipedal-Walker and Bipedal-Kicker as tasks: constants and rules, declared once
* :mod:`.bipeds`           ... their gymnasium engine (on gymnasium's Box2D walker, chapters 4-5)
* :mod:`.lean_bipeds`      ... their lean engine (whole episodes in one call, bit-identical)
* :mod:`.compiled_box2d`   the compiled engine of the Box2D tasks (the lean loop in C++, :file:`_box2d_episodes.cpp`,
  built by :mod:`.build_compiled`; bit-identical, the default of evaluation)
* :mod:`.striker2d_task`   the 2D-Striker (Box2D) as a task; :mod:`.striker2d` its two engines
* :mod:`.panda_striker`    the Panda-Striker (PyBullet)
* :mod:`.episode`          the reference engine's stepped episode, :class:`~.episode.NonFiniteAction`
* :mod:`.registry`         names, gymnasium ids and policy shapes of the chapter 4-5 environments
* :mod:`.protocol`         what an environment must offer to be registered
* :mod:`.descriptors`      behaviour-descriptor grids and the 17 wall-bounce codes
* :mod:`.mujoco_pictures`  the MuJoCo striker's top view (matplotlib)
* :mod:`.engine_check`     the compiled Box2D engine's episodes against the lean engine's, bit for bit

The Box2D tasks' and the Panda's pictures run episodes, so they live with the rollout
(:mod:`thesislib.evaluation.pictures`), above this package.

Gymnasium ids are registered on import of :mod:`thesislib.envs.gym_envs`.
The Box2D and PyBullet modules are imported only when used.
"""

from .registry import ENVIRONMENTS, env_info, make_env
from .striker_oneshot import PuckProperties, StrikerOneShot, TrialOutcome, joint_limits

__all__ = ["ENVIRONMENTS", "env_info", "make_env", "PuckProperties", "StrikerOneShot", "TrialOutcome", "joint_limits"]
