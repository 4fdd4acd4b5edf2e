"""Emitters: where a MAP-Elites iteration's offspring come from (the ask / tell style of pyribs).

An emitter's :meth:`~Emitter.ask` returns a batch of offspring ``(n, P)`` and the
ids of their parents ``(n,)`` (``None`` when they have none); evaluation is the
loop's business, and :meth:`~Emitter.tell` hands the archive's answer back
(``status (n,)``, :class:`~thesislib.qd.core.archive.AddStatus` values). Emitters with state (a
bandit, a mixing strategy) save it with :meth:`~Emitter.state_dict`, JSON-ready.
Each emitter names the kinds of children it makes (:attr:`~Emitter.kind_names`)
and, after an ask, says which kind each child was (:meth:`~Emitter.child_kinds`):
the loop counts what every kind found (:mod:`thesislib.qd.core.accounting`).
:meth:`~Emitter.begin_loop` is called at the start of every PoMS loop, after the
manifold model was retrained (:class:`~thesislib.qd.core.retraining.Retraining`).

Parents are drawn uniformly from the archive's elites, without replacement when
there are enough of them (the authors' code); the variation operators themselves
are pure functions in :mod:`thesislib.qd.core.operators`. The emitters of the thesis:

=====================  =================================================================
:class:`IsoEmitter`      MAPE-Iso, ``theta + N(0, sigma^2 I)``
:class:`IsoLineEmitter`  Iso+LineDD (Vassiliades & Mouret 2018)
:class:`RandomEmitter`   random search: fresh U(-1, 1) or Glorot policies (ps-uniform / ps-glorot)
:class:`DDEEmitter`      DDE (Gaier et al. 2020): a UCB1 bandit over mixtures of three operators
:class:`LatentEmitter`   PoMS (thesis Algorithm 2): latent or parameter-space children, mixed
=====================  =================================================================
"""

from __future__ import annotations

import numpy as np
import torch

from ...policies import MLPSpec, init_glorot, init_uniform
from ...seeding import make_rng
from .archive import GridArchive
from .bandit import UCB1
from .latent import LatentMutation, decoder_matching_factor, measured_matching_factor
from .mixing import make_mixing
from .operators import iso, iso_line, reconstructive_crossover, select_parents

__all__ = ["Emitter", "IsoEmitter", "IsoLineEmitter", "RandomEmitter", "DDEEmitter", "DDE_ARMS", "LatentEmitter"]


def _positive(name: str, value: float, zero_ok: bool = False) -> float:
    value = float(value)
    if not (value >= 0 if zero_ok else value > 0):
        raise ValueError(f"{name} must be {'non-negative' if zero_ok else 'positive'}; got {value!r}")
    return value


class Emitter:
    """The emitter interface (a base class with the no-op parts)."""

    name = "emitter"
    #: the kinds of children this emitter makes (:meth:`child_kinds` indexes them)
    kind_names: tuple[str, ...] = ("child",)

    def ask(self, archive: GridArchive, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray | None]:
        """``(n, P)`` offspring and ``(n,)`` their parents' ids (or ``None``)."""
        raise NotImplementedError

    def tell(self, status: np.ndarray) -> None:
        """The archive's ``status (n,)`` for the last batch asked for."""

    def begin_loop(self, archive: GridArchive) -> None:
        """A PoMS loop starts (the manifold model was just retrained on ``archive``)."""

    def child_kinds(self, n: int) -> np.ndarray:
        """``(n,)`` the kind of each child of the last batch asked for, an index into :attr:`kind_names`
        (read from what :meth:`ask` decided; nothing is drawn)."""
        return np.zeros(int(n), dtype=np.int64)

    def decoded(self, n: int) -> np.ndarray:
        """``(n,)`` True for the children of the last batch that are decoder outputs ``f_D(z')`` (the
        authors' bookkeeping stores their reconstruction error as 0)."""
        return np.zeros(int(n), dtype=bool)

    @property
    def mixing_ratio(self) -> float:
        """Share of the last batch made in parameter space by a latent emitter (NaN otherwise)."""
        return float("nan")

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict`'s output."""


class IsoEmitter(Emitter):
    """Isotropic Gaussian mutation, theta' = theta + N(0, sigma^2 I) (MAPE-Iso, sigma = 0.1)."""

    name = "iso"
    kind_names = ("iso",)

    def __init__(self, sigma: float = 0.1):
        self.sigma = _positive("sigma", sigma)

    def ask(self, archive, n, rng):
        rows = select_parents(archive, n, rng)
        return iso(archive.params[rows], self.sigma, rng), archive.ids[rows].copy()


class IsoLineEmitter(Emitter):
    """Iso+LineDD (Vassiliades & Mouret 2018): theta' = x + N(0, s_iso^2 I) + N(0, s_line^2) (y - x).

    Each parent ``x`` is paired with another elite ``y`` by a random derangement of
    the selected parents; the line noise is one scalar per child.
    """

    name = "iso-line-dd"
    #: one kind: every child gets both the isotropic and the line noise
    kind_names = ("iso-line",)

    def __init__(self, sigma_iso: float = 0.01, sigma_line: float = 0.2):
        self.sigma_iso = _positive("sigma_iso", sigma_iso)
        self.sigma_line = _positive("sigma_line", sigma_line, zero_ok=True)

    def ask(self, archive, n, rng):
        rows = select_parents(archive, n, rng)
        return iso_line(archive.params[rows], self.sigma_iso, self.sigma_line, rng), archive.ids[rows].copy()


class RandomEmitter(Emitter):
    """Random search: every child a fresh policy, U(-1, 1) (``uniform``) or Glorot (``glorot``)."""

    name = "random"
    kind_names = ("random",)

    def __init__(self, spec: MLPSpec, init: str = "uniform"):
        if init not in ("uniform", "glorot"):
            raise ValueError(f"init must be 'uniform' or 'glorot'; got {init!r}")
        self.spec, self.init = spec, init

    def ask(self, archive, n, rng):
        return (init_glorot if self.init == "glorot" else init_uniform)(self.spec, int(n), rng), None


#: DDE's arms: fractions of (reconstructive crossover, iso+line, iso) children (Gaier et al. 2020)
DDE_ARMS = np.array([(0, 0, 1), (.25, 0, .75), (.5, 0, .5), (.75, 0, .25), (1, 0, 0), (0, .25, .75), (0, .5, .5),
                     (0, .75, .25), (0, 1, 0)])


class DDEEmitter(Emitter):
    """DDE: each iteration, a UCB1 bandit picks one of :data:`DDE_ARMS`, a mixture of three operators
    applied to uniformly chosen parents: reconstructive crossover ``(x + f(x)) / 2`` through the
    autoencoder ``f``, Iso+LineDD (0.003, 0.1) and Iso (0.003). Rewarded by the share of the batch
    that entered the archive; only the pulled arm learns (the original decayed every arm). The first
    iteration of every loop pulls a uniformly random arm.

    Args:
        retraining: the run's :class:`~thesislib.qd.core.retraining.Retraining` hook, whose current
            autoencoder reconstructs.
    """

    name = "dde"
    #: the three operators, in the order of :data:`DDE_ARMS`' fractions
    kind_names = ("crossover", "iso-line", "iso")

    def __init__(self, retraining, sigma_iso: float = 0.003, sigma_line: float = 0.1):
        self.retraining = retraining
        self.sigma_iso = _positive("sigma_iso", sigma_iso)
        self.sigma_line = _positive("sigma_line", sigma_line, zero_ok=True)
        self.bandit = UCB1(len(DDE_ARMS))
        self.arm: int | None = None
        self._fresh_loop = True
        self._kinds = np.zeros(0, dtype=np.int64)

    def begin_loop(self, archive) -> None:
        self._fresh_loop = True

    def ask(self, archive, n, rng):
        rows = select_parents(archive, n, rng)
        parents = archive.params[rows]
        if self._fresh_loop:
            self.arm, self._fresh_loop = int(rng.integers(len(DDE_ARMS))), False
        else:
            self.arm = self.bandit.select()
        fractions = DDE_ARMS[self.arm]
        kinds = rng.choice(3, size=parents.shape[0], p=fractions / fractions.sum())  # 0 xover, 1 line, 2 iso
        self._kinds = kinds
        # The iso noise is drawn for the whole batch, then the other two kinds replace their rows
        # (the order of draws the recorded runs were made with).
        children = iso(parents, self.sigma_iso, rng)
        line = kinds == 1
        if line.any():
            children[line] = iso_line(parents[line], self.sigma_iso, self.sigma_line, rng)
        xover = kinds == 0
        if xover.any():
            children[xover] = reconstructive_crossover(parents[xover], self.retraining.reconstruct)
        return children, archive.ids[rows].copy()

    def tell(self, status):
        self.bandit.update(self.arm, float((np.asarray(status) > 0).mean()))

    def child_kinds(self, n):
        return np.asarray(self._kinds, dtype=np.int64)

    def state_dict(self):
        return {"bandit": self.bandit.state_dict(), "arm": self.arm, "fresh_loop": self._fresh_loop}

    def load_state_dict(self, state):
        self.bandit.load_state_dict(state["bandit"])
        self.arm, self._fresh_loop = state["arm"], bool(state["fresh_loop"])


class LatentEmitter(Emitter):
    """PoMS's offspring (thesis Algorithm 2, §5.3.3): for each uniformly chosen parent the mixing
    strategy (:mod:`thesislib.qd.core.mixing`) decides between a latent child, ``f_D(f_E(theta) + dz)``
    with ``dz`` scaled by the decoder Jacobian (:class:`~thesislib.qd.core.latent.LatentMutation`, eqs.
    5.3-5.7), and a parameter-space child ``theta + sigma N(0, I)``.

    Args:
        retraining: the run's :class:`~thesislib.qd.core.retraining.Retraining` hook (its current
            model, and the elites' reconstruction errors that ``region`` mixing reads).
        sigma: ``Sigma_theta = sigma I`` of latent children (a variance, as in the authors' code).
        scaling: ``transpose`` (eq. 5.7), ``pinv``, ``pinv-matched`` (``pinv`` with sigma times the
            loop's :func:`~thesislib.qd.core.latent.measured_matching_factor`, measured on up to
            ``match_parents`` evenly spaced elites among those region mixing sends to the latent space,
            with a generator of its own, from ``match_seed`` and the loop) or ``none`` (PoMS-no-jacobian: noise scaled
            by the codes' spread per latent dimension).
        mixing: a name of :data:`~thesislib.qd.core.mixing.MIXINGS`.
        param_noise: how sigma sets parameter-space children: ``std`` (``theta + sigma N(0, I)``, the
            authors' code) or ``variance`` (``theta + N(0, sigma I)``, Sigma_theta as the thesis writes it).
        threshold: what region mixing compares: ``squared`` (a parent's squared error against the mean
            squared error, Algorithm 6 as written) or ``norm`` (its error against the mean error, the
            authors' code: :attr:`Retraining.bookkeeping <thesislib.qd.core.retraining.Retraining>`
            ``authors``).
    """

    name = "latent"
    kind_names = ("latent", "parameter")

    def __init__(self, retraining, sigma: float, scaling: str = "pinv", mixing: str = "region",
                 param_noise: str = "std", match_parents: int = 200, match_seed: int = 0,
                 threshold: str = "squared"):
        if param_noise not in ("std", "variance"):
            raise ValueError(f"param_noise must be 'std' or 'variance'; got {param_noise!r}")
        if threshold not in ("squared", "norm"):
            raise ValueError(f"threshold must be 'squared' or 'norm'; got {threshold!r}")
        self.power = 2 if threshold == "squared" else 1  # the power of the errors region mixing compares
        self.retraining = retraining
        self.sigma = _positive("sigma", sigma)
        self.scaling = scaling
        self.mixing = make_mixing(mixing)
        self.param_std = self.sigma if param_noise == "std" else float(np.sqrt(self.sigma))
        self.match_parents, self.match_seed = int(match_parents), int(match_seed)
        self.mutation: LatentMutation | None = None
        self.factors: list[float] = []  # pinv-matched: the (measured) matching factor of every loop
        self.first_order: list[float] = []  # and the first-order one, for comparison
        self._latent = np.zeros(0, dtype=bool)
        self.threshold = 0.0  # region mixing: the loop's mean (squared) reconstruction error (begin_loop)

    def _matched_sigma(self, archive) -> float:
        """sigma times the matching factor, measured on evenly spaced elites among those that region
        mixing sends to the latent space this loop (error below the threshold; all elites when
        no elite is below it, or with another mixing)."""
        eligible = np.arange(archive.size)
        if self.mixing.uses_errors:  # region mixing: the elites it sends to the latent space
            below = eligible[self.retraining.errors[: archive.size] ** self.power < self.threshold]
            eligible = below if below.size else eligible
        picks = np.unique(np.linspace(0, eligible.size - 1, min(eligible.size, self.match_parents)).astype(int))
        rows = eligible[picks]
        model = self.retraining.model
        with torch.no_grad():
            z = model.encode(torch.as_tensor(archive.params[rows], dtype=torch.float32))
        self.first_order.append(decoder_matching_factor(model.decode, z))
        rng = make_rng(self.match_seed, "pinv-matching", str(len(self.factors)))
        factor = measured_matching_factor(model, archive.params[rows], self.sigma, rng, start=self.first_order[-1])
        self.factors.append(factor)
        return self.sigma * factor

    def begin_loop(self, archive) -> None:
        # Algorithm 6's threshold: the collection's mean squared reconstruction error after this loop's
        # learning phase, fixed for the loop (the authors' code: the mean error, unsquared)
        errors = self.retraining.errors[: archive.size]
        self.threshold = float(np.mean(errors ** self.power)) if archive.size else 0.0
        std = self.retraining.latent_std(archive.params) if self.scaling == "none" else None
        if self.scaling == "pinv-matched":
            self.mutation = LatentMutation(self.retraining.model, self._matched_sigma(archive), "pinv")
        else:
            self.mutation = LatentMutation(self.retraining.model, self.sigma, self.scaling, latent_std=std)

    def ask(self, archive, n, rng):
        if self.mutation is None:
            self.begin_loop(archive)
        rows = select_parents(archive, n, rng)
        parents = archive.params[rows]
        latent = self.mixing.decide(self.retraining.errors[rows] ** self.power, self.threshold, rng)
        children = iso(parents, self.param_std, rng)
        if latent.any():
            children[latent] = self.mutation(parents[latent], rng)
        self._latent = latent
        return children, archive.ids[rows].copy()

    def tell(self, status):
        self.mixing.update(self._latent, status)

    @property
    def mixing_ratio(self) -> float:
        return float((~self._latent).mean()) if self._latent.size else float("nan")

    def child_kinds(self, n):
        return np.where(self._latent, 0, 1).astype(np.int64)

    def decoded(self, n):
        return self._latent.copy()

    def state_dict(self):
        return {"mixing": self.mixing.state_dict(), "factors": list(self.factors),
                "first_order": list(self.first_order)}

    def load_state_dict(self, state):
        self.mixing.load_state_dict(state["mixing"])
        self.factors = [float(f) for f in state.get("factors", [])]
        self.first_order = [float(f) for f in state.get("first_order", [])]
