"""The compiled engine of the Box2D tasks (``engine="compiled"``): the lean engine's episode loop in C++,
on its own Box2D.

A compiled class is its lean class with :meth:`episode` replaced by one call of
the extension :mod:`thesislib.envs._box2d_episodes`, which holds its own copy of
Box2D 2.3.8, compiled from the sources the pinned ``box2d`` wheel was built from
(:mod:`thesislib.envs.build_compiled`). It builds each episode's world itself,
with the Box2D calls the lean engine makes through pybox2d (the same bodies,
fixtures, joints and forces, with the same arguments, in the same order, and
the two start steps of the bipeds): ``LeanBiped.handles`` hands it gymnasium's
constants and fixture definitions, whose shapes it copies into its own Box2D
once per task and process (:class:`~thesislib.envs._box2d_episodes.BipedParts`,
with the terrain-only world the lidar reads); the 2D-Striker's arena it builds
from :mod:`thesislib.envs.striker2d_task`'s constants. The extension then runs
the episode: the motor settings, ``b2World::Step``, the lidar (``RayCast`` with
a C++ callback), the contact flags (a C++ contact listener, replacing the
Python one that Box2D called from inside every ``Step``), the observation, the
end of the episode, the behaviour and the energy fitness, all written with the
double-precision operations, and their order, of the Python loops
(:mod:`thesislib.envs.lean_bipeds`, :mod:`thesislib.envs.striker2d`).

**Why this design (measured, issue 22).** A lean Kicker step spent about half of
its time in ``World.Step`` and most of the rest in Python around it (SWIG
getters and setters, building the observation, the lidar callbacks, and the
Python contact listener that ``Step`` itself calls per contact). Moving the
loop to C++ left ``Step`` almost all of a compiled episode (compiled/lean about
1.6x on the bipeds); with Box2D compiled here at ``-O3``, with the same IEEE
operations in the same order (the flags, and why they keep the bits, are in
:mod:`thesislib.envs.build_compiled`), compiled/lean is about 1.9x on the bipeds
and 4.6-4.8x on the 2D-Striker (``benchmarks/rollout_throughput.py``). The build installs the extension only
after :func:`thesislib.envs.engine_check.self_check` found its episodes identical to the lean engine's.

**The policy MLP runs numpy's own kernels.** ``obs @ W`` goes through OpenBLAS,
whose dgemv kernels sum in a CPU-specific order (pinned by
:mod:`thesislib.dispatch`), and ``np.tanh`` is numpy's own SIMD loop, which
differs from libm's tanh in the last bits: a C++ MLP of its own would not give
the same actions. :class:`~thesislib.envs._box2d_episodes.Mlp` therefore calls
the ``cblas_dgemv`` of numpy's bundled OpenBLAS with the arguments numpy's
matmul passes for a vector times a C-contiguous matrix, adds the biases in
order, and calls ``np.tanh`` itself (on arrays allocated once): the same code,
without the Python around it (about 2x faster per forward pass, measured by
``benchmarks/rollout_throughput.py``). Where numpy's OpenBLAS cannot be found
(another numpy build), the loop calls the lean engine's Python callable instead
(:func:`~thesislib.envs.lean_bipeds.forward`), which is slower but the same.

Where the extension is not built (no compiler, say), ``engine="compiled"`` runs the lean
engine, and :func:`report_fallback` says so in one line.
"""

from __future__ import annotations

import ctypes
import glob
import os
import sys

import numpy as np

from ..files import one_line
from .biped_tasks import BallFlight
from .descriptors import wall_code
from .episode import NonFiniteAction
from .lean_bipeds import LeanKicker, LeanWalker, forward
from .striker2d import LeanStriker2D
from .striker2d_task import ACTION_SCALES, DT, PUCK_START, STRIKER_START, WIDTH

try:
    from . import _box2d_episodes as _ext
    UNAVAILABLE: str | None = None
except ImportError as err:  # not built here (see thesislib.envs.build_compiled)
    _ext = None
    UNAVAILABLE = one_line(err)

__all__ = ["CompiledWalker", "CompiledKicker", "CompiledStriker2D", "available", "report_fallback", "policy",
           "UNAVAILABLE"]

_REPORTED: list[bool] = []


def _numpy_gemv() -> int | None:
    """The address of ``cblas_dgemv`` in the OpenBLAS numpy itself runs (None if it is not numpy's bundled one)."""
    libs = sorted(glob.glob(os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs",
                                         "libscipy_openblas64_*.so")))
    try:
        return ctypes.cast(ctypes.CDLL(libs[0]).scipy_cblas_dgemv64_, ctypes.c_void_p).value if libs else None
    except (OSError, AttributeError):
        return None


_GEMV = _numpy_gemv() if _ext is not None else None


def policy(spec, layers):
    """The policy the compiled loop calls: the compiled :class:`Mlp` over numpy's kernels, or the lean
    engine's numpy callable where that is not possible (see the module docstring)."""
    if _GEMV is not None:
        try:
            return _ext.Mlp(list(layers), _GEMV, np.tanh)
        except ValueError:  # layers not laid out as numpy's matmul passes them to BLAS
            pass
    return forward(spec, layers)


def available() -> bool:
    """Whether the extension is built and loads."""
    return _ext is not None


def report_fallback() -> None:
    """One line (once per process) saying that ``engine="compiled"`` runs the lean engine, and why."""
    if _ext is None and not _REPORTED:
        _REPORTED.append(True)
        print(f"thesislib: the compiled Box2D engine is not built ({UNAVAILABLE}); running the lean engine "
              "(build it with `python -m thesislib.envs.build_compiled`)", file=sys.stderr)


def _finish(result, keep_trace: bool):
    ok, values, accel, length, trace = result
    if not ok:
        raise NonFiniteAction
    return values, accel, length, trace if keep_trace else None


class _Compiled:
    """What every compiled runner offers besides its episode."""

    @staticmethod
    def check_built() -> bool:
        """Whether the extension runs here; if not, :func:`report_fallback` says so (once per process)."""
        report_fallback()
        return available()


_PARTS: dict[type, object] = {}


def _biped_parts(env, handles: dict) -> object:
    """The extension's copy of a biped task's fixtures and lidar world, built once per gymnasium class (its
    terrain, :func:`~thesislib.envs.lean_bipeds._recipe`) and process."""
    parts = _PARTS.get(env.reference)
    if parts is None:
        parts = _PARTS[env.reference] = _ext.BipedParts(handles["terrain"], handles["hull_fd"], handles["leg_fd"],
                                                        handles["lower_fd"])
    return parts


#: the 2D-Striker's arena, as striker2d_task.Arena builds it
_ARENA = {"width": WIDTH, "puck_start": tuple(map(float, PUCK_START)),
          "striker_start": tuple(map(float, STRIKER_START))}


class CompiledWalker(_Compiled, LeanWalker):
    """Bipedal-Walker on the compiled engine (the lean engine's world, its loop in C++)."""

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """One episode: ``(behaviour (4,), sum |dq|, length, trace points)``, bit for bit the lean engine's."""
        if _ext is None:
            return super().episode(spec, layers, keep_trace, trace_every)
        h = self.handles()
        values, accel, length, trace = _finish(_ext.walker_episode(
            h, _biped_parts(self, h), policy(spec, layers), self.max_steps, keep_trace, trace_every,
            h["terrain_end_x"]), keep_trace)
        return np.array(values), accel, length, trace


class CompiledKicker(_Compiled, LeanKicker):
    """Bipedal-Kicker on the compiled engine (the lean engine's world, its loop in C++)."""

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """One episode: ``(behaviour (2,), sum |dq|, length, trace points)``, bit for bit the lean engine's."""
        if _ext is None:
            return super().episode(spec, layers, keep_trace, trace_every)
        x0, y0 = self.ball_start
        h = self.handles()
        values, accel, length, trace = _finish(_ext.kicker_episode(
            h, _biped_parts(self, h), policy(spec, layers), self.max_steps, self.act_steps, keep_trace, trace_every,
            float(x0), float(y0), float(BallFlight.kick_speed)), keep_trace)
        return np.array(values), accel, length, trace


class CompiledStriker2D(_Compiled, LeanStriker2D):
    """2D-Striker on the compiled engine (the lean engine's arena, its loop in C++)."""

    def episode(self, spec, layers, keep_trace: bool = True, trace_every: int = 5):
        """One episode: ``(behaviour (3,), sum |dq|, length, trace points)``, bit for bit the lean engine's."""
        if _ext is None:
            return super().episode(spec, layers, keep_trace, trace_every)
        su, sv, sw = ACTION_SCALES
        handles = {**_ARENA, "dt": DT, "su": su, "sv": sv, "sw": sw, "x0": PUCK_START[0], "y0": PUCK_START[1]}
        ok, hits, accel, length, trace, end = _ext.striker2d_episode(
            handles, policy(spec, layers), self.max_steps, self.act_steps, keep_trace, trace_every)
        if not ok:
            raise NonFiniteAction
        px, py = end
        return np.array([wall_code(hits), py, px]), accel, length, trace if keep_trace else None  # Arena.behaviour

