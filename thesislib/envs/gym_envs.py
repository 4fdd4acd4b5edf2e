"""Gymnasium wrappers: the one-shot striker as a one-step (bandit) environment.

Each episode is one trial: ``reset()`` returns the fixed start observation,
``step(action)`` executes the whole movement with ``action`` as the joint
displacement vector and ends the episode. ``info`` carries the
:class:`~thesislib.envs.striker_oneshot.TrialOutcome`; the reward is 1 for a
successful trial and 0 otherwise (Informed Search itself uses no reward).

    import gymnasium as gym, thesislib.envs.gym_envs
    env = gym.make("thesislib/StrikerOneShot2Link-v0")

Importing this module also registers the chapter 4-5 environments under their
ids (``thesislib/BipedalWalker-v0``, ``thesislib/BipedalKicker-v0``,
``thesislib/Striker2D-v0``, ``thesislib/PandaStriker-v0`` and the mixed-scale
and normalised variants; see :mod:`thesislib.envs.registry`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .registry import ENVIRONMENTS, make_env
from .striker_oneshot import StrikerOneShot, joint_limits

__all__ = ["StrikerOneShotEnv", "ENV_IDS"]

ENV_IDS = {"thesislib/StrikerOneShot2Link-v0": 2, "thesislib/StrikerOneShot5Link-v0": 5}


class StrikerOneShotEnv(gym.Env):
    """One trial per episode. Observation: start joint angles and puck position ``(n_links + 2,)``."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, n_links: int = 2, render_mode: str | None = None, **striker_kwargs):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}")
        self.striker = StrikerOneShot(n_links, **striker_kwargs)
        lim = joint_limits(n_links)
        self.action_space = spaces.Box(-lim, lim, dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_links + 2,), dtype=np.float64)
        self.render_mode = render_mode
        self._last = None

    def _obs(self) -> np.ndarray:
        return np.concatenate([self.striker.start_pose, [0.0, 0.0]])

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._last = None
        return self._obs(), {}

    def step(self, action):
        out = self.striker.run_trial(np.asarray(action, dtype=np.float64))
        self._last = out
        return self._obs(), float(out.success), True, False, {"outcome": out}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .mujoco_pictures import render_striker  # matplotlib: loaded when a frame is drawn, not to register ids

        return render_striker(self.striker)


for _env_id, _n in ENV_IDS.items():
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point=StrikerOneShotEnv, kwargs={"n_links": _n})


def _factory(name: str):
    def make(**kwargs):
        return make_env(name)

    return make


def _register_part2() -> None:
    for info in ENVIRONMENTS.values():
        if info.gym_id and info.gym_id not in gym.registry:
            gym.register(id=info.gym_id, entry_point=_factory(info.name), max_episode_steps=None)


_register_part2()
