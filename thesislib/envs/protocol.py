"""What an environment must offer to be searched by MAP-Elites and PoMS.

:func:`thesislib.evaluation.evaluate` runs one episode per policy and needs, from
the environment *class*, its sizes and behaviour grid, and from an instance the
stepping interface of gymnasium plus three methods that describe the episode.
:class:`QDEnvironment` writes that down; any class with these members can be
registered under a name (:func:`thesislib.envs.registry.register_env`), in your
own module, and then works in process, on a process pool and on a Dask cluster
(workers import the class from its module).

Pictures (:mod:`thesislib.evaluation.pictures`) ask an instance for
``render_rgb(width, height)`` (an image it draws itself), or draw its Box2D
``world`` inside ``view_limits()`` with ``highlighted_bodies()`` in orange
(:class:`Drawable`, :class:`Box2DScene`); an environment with neither can be
searched but not drawn.

Optionally, a class with an :meth:`EpisodeRunner.episode` method runs a whole
episode in one call (the lean engine, :mod:`thesislib.envs.lean_bipeds`); it
is registered as the environment's ``lean`` class and must give the same
episodes as the stepped one.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .descriptors import GridDescriptor

__all__ = ["QDEnvironment", "EpisodeRunner", "Drawable", "Box2DScene", "CLASS_ATTRIBUTES", "REQUIRED_METHODS",
           "missing_members"]

#: class attributes :func:`~thesislib.envs.registry.register_env` reads, with their types
CLASS_ATTRIBUTES = {"obs_dim": int, "act_dim": int, "max_steps": int, "act_steps": int, "descriptor": GridDescriptor}
#: methods the evaluation engine calls on an instance
REQUIRED_METHODS = ("reset", "step", "joint_speeds", "trace", "behaviour")


@runtime_checkable
class QDEnvironment(Protocol):
    """A gymnasium-style environment with a behaviour descriptor and an energy fitness.

    Class attributes:
        obs_dim, act_dim: sizes of the observation and of the action the MLP policy outputs.
        max_steps: the longest episode, in steps.
        act_steps: steps during which the policy acts; afterwards the action is zero (``max_steps``
            if the policy acts throughout).
        descriptor: the behaviour grid (:class:`~thesislib.envs.descriptors.GridDescriptor`).
        dt: seconds per step (the energy fitness divides by it); may also be given at registration.
    """

    obs_dim: int
    act_dim: int
    max_steps: int
    act_steps: int
    descriptor: GridDescriptor

    def reset(self, *, seed=None, options=None) -> tuple[np.ndarray, dict]:
        """Start an episode, always from the same state; returns ``(obs (obs_dim,), info)``."""

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Apply ``action`` ``(act_dim,)``; returns gymnasium's ``(obs, reward, terminated, truncated, info)``."""

    def joint_speeds(self) -> np.ndarray:
        """``(n,)`` generalised velocities now; the fitness is ``-sum |change per step| / dt``."""

    def trace(self) -> tuple[float, float]:
        """The point drawn in trajectory plots."""

    def behaviour(self) -> np.ndarray:
        """``(k,)`` the episode's behaviour values, ``k = len(descriptor.bins)``, at its end."""


@runtime_checkable
class EpisodeRunner(Protocol):
    """A lean engine: one call per episode, the same results as stepping the environment."""

    descriptor: GridDescriptor

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """Run the MLP ``layers`` of ``spec``: ``(behaviour (k,), sum |joint-speed change|, length, trace)``."""


@runtime_checkable
class Drawable(Protocol):
    """An environment that draws itself."""

    def render_rgb(self, width: int, height: int) -> np.ndarray:
        """The current state as an ``(height, width, 3)`` uint8 image."""


@runtime_checkable
class Box2DScene(Protocol):
    """A Box2D environment that pictures draw from its bodies' fixtures."""

    world: object  # the Box2D b2World

    def view_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((x0, x1), (y0, y1))``: the part of the world a picture shows (optional: the bodies' bounding box)."""

    def highlighted_bodies(self) -> tuple:
        """Bodies drawn in orange, e.g. a ball (optional)."""


def missing_members(cls) -> list[str]:
    """What ``cls`` lacks of :class:`QDEnvironment` (wrong types count as missing): ``[]`` if nothing."""
    out = []
    for name, kind in CLASS_ATTRIBUTES.items():
        value = getattr(cls, name, None)
        if not isinstance(value, kind) or (kind is int and value < 1):
            out.append(f"{name} ({'a positive integer' if kind is int else kind.__name__})")
    out += [f"{name}()" for name in REQUIRED_METHODS if not callable(getattr(cls, name, None))]
    return out
