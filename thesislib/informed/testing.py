"""The testing phase: inverting the task models for a target (eq. 3.4) and scoring them.

For a target ``(theta_d, L_d)`` the movement chosen is the grid point whose
predicted outcome is closest,

    x_hat = argmin_x sqrt((1 - delta) (theta(x) - theta_d)^2 + delta (L(x) - L_d)^2)
            subject to: penalty(x) < eps,

where the penalty is ``1 - PIDF`` (the PIDF here reads as a success
likelihood; the thesis' eq. 3.4 writes the constraint on the penalisation).
Trials that already succeeded are always candidates (they are feasible by
definition, even where later failures nearby penalised them); if no grid
point qualifies, ``eps`` is doubled until one does.
Angles are in degrees and distances in cm, mixed as the thesis does;
``delta = 0.5`` weighs them equally (the authors' code, without the factor).

A test case *fails* when the chosen movement does not move the puck. The
thesis excludes failed cases from the mean error and counts them separately;
:attr:`TestResult.mean_all` also gives the mean with each failed case scored
by its puck-to-target distance, as the authors' code reports it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import test_targets

__all__ = ["invert", "TestResult", "assess_models", "constant_guess_error"]


def invert(angle_model, distance_model, penalty, target, delta: float = 0.5, eps: float = 0.1, feasible=None) -> int:
    """Grid index of the movement for ``target = (angle, distance)`` (eq. 3.4).

    Args:
        angle_model, distance_model: ``(m,)`` predicted outcomes over the grid.
        penalty: ``(m,)`` values in [0, 1]; candidates need ``penalty < eps``.
        feasible: optional ``(m,)`` mask of points known to be feasible (trials that
            succeeded); they are candidates whatever their penalty.
    """
    if not 0.0 <= delta <= 1.0:
        raise ValueError(f"delta must be in [0, 1]; got {delta!r}")
    if not eps > 0:
        raise ValueError(f"eps must be positive; got {eps!r}")
    cost = np.sqrt((1 - delta) * (angle_model - target[0]) ** 2 + delta * (distance_model - target[1]) ** 2)
    threshold = eps
    while True:
        ok = penalty < threshold
        if feasible is not None:
            ok = ok | feasible
        if ok.any():
            candidates = np.flatnonzero(ok)
            return int(candidates[np.argmin(cost[candidates])])
        threshold *= 2.0


@dataclass(frozen=True)
class TestResult:
    """The task models' performance on the test targets after ``trial`` training trials.

    Attributes:
        errors: ``(T,)`` puck-to-target distance (cm) per test target.
        failed: ``(T,)`` the test trial did not move the puck.
    """

    trial: int
    errors: np.ndarray
    failed: np.ndarray

    @property
    def n_failed(self) -> int:
        return int(self.failed.sum())

    @property
    def mean(self) -> float:
        """Mean error over the test cases that moved the puck (thesis); NaN if none did."""
        ok = ~self.failed
        return float(self.errors[ok].mean()) if ok.any() else float("nan")

    @property
    def std(self) -> float:
        ok = ~self.failed
        return float(self.errors[ok].std()) if ok.any() else float("nan")

    @property
    def mean_all(self) -> float:
        """Mean error over all test cases, failed ones included (the authors' code)."""
        return float(self.errors.mean())


def assess_models(search, simulator=None, targets=None, delta: float = 0.5, eps: float = 0.1,
                  models=None) -> TestResult:
    """Test a :class:`~thesislib.informed.search.Search`'s task models on ``targets`` (default: the 140).

    Args:
        simulator: where to run the test trials (default: the search's own; pass
            another one to test in a changed environment).
        models: optional ``(angle_model, distance_model)`` to use instead of the search's.
    """
    sim = simulator if simulator is not None else search.sim
    targets = test_targets() if targets is None else np.asarray(targets, dtype=np.float64)
    angle_m, dist_m = models if models is not None else (search.angle_model(), search.distance_model())
    penalty = 1.0 - search.pidf.density
    feasible = np.zeros(search.grid.size, dtype=bool)
    feasible[[r.index for r in search.records if r.success]] = True
    errors = np.empty(len(targets))
    failed = np.empty(len(targets), dtype=bool)
    for i, (a, d) in enumerate(targets):
        idx = invert(angle_m, dist_m, penalty, (a, d), delta, eps, feasible)
        out, err = sim.run_test(search.grid.points[idx], a, d)
        errors[i], failed[i] = err, not out.puck_moved
    return TestResult(len(search.records), errors, failed)


def constant_guess_error(targets=None) -> float:
    """Mean error (cm) of the best *constant* outcome: the puck always stopping at the
    geometric median of the targets. A model is only useful if it beats this."""
    from scipy.optimize import minimize

    t = test_targets() if targets is None else np.asarray(targets, dtype=np.float64)
    a = np.radians(t[:, 0])
    P = np.stack([-t[:, 1] * np.sin(a), t[:, 1] * np.cos(a)], axis=1)
    res = minimize(lambda p: np.mean(np.linalg.norm(P - p, axis=1)), P.mean(axis=0), method="Nelder-Mead")
    return float(res.fun)
