"""The environments of chapters 4-5 by name, with their policy shapes.

``make_env(name)`` builds one; ``ENVIRONMENTS`` lists them. Each is also a
gymnasium id (``thesislib/<Name>-v0``) once :mod:`thesislib.envs.gym_envs`
is imported.

Three engines run the same episodes, bit for bit. ``engine="gymnasium"`` (the
default of :func:`make_env`) is a gymnasium environment with ``reset`` /
``step``, for stepping by hand, pictures and as the reference. ``engine="lean"``
runs a whole episode in one call with the same Box2D calls and much less Python
(:mod:`thesislib.envs.lean_bipeds`, :class:`thesislib.envs.striker2d.LeanStriker2D`).
``engine="compiled"`` (the default of :func:`thesislib.evaluation.evaluate`) runs
the lean engine's loop in C++ on the extension's own copy of Box2D 2.3.8
(:mod:`thesislib.envs.compiled_box2d`); where that extension is not built, it
runs the lean engine. Both engines of a task inherit one declaration of it
(:mod:`thesislib.envs.biped_tasks`, :mod:`thesislib.envs.striker2d_task`). The
Panda-Striker has one engine (its time is PyBullet's).

An entry names classes and options only: the sizes and the time step are the
classes' own (:class:`EnvInfo` reads them on first use). The table below is
for the reader (``tests/envs/test_task_declarations.py`` checks it against the
classes).

=================  =====================================  =====  =====  ==========
name               what                                   obs    act    cells
=================  =====================================  =====  =====  ==========
walker             Bipedal-Walker                         26     4      50,000
walker-mixed       ... with positions x 100 (§5.4.1)      26     4      50,000
walker-normal      ... with positions normalised to [0,1] 26     4      50,000
kicker             Bipedal-Kicker, external elements      30     4      10,000
                   normalised to [0, 1] (§5.4.1's normal)
kicker-mixed       the original Kicker, raw positions     30     4      10,000
                   (§5.4.1's mixed-scale; chapter 4's)
striker2d          2D-Striker (Box2D)                     14     3      15,300
panda              Panda-Striker (PyBullet)               24     7      15,300
=================  =====================================  =====  =====  ==========
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from ..policies import MLPSpec
from .protocol import missing_members

__all__ = ["EnvInfo", "ENVIRONMENTS", "ENGINES", "env_info", "env_class", "make_env", "register_env",
           "unregister_env", "instantiate", "class_of"]

#: the engines, fastest first: ``compiled`` (the episode loop in C++, Box2D tasks), ``lean`` (one Python call
#: per episode), ``gymnasium`` (reset / step, the reference); all give bit-identical episodes
ENGINES = ("compiled", "lean", "gymnasium")


@dataclass(frozen=True)
class EnvInfo:
    """What the evaluation engine needs to know about an environment: its classes and how to build one.

    ``obs_dim``, ``act_dim`` and ``dt`` are the environment class's own (``factory``), read from it on
    first use and then kept: building an :class:`EnvInfo` imports nothing, and the registry repeats no size.
    """

    name: str
    gym_id: str  # "" for an environment registered with register_env (no gymnasium id)
    factory: str  # "package.module:Class"
    kwargs: dict = field(default_factory=dict)
    #: ``module:Class`` of the lean engine's episode runner (``None``: the gymnasium class runs both engines)
    lean: str | None = None
    #: seconds per step given at registration, for a class without a ``dt`` (``None``: the class's ``dt``)
    dt_given: float | None = None
    #: ``module:Class`` of the compiled engine's episode runner (``None``: the lean one runs ``engine="compiled"``)
    compiled: str | None = None

    # cached_property writes the instance's __dict__ directly, which a frozen dataclass allows
    @cached_property
    def obs_dim(self) -> int:
        """Size of the observation (the class's ``obs_dim``)."""
        return int(class_of(self).obs_dim)

    @cached_property
    def act_dim(self) -> int:
        """Size of the action the MLP policy outputs (the class's ``act_dim``)."""
        return int(class_of(self).act_dim)

    @cached_property
    def dt(self) -> float:
        """Seconds per step, for the energy fitness (the class's ``dt``, unless given at registration)."""
        return float(class_of(self).dt if self.dt_given is None else self.dt_given)

    @property
    def policy(self) -> MLPSpec:
        return MLPSpec(self.obs_dim, self.act_dim)


ENVIRONMENTS: dict[str, EnvInfo] = {
    "walker": EnvInfo("walker", "thesislib/BipedalWalker-v0", "thesislib.envs.bipeds:WalkerEnv", {},
                      "thesislib.envs.lean_bipeds:LeanWalker",
                      compiled="thesislib.envs.compiled_box2d:CompiledWalker"),
    "walker-mixed": EnvInfo("walker-mixed", "thesislib/BipedalWalkerMixed-v0", "thesislib.envs.bipeds:WalkerEnv",
                            {"obs_scale": 100.0}, "thesislib.envs.lean_bipeds:LeanWalker",
                      compiled="thesislib.envs.compiled_box2d:CompiledWalker"),
    "walker-normal": EnvInfo("walker-normal", "thesislib/BipedalWalkerNormal-v0", "thesislib.envs.bipeds:WalkerEnv",
                             {"normalise": True}, "thesislib.envs.lean_bipeds:LeanWalker",
                      compiled="thesislib.envs.compiled_box2d:CompiledWalker"),
    # §5.4.1: the original Kicker, with raw absolute positions, *is* the mixed-scale version; the
    # "normal" Kicker normalises those external elements to [0, 1]. Chapter 4 runs the original.
    "kicker": EnvInfo("kicker", "thesislib/BipedalKicker-v0", "thesislib.envs.bipeds:KickerEnv", {"normalise": True},
                      "thesislib.envs.lean_bipeds:LeanKicker",
                      compiled="thesislib.envs.compiled_box2d:CompiledKicker"),
    "kicker-mixed": EnvInfo("kicker-mixed", "thesislib/BipedalKickerMixed-v0", "thesislib.envs.bipeds:KickerEnv",
                            {}, "thesislib.envs.lean_bipeds:LeanKicker",
                      compiled="thesislib.envs.compiled_box2d:CompiledKicker"),
    "striker2d": EnvInfo("striker2d", "thesislib/Striker2D-v0", "thesislib.envs.striker2d:Striker2DEnv", {},
                         "thesislib.envs.striker2d:LeanStriker2D",
                         compiled="thesislib.envs.compiled_box2d:CompiledStriker2D"),
    # PyBullet's time step (0.0165 s) is set inside PandaStrikerEnv, which declares no ``dt``
    "panda": EnvInfo("panda", "thesislib/PandaStriker-v0", "thesislib.envs.panda_striker:PandaStrikerEnv", {}),
}


def env_info(name: str) -> EnvInfo:
    """The :class:`EnvInfo` of ``name``; an unknown name is an error listing the valid ones."""
    if name in ENVIRONMENTS:
        return ENVIRONMENTS[name]
    by_id = {e.gym_id: e for e in ENVIRONMENTS.values() if e.gym_id}
    if name in by_id:
        return by_id[name]
    raise ValueError(f"unknown environment {name!r}; valid names: {', '.join(ENVIRONMENTS)} "
                     f"(or their gymnasium ids: {', '.join(by_id)}; your own: register_env)")


def _check_engine(engine: str) -> str:
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(map(repr, ENGINES))}; got {engine!r}")
    return engine


def _import(factory: str, field: str = "factory"):
    """The class named by ``"package.module:Class"``, or a ValueError naming ``field``."""
    import importlib

    module, sep, cls = str(factory).partition(":")
    if not sep or not module or not cls.isidentifier():
        raise ValueError(f"{field} must be 'package.module:Class'; got {factory!r}")
    try:
        mod = importlib.import_module(module)
    except ImportError as err:
        raise ValueError(f"{field} {factory!r}: cannot import {module!r} ({type(err).__name__}: {err})") from None
    try:
        return getattr(mod, cls)
    except AttributeError:
        raise ValueError(f"{field} {factory!r}: module {module!r} has no {cls!r}") from None


def env_class(name: str, engine: str = "gymnasium"):
    """The environment class of ``name`` (its ``descriptor``, ``obs_dim``... without building one)."""
    return class_of(env_info(name), engine)


def class_of(info: EnvInfo, engine: str = "gymnasium"):
    """The class that ``info`` names for ``engine``: each engine falls back to the next slower one the
    environment has (``compiled`` -> ``lean`` -> the gymnasium class)."""
    _check_engine(engine)
    if engine == "compiled" and info.compiled:
        return _import(info.compiled)
    if engine in ("compiled", "lean") and info.lean:
        return _import(info.lean)
    return _import(info.factory)


def instantiate(info: EnvInfo, engine: str = "gymnasium"):
    """A fresh environment from its :class:`EnvInfo` alone (what a pool or Dask worker does: no registry)."""
    return class_of(info, engine)(**info.kwargs)


def make_env(name: str, engine: str = "gymnasium"):
    """A fresh environment for ``name`` (short name or gymnasium id) on ``engine`` (see the module docstring)."""
    return instantiate(env_info(name), engine)


def register_env(name: str, factory: str, *, lean: str | None = None, dt: float | None = None,
                 replace: bool = False, **kwargs) -> EnvInfo:
    """Make your own environment a name that evaluation, MAP-Elites and PoMS accept.

    Args:
        name: the new name (letters, digits, ``-``, ``_``, ``.``).
        factory: ``"package.module:Class"`` of a class with the members of
            :class:`~thesislib.envs.protocol.QDEnvironment`; sizes and descriptor are read from it.
        lean: optionally ``"package.module:Class"`` of a one-call episode runner for the same task
            (:class:`~thesislib.envs.protocol.EpisodeRunner`), used by ``engine="lean"``.
        dt: seconds per step, for the energy fitness (default: the class's ``dt``).
        replace: allow replacing an environment registered before under ``name``.
        **kwargs: passed to the class on construction (must be picklable to reach workers).

    Raises:
        ValueError: a bad name, a name taken, a factory that cannot be imported, a class that lacks
            members of the protocol, or no valid ``dt``.
    """
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_." for c in name):
        raise ValueError(f"name must be a non-empty string of letters, digits, '-', '_' or '.'; got {name!r}")
    if name in ENVIRONMENTS and not replace:
        raise ValueError(f"environment {name!r} is already registered ({ENVIRONMENTS[name].factory}); "
                         f"pass replace=True to replace it")
    cls = _import(factory)
    missing = missing_members(cls)
    if missing:
        raise ValueError(f"factory {factory!r}: {cls.__name__} lacks {', '.join(missing)} of "
                         f"thesislib.envs.protocol.QDEnvironment")
    if lean is not None and not callable(getattr(_import(lean, "lean"), "episode", None)):
        raise ValueError(f"lean {lean!r}: the class has no episode() method (thesislib.envs.protocol.EpisodeRunner)")
    step = getattr(cls, "dt", None) if dt is None else dt
    if not isinstance(step, (int, float)) or isinstance(step, bool) or not step > 0:
        raise ValueError(f"dt (seconds per step) must be a positive number, as an argument or a class attribute "
                         f"of {cls.__name__}; got {step!r}")
    info = EnvInfo(name, "", str(factory), dict(kwargs), lean, None if dt is None else float(dt))
    ENVIRONMENTS[name] = info
    return info


def unregister_env(name: str) -> None:
    """Forget an environment registered with :func:`register_env` (the built-in ones stay)."""
    if name in _BUILTIN:
        raise ValueError(f"{name!r} is one of thesislib's own environments; it cannot be unregistered")
    ENVIRONMENTS.pop(name, None)


_BUILTIN = frozenset(ENVIRONMENTS)
