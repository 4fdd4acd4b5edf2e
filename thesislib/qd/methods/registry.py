"""The method registry: one place per method name of chapter 5 (thesis §5.4.3, Table 5.1).

A :class:`Method` says which emitter makes a method's offspring, whether it has
a manifold model (and which), which latent scaling it runs, and its defaults.
The run configuration (:class:`~thesislib.qd.methods.config.RunConfig`), building a
run (:func:`~thesislib.qd.methods.build.make_run`), the command line, the chapter-5
plan and the runs reader all read :data:`METHODS`.

==================  ============================================================================
``poms``            PoMS as the thesis ran it: eq. 5.7 (Sigma_z = J^T Sigma_theta J), Table 5.1's Sigma_theta,
                    region mixing with theta + sigma N(0, I)
``poms-pinv``       PoMS with the pseudo-inverse form, its sigma matched to ``poms``'s median step
``poms-pca``        PoMS with PCA as the manifold model (ablation A3)
``poms-no-jacobian`` every child in the latent space, noise scaled by the codes' spread (ablation A2, §5.4.2)
``mape-iso``        MAP-Elites, theta + N(0, 0.1^2 I)
``mape-isolinedd``  MAP-Elites with Iso+LineDD (sigma_iso 0.01, sigma_line 0.2)
``dde``             MAP-Elites with DDE (Gaier et al. 2020) through the same AE as PoMS
``ps-uniform``      random search, U(-1, 1) policies
``ps-glorot``       random search, Glorot-initialised policies
==================  ============================================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..core.emitters import DDEEmitter, Emitter, IsoEmitter, IsoLineEmitter, LatentEmitter, RandomEmitter

__all__ = ["Method", "METHODS", "METHOD_NAMES", "TABLE_5_1", "get_method"]

#: Table 5.1: (latent dimension, Sigma_theta) per environment; hidden units 100 everywhere
TABLE_5_1 = {"walker": (50, 0.1), "walker-mixed": (100, 0.1), "kicker": (100, 0.01), "kicker-mixed": (50, 0.01),
             "striker2d": (50, 0.1), "panda": (50, 0.5)}
_TABLE_DEFAULT = (50, 0.1)  # environments the thesis did not run (a reader's own)


@dataclass(frozen=True)
class Method:
    """One method of chapter 5.

    Attributes:
        name: the registry key (also the CLI's ``--method`` and the runs folder's name).
        summary: one line for listings.
        emitter: ``(config, spec, retraining) -> Emitter``; ``retraining`` is the run's
            :class:`~thesislib.qd.core.retraining.Retraining` hook (``None`` without a model).
        model: the manifold model's name (``ae-fc``, ``pca``) or ``None``.
        scalings: the latent scalings it accepts, its default first (empty: not a latent method).
        mixings: the mixing strategies it accepts, its default first.
        sigma: ``env -> default sigma`` (``None``: the method has no sigma).
        init: the initial population, ``uniform`` or ``glorot``.
    """

    name: str
    summary: str
    emitter: Callable[..., Emitter]
    model: str | None = None
    scalings: tuple[str, ...] = ()
    mixings: tuple[str, ...] = ("region", "none", "fixed", "ucb", "improvement")
    sigma: Callable[[str], float] | None = None
    init: str = "uniform"

    @property
    def uses_model(self) -> bool:
        return self.model is not None

    @property
    def latent(self) -> bool:
        """Whether it mutates in the latent space (and so has a scaling and a mixing)."""
        return bool(self.scalings)


def _table_sigma(env: str) -> float:
    return TABLE_5_1.get(env, _TABLE_DEFAULT)[1]


def _latent(c, spec, model) -> Emitter:
    return LatentEmitter(model, c.sigma, c.scaling, c.mixing, c.param_noise, match_seed=c.seed,
                         threshold="norm" if c.bookkeeping == "authors" else "squared")


_METHODS = [
    Method("poms", "PoMS as the thesis ran it: eq. 5.7, Table 5.1's sigma, region mixing", _latent, "ae-fc",
           ("transpose", "pinv", "pinv-matched"), sigma=_table_sigma),
    Method("poms-pinv", "PoMS, pseudo-inverse form, sigma matched to eq. 5.7's median step", _latent, "ae-fc",
           ("pinv-matched", "pinv"), sigma=_table_sigma),
    Method("poms-pca", "PoMS with PCA instead of the AE (A3)", _latent, "pca", ("transpose", "pinv"),
           sigma=_table_sigma),
    Method("poms-no-jacobian", "every child latent, noise scaled by the codes' spread (A2)", _latent, "ae-fc",
           ("none",), ("none",), _table_sigma),
    Method("mape-iso", "MAP-Elites, theta + N(0, sigma^2 I), sigma 0.1", lambda c, spec, m: IsoEmitter(c.sigma),
           sigma=lambda env: 0.1),
    Method("mape-isolinedd", "MAP-Elites, Iso+LineDD (0.01, 0.2)",
           lambda c, spec, m: IsoLineEmitter(c.sigma, 0.2), sigma=lambda env: 0.01),
    Method("dde", "MAP-Elites, DDE (Gaier et al. 2020) through the AE", lambda c, spec, m: DDEEmitter(m, c.sigma, 0.1),
           "ae-fc", sigma=lambda env: 0.003),
    Method("ps-uniform", "random search, U(-1, 1) policies", lambda c, spec, m: RandomEmitter(spec, "uniform")),
    Method("ps-glorot", "random search, Glorot policies", lambda c, spec, m: RandomEmitter(spec, "glorot"),
           init="glorot"),
]

#: name -> :class:`Method`
METHODS: dict[str, Method] = {m.name: m for m in _METHODS}
METHOD_NAMES = tuple(METHODS)


#: how the book writes each method's name in prose and tables (the thesis' names where it has them)
DISPLAY_NAMES = {"poms": "PoMS", "poms-pinv": "PoMS-pinv", "poms-pca": "PoMS-PCA",
                 "poms-no-jacobian": "PoMS-no-Jacobian", "mape-iso": "MAPE-Iso", "mape-isolinedd": "MAPE-IsoLineDD",
                 "dde": "DDE", "ps-uniform": "random search (uniform)", "ps-glorot": "random search (Glorot)"}


def display_name(name: str) -> str:
    """``name`` (a method of :data:`METHODS`) as prose writes it."""
    return DISPLAY_NAMES.get(name, name)


def get_method(name: str) -> Method:
    """The :class:`Method` called ``name``; an unknown name is an error listing the valid ones."""
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f"method {name!r} does not exist; allowed: {', '.join(METHOD_NAMES)}") from None


def table_latent(env: str) -> int:
    """Table 5.1's latent size for ``env`` (50 for an environment the thesis did not run)."""
    return TABLE_5_1.get(env, _TABLE_DEFAULT)[0]
