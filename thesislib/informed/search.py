"""The Informed Search loop (thesis Algorithm 1) and its baselines.

One :class:`Search` object owns the grid, the simulator, the models and one
random generator. Each :meth:`Search.step` selects a grid point, runs the trial
and updates every model:

* task models: GPs of the puck's angle and distance, fitted on successful
  trials only (§3.3.2.1), kept over the whole grid with rank-one updates;
* UIDF: the posterior variance of a GP over *all* trials (eq. 3.2);
* PIDF: the penalisation density (eq. 3.1), updated after every trial.

Methods (``SearchConfig.method``) differ only in the score they select by:

``informed``  SIDF = PIDF x UIDF (eq. 3.3)
``uidf``      the UIDF alone (no penalisation)
``entropy``   the Gaussian entropy 1/2 log(2 pi e var): a monotone transform
              of the UIDF, so it makes exactly the same choices
``random``    uniform over unexplored points
``bo``        the Bayesian-optimisation variant adapted from Englert &
              Toussaint (2016): probability of improving the *uncertainty
              decrease* (a GP on it), times the probability that the trial
              succeeds (a GP on the failure indicator)

Every method keeps the PIDF, because the test phase (eq. 3.4) uses it as its
feasibility constraint; for the baselines it never influences selection.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.special import ndtr

from ..gp import make_kernel
from ..gp.incremental import IncrementalGP
from ..seeding import make_rng
from .grid import ParameterGrid
from .pidf import Penalisation
from .selection import StoppingRule, normalise, select_next

__all__ = ["SEARCH_METHODS", "SearchConfig", "TrialRecord", "Search"]

SEARCH_METHODS = ("informed", "uidf", "entropy", "random", "bo")


@dataclass(frozen=True)
class SearchConfig:
    """Hyper-parameters of one search run (thesis §3.4.1; defaults: the 2-link study's best, Fig. 3.7).

    Attributes:
        method: one of :data:`SEARCH_METHODS`.
        kernel: ``se``, ``matern52`` or ``rq`` (any :func:`thesislib.gp.make_kernel` name).
        sigma_l2: the kernel's squared lengthscale ``sigma_l^2`` in rad^2, as the thesis quotes it.
        sigma_f: the kernel's output scale.
        noise: GP noise variance (also the jitter).
        pidf_cov: the PIDF covariance coefficient ``cov`` (rad^2).
        pidf_convention: ``thesis`` or ``code`` (see :mod:`thesislib.informed.pidf`).
        pidf_cov_role: ``scale`` (eq. 3.1: ``cov * Sigma``) or ``precision`` (``Sigma / cov``).
        uidf: ``variance`` (eq. 3.2) or ``std`` (the authors' code).
        selection: ``argmax`` or ``sample`` (draw the next trial from the SIDF).
        bo_feasibility: ``probability`` (Phi of the failure GP: the term acts) or
            ``exact-half`` (the original's test ``mu_f == 0.5``, which almost never fires).
        seed: run seed; the run's generator is derived from it and the method.
    """

    method: str = "informed"
    kernel: str = "rq"
    sigma_l2: float = 0.01
    sigma_f: float = 1.0
    noise: float = 1e-8
    pidf_cov: float = 5.0
    pidf_convention: str = "thesis"
    pidf_cov_role: str = "scale"
    uidf: str = "variance"
    selection: str = "argmax"
    bo_feasibility: str = "probability"
    seed: int = 0

    def __post_init__(self):
        if self.method not in SEARCH_METHODS:
            raise ValueError(f"method must be one of {', '.join(SEARCH_METHODS)}; got {self.method!r}")
        if self.uidf not in ("variance", "std"):
            raise ValueError(f"uidf must be 'variance' or 'std'; got {self.uidf!r}")
        if self.selection not in ("argmax", "sample"):
            raise ValueError(f"selection must be 'argmax' or 'sample'; got {self.selection!r}")
        if self.bo_feasibility not in ("probability", "exact-half"):
            raise ValueError(f"bo_feasibility must be 'probability' or 'exact-half'; got {self.bo_feasibility!r}")
        if not (math.isfinite(self.sigma_l2) and self.sigma_l2 > 0):
            raise ValueError(f"sigma_l2 must be a positive number; got {self.sigma_l2!r}")
        make_kernel(self.kernel)  # validates the name

    def make_kernel(self, dim: int):
        extra = {"alpha": dim / 2.0} if self.kernel == "rq" else {}
        return make_kernel(self.kernel, sigma_f=self.sigma_f, sigma_l=math.sqrt(self.sigma_l2), **extra)

    def label(self) -> str:
        return f"{self.method} ({self.kernel}, σl²={self.sigma_l2:g}, cov={self.pidf_cov:g})"

    def with_(self, **changes) -> "SearchConfig":
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TrialRecord:
    """One executed training trial."""

    trial: int
    index: int
    params: tuple
    success: bool
    angle: float
    distance: float
    wall_contact: bool
    mean_uncertainty: float


class Search:
    """One Informed Search (or baseline) run on a :class:`ParameterGrid` with a striker simulator.

    Args:
        simulator: an object with ``run_trial(params) -> TrialOutcome``
            (:class:`thesislib.envs.striker_oneshot.StrikerOneShot`).
        grid: the parameter grid.
        config: hyper-parameters.
        stopping: optional :class:`StoppingRule` (mean UIDF std as its uncertainty).
    """

    def __init__(self, simulator, grid: ParameterGrid, config: SearchConfig, stopping: StoppingRule | None = None):
        if getattr(simulator, "n_params", grid.dim) != grid.dim:
            raise ValueError(f"the simulator takes {simulator.n_params} parameters but the grid has {grid.dim}")
        self.sim = simulator
        self.grid = grid
        self.config = config
        self.stopping = stopping
        # one stream per run, the same for every method: uidf and entropy then break ties alike
        self.rng = make_rng(config.seed, "informed-search")
        kernel = config.make_kernel(grid.dim)
        self.task = IncrementalGP(kernel, grid.points, n_outputs=2, noise=config.noise)   # angle, distance
        self.uncertainty = IncrementalGP(kernel, grid.points, n_outputs=1, noise=config.noise)  # y = failed (0/1)
        self.pidf = Penalisation(grid, config.pidf_cov, config.pidf_convention, cov_role=config.pidf_cov_role)
        self.explored = np.zeros(grid.size, dtype=bool)
        self.records: list[TrialRecord] = []
        self.stopped = False
        if config.method == "random":
            self._order = self.rng.permutation(grid.size)
        if config.method == "bo":
            self._decrease = IncrementalGP(kernel, grid.points, n_outputs=1, noise=config.noise)
            self._decreases: list[float] = []
            self._last_mean_uidf = 1.0

    # -- the densities -----------------------------------------------------
    @property
    def uidf(self) -> np.ndarray:
        """``(m,)`` the uncertainty IDF in [0, 1] (posterior variance, or std, over all trials)."""
        u = self.uncertainty.var if self.config.uidf == "variance" else self.uncertainty.std
        return normalise(u)

    def scores(self) -> np.ndarray:
        """``(m,)`` what the method selects by (the SIDF for ``informed``), maximum 1."""
        method = self.config.method
        if method == "informed":
            return normalise(self.pidf.density * self.uidf)  # eq. 3.3
        if method == "uidf":
            return self.uidf
        if method == "entropy":
            var = np.maximum(self.uncertainty.var, 1e-300)
            h = 0.5 * np.log(2 * np.pi * np.e * var)
            return h / np.max(np.abs(h))
        if method == "random":
            s = np.zeros(self.grid.size)
            s[~self.explored] = 1.0
            return s
        return self._bo_scores()

    def _bo_scores(self) -> np.ndarray:
        if not self._decreases:
            return np.ones(self.grid.size)
        mu_u = self._decrease.mean[:, 0]
        std_u = np.maximum(self._decrease.std, 1e-12)
        improve = ndtr((mu_u - max(self._decreases)) / std_u)  # probability of improvement
        mu_f = self.uncertainty.mean[:, 0]
        std_f = np.maximum(self.uncertainty.std, 1e-12)
        if self.config.bo_feasibility == "probability":
            feasible = ndtr((0.5 - mu_f) / std_f)  # P(failure indicator < 1/2)
            return normalise(improve * feasible)
        # The original: PI thresholded at 0.5 plus std_f where mu_f == 0.5 exactly (inert in practice).
        return np.where(improve > 0.5, improve, 0.0) + np.where(mu_f == 0.5, std_f, 0.0)

    # -- the loop ----------------------------------------------------------
    def next_index(self) -> int | None:
        if self.config.method == "random":
            free = self._order[~self.explored[self._order]]
            return int(free[0]) if free.size else None
        return select_next(self.scores(), self.explored, self.rng, self.config.selection)

    def step(self) -> TrialRecord | None:
        """Select, execute and learn from one trial; ``None`` when the grid is exhausted or the run stopped."""
        if self.stopped:
            return None
        index = self.next_index()
        if index is None:
            self.stopped = True
            return None
        params = self.grid.points[index]
        out = self.sim.run_trial(params)
        self.explored[index] = True
        failed = not out.success
        if not failed:
            self.task.add(params, (out.angle, out.distance))
        self.uncertainty.add(params, (1.0 if failed else 0.0,))
        self.pidf.update(index, failed)
        mean_u = float(np.mean(self.uncertainty.std))
        if self.config.method == "bo":
            mean_uidf = float(np.mean(self.uncertainty.var))
            delta = self._last_mean_uidf - mean_uidf
            self._last_mean_uidf = mean_uidf
            self._decreases.append(delta)
            self._decrease.add(params, (delta,))
        rec = TrialRecord(len(self.records) + 1, int(index), tuple(map(float, params)), out.success,
                          out.angle, out.distance, out.wall_contact, mean_u)
        self.records.append(rec)
        if self.stopping is not None and self.stopping.update(mean_u):
            self.stopped = True
        return rec

    def run(self, n_trials: int, callback=None) -> list[TrialRecord]:
        """Run up to ``n_trials`` more trials; ``callback(search, record)`` after each."""
        if int(n_trials) < 0:
            raise ValueError(f"n_trials must be >= 0; got {n_trials}")
        for _ in range(int(n_trials)):
            rec = self.step()
            if rec is None:
                break
            if callback is not None:
                callback(self, rec)
        return self.records

    # -- views -------------------------------------------------------------
    @property
    def n_success(self) -> int:
        return sum(r.success for r in self.records)

    def successes(self) -> np.ndarray:
        """``(t,)`` cumulative number of successful trials after each trial."""
        return np.cumsum([r.success for r in self.records])

    def angle_model(self) -> np.ndarray:
        """``(m,)`` predicted puck angle (degrees) over the grid."""
        return self.task.mean[:, 0]

    def distance_model(self) -> np.ndarray:
        """``(m,)`` predicted puck distance (cm) over the grid."""
        return self.task.mean[:, 1]
