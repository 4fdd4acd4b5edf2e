"""The environments of chapters 4-5 by name, with their policy shapes.

``make_env(name)`` builds one; ``ENVIRONMENTS`` lists them. Each is also a
gymnasium id (``thesislib/<Name>-v0``) once :mod:`thesislib.envs.gym_envs`
is imported.

Two engines run the same episodes. ``engine="gymnasium"`` (the default of
:func:`make_env`) is a gymnasium environment with ``reset`` / ``step``, for
stepping by hand, pictures and as the reference. ``engine="lean"`` (the default
of :func:`thesislib.evaluate.evaluate`) runs a whole episode in one call with
the same Box2D calls and much less Python (:mod:`thesislib.envs.lean_bipeds`,
:class:`thesislib.envs.striker2d.LeanStriker2D`); its episodes are bit-identical
to the reference's. The Panda-Striker has one engine (its time is PyBullet's).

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

__all__ = ["EnvInfo", "ENVIRONMENTS", "ENGINES", "env_info", "env_class", "make_env"]

ENGINES = ("lean", "gymnasium")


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
    #: ``module:Class`` of the lean engine's episode runner (``None``: the gymnasium class runs both engines)
    lean: str | None = None

    @property
    def policy(self) -> MLPSpec:
        return MLPSpec(self.obs_dim, self.act_dim)


ENVIRONMENTS: dict[str, EnvInfo] = {
    "walker": EnvInfo("walker", "thesislib/BipedalWalker-v0", "bipeds:WalkerEnv", {}, 1 / 50, 26, 4,
                      "lean_bipeds:LeanWalker"),
    "walker-mixed": EnvInfo("walker-mixed", "thesislib/BipedalWalkerMixed-v0", "bipeds:WalkerEnv",
                            {"obs_scale": 100.0}, 1 / 50, 26, 4, "lean_bipeds:LeanWalker"),
    "walker-normal": EnvInfo("walker-normal", "thesislib/BipedalWalkerNormal-v0", "bipeds:WalkerEnv",
                             {"normalise": True}, 1 / 50, 26, 4, "lean_bipeds:LeanWalker"),
    "kicker": EnvInfo("kicker", "thesislib/BipedalKicker-v0", "bipeds:KickerEnv", {}, 1 / 50, 30, 4,
                      "lean_bipeds:LeanKicker"),
    "kicker-mixed": EnvInfo("kicker-mixed", "thesislib/BipedalKickerMixed-v0", "bipeds:KickerEnv",
                            {"obs_scale": 100.0}, 1 / 50, 30, 4, "lean_bipeds:LeanKicker"),
    "kicker-normal": EnvInfo("kicker-normal", "thesislib/BipedalKickerNormal-v0", "bipeds:KickerEnv",
                             {"normalise": True}, 1 / 50, 30, 4, "lean_bipeds:LeanKicker"),
    "striker2d": EnvInfo("striker2d", "thesislib/Striker2D-v0", "striker2d:Striker2DEnv", {}, 1 / 25, 14, 3,
                         "striker2d:LeanStriker2D"),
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


def _check_engine(engine: str) -> str:
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(map(repr, ENGINES))}; got {engine!r}")
    return engine


def env_class(name: str, engine: str = "gymnasium"):
    """The environment class of ``name`` (its ``descriptor``, ``obs_dim``... without building one)."""
    import importlib

    info = env_info(name)
    factory = info.lean if _check_engine(engine) == "lean" and info.lean else info.factory
    module, cls = factory.split(":")
    return getattr(importlib.import_module(f"thesislib.envs.{module}"), cls)


def make_env(name: str, engine: str = "gymnasium"):
    """A fresh environment for ``name`` (short name or gymnasium id) on ``engine`` (see the module docstring)."""
    return env_class(name, engine)(**env_info(name).kwargs)
