"""thesislib: the library behind the executable companion book.

The package is organised one concept per module:

* :mod:`thesislib.scale`     smoke / book / full presets (``THESISLIB_SCALE``)
* :mod:`thesislib.seeding`   one random generator per object, derived from a run seed
* :mod:`thesislib.gp`        kernels and the exact Gaussian-process posterior (thesis ch. 2)
* :mod:`thesislib.plotting`  the one visual style of every figure in the book
* :mod:`thesislib.claims`    the closing "thesis claim vs. measured" table of each chapter
* :mod:`thesislib.envs`      MuJoCo, Box2D and PyBullet environments
* :mod:`thesislib.informed`  Informed Search (thesis ch. 3)
* :mod:`thesislib.policies`  MLP policies <-> flat parameter vectors
* :mod:`thesislib.evaluation`  policies' episodes, one at a time or in batches on any executor
  (:func:`~thesislib.evaluation.evaluate`; the episode and its failure rules, the result types, the
  executors and the worker recovery, the rollout pictures), above :mod:`thesislib.envs`, below
  :mod:`thesislib.qd` and :mod:`thesislib.informed`
* :mod:`thesislib.files`, :mod:`thesislib.interrupts`  the one atomic writer, the one signal mechanism
* :mod:`thesislib.qd`        archive, add conditions, emitters, MAP-Elites, PoMS (thesis ch. 4-5)
* :mod:`thesislib.manifold`  autoencoders, PCA, decoder Jacobian (thesis ch. 4)
* :mod:`thesislib.cli`       ``python -m thesislib`` for long runs with checkpoints
* :mod:`thesislib.dispatch`  the numeric libraries' CPU dispatch, pinned so every machine computes the same bits

Importing :mod:`thesislib` sets those pins (:func:`thesislib.dispatch.apply`) before numpy or torch
load: import it first.

Importing :mod:`thesislib` itself is cheap and needs only the standard library, so
``python -m thesislib.scale`` can validate the scale before any heavy dependency
is installed. Submodules are loaded on first attribute access.
"""

from __future__ import annotations

import importlib

from . import dispatch

dispatch.apply()  # before numpy and torch load their kernels (see thesislib.dispatch)

__version__ = "0.1.0"

_SUBMODULES = ("scale", "seeding", "gp", "plotting", "claims", "paths", "envs", "informed", "policies", "evaluation",
               "files", "interrupts", "qd", "manifold", "cli", "dispatch")

__all__ = ["__version__", *_SUBMODULES]


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'thesislib' has no attribute {name!r}")
