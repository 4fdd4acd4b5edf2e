"""The environments of chapters 4-5 by name, with their policy shapes.

``make_env(name)`` builds one; ``ENVIRONMENTS`` lists them. Each is also a
gymnasium id (``thesislib/<Name>-v0``) once :mod:`thesislib.envs.gym_envs`
is imported.

=================  =====================================  =====  =====  ==========
name               what                                   obs    act    cells
=================  =====================================  =====  =====  ==========
walker             Bipedal-Walker                         26     4      50,000
walker-mixed       ... with positions x 100 (§5.4.1)      26     4      50,000
walker-normal      ... with positions normalised to [0,1] 26     4      50,000
kicker             Bipedal-Kicker                         30     4      10,000
kicker-mixed       ... with positions x 100               30     4      10,000
kicker-normal      ... with positions normalised          30     4      10,000
striker2d          2D-Striker (Box2D)                     14     3      15,300
panda              Panda-Striker (PyBullet)               24     7      15,300
=================  =====================================  =====  =====  ==========
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..policies import MLPSpec

__all__ = ["EnvInfo", "ENVIRONMENTS", "env_info", "env_class", "make_env"]


@dataclass(frozen=True)
class EnvInfo:
    """What the evaluation engine needs to know about an environment."""

    name: str
    gym_id: str
    factory: str
    kwargs: dict = field(default_factory=dict)
    dt: float = 0.02
    obs_dim: int = 0
    act_dim: int = 0

    @property
    def policy(self) -> MLPSpec:
        return MLPSpec(self.obs_dim, self.act_dim)


ENVIRONMENTS: dict[str, EnvInfo] = {
    "walker": EnvInfo("walker", "thesislib/BipedalWalker-v0", "bipeds:WalkerEnv", {}, 1 / 50, 26, 4),
    "walker-mixed": EnvInfo("walker-mixed", "thesislib/BipedalWalkerMixed-v0", "bipeds:WalkerEnv",
                            {"obs_scale": 100.0}, 1 / 50, 26, 4),
    "walker-normal": EnvInfo("walker-normal", "thesislib/BipedalWalkerNormal-v0", "bipeds:WalkerEnv",
                             {"normalise": True}, 1 / 50, 26, 4),
    "kicker": EnvInfo("kicker", "thesislib/BipedalKicker-v0", "bipeds:KickerEnv", {}, 1 / 50, 30, 4),
    "kicker-mixed": EnvInfo("kicker-mixed", "thesislib/BipedalKickerMixed-v0", "bipeds:KickerEnv",
                            {"obs_scale": 100.0}, 1 / 50, 30, 4),
    "kicker-normal": EnvInfo("kicker-normal", "thesislib/BipedalKickerNormal-v0", "bipeds:KickerEnv",
                             {"normalise": True}, 1 / 50, 30, 4),
    "striker2d": EnvInfo("striker2d", "thesislib/Striker2D-v0", "striker2d:Striker2DEnv", {}, 1 / 25, 14, 3),
    "panda": EnvInfo("panda", "thesislib/PandaStriker-v0", "panda_striker:PandaStrikerEnv", {}, 0.0165, 24, 7),
}


def env_info(name: str) -> EnvInfo:
    """The :class:`EnvInfo` of ``name``; an unknown name is an error listing the valid ones."""
    if name in ENVIRONMENTS:
        return ENVIRONMENTS[name]
    by_id = {e.gym_id: e for e in ENVIRONMENTS.values()}
    if name in by_id:
        return by_id[name]
    raise ValueError(f"unknown environment {name!r}; valid names: {', '.join(ENVIRONMENTS)} "
                     f"(or their gymnasium ids: {', '.join(by_id)})")


def env_class(name: str):
    """The environment class of ``name`` (its ``descriptor``, ``obs_dim``... without building one)."""
    import importlib

    module, cls = env_info(name).factory.split(":")
    return getattr(importlib.import_module(f"thesislib.envs.{module}"), cls)


def make_env(name: str):
    """A fresh environment instance for ``name`` (short name or gymnasium id)."""
    return env_class(name)(**env_info(name).kwargs)
