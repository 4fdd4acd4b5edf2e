"""Transfer to a changed environment by re-running only the successful trials (thesis §3.3.4).

Whether a trial succeeds depends on the arm (its kinematics, the walls), not
on the puck, so the successful trials of a finished search are still the
useful ones after the puck changes. Re-executing just those, and fitting
fresh task models on their new outcomes, gives a model for the new
environment at a fraction of the original trial count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..gp.incremental import IncrementalGP
from .testing import TestResult, assess_models

__all__ = ["TransferResult", "transfer"]


@dataclass(frozen=True)
class TransferResult:
    """Test results in the new environment, without and with re-training.

    Attributes:
        trials_rerun: number of successful trials re-executed.
        still_successful: how many of them moved the puck again.
        outcome_shift: mean distance (cm) between where the puck went in the
            original and in the new environment, over the re-run trials.
        untransferred: the original models tested in the new environment.
        transferred: models re-fitted on the re-run trials, tested in the new environment.
    """

    trials_rerun: int
    still_successful: int
    outcome_shift: float
    untransferred: TestResult
    transferred: TestResult


def transfer(search, new_simulator, targets=None) -> TransferResult:
    """Re-run ``search``'s successful trials on ``new_simulator``, refit, and test both models there."""
    successful = [r for r in search.records if r.success]
    model = IncrementalGP(search.task.kernel, search.grid.points, n_outputs=2, noise=search.task.noise)
    kept, shifts = 0, []
    for rec in successful:
        out = new_simulator.run_trial(np.asarray(rec.params))
        shifts.append(_polar_distance(rec.angle, rec.distance, out.angle, out.distance))
        if out.success:
            model.add(rec.params, (out.angle, out.distance))
            kept += 1
    before = assess_models(search, new_simulator, targets)
    after = assess_models(search, new_simulator, targets, models=(model.mean[:, 0], model.mean[:, 1]))
    shift = float(np.mean(shifts)) if shifts else float("nan")
    return TransferResult(len(successful), kept, shift, before, after)


def _polar_distance(a1: float, d1: float, a2: float, d2: float) -> float:
    """Distance (cm) between two puck positions given as (angle in degrees, distance in cm)."""
    p1 = d1 * np.array([-np.sin(np.radians(a1)), np.cos(np.radians(a1))])
    p2 = d2 * np.array([-np.sin(np.radians(a2)), np.cos(np.radians(a2))])
    return float(np.linalg.norm(p1 - p2))
