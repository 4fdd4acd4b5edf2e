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
from .testing import TestResult, evaluate

__all__ = ["TransferResult", "transfer"]


@dataclass(frozen=True)
class TransferResult:
    """Test results in the new environment, without and with re-training.

    Attributes:
        trials_rerun: number of successful trials re-executed.
        still_successful: how many of them moved the puck again.
        untransferred: the original models tested in the new environment.
        transferred: models re-fitted on the re-run trials, tested in the new environment.
    """

    trials_rerun: int
    still_successful: int
    untransferred: TestResult
    transferred: TestResult


def transfer(search, new_simulator, targets=None) -> TransferResult:
    """Re-run ``search``'s successful trials on ``new_simulator``, refit, and test both models there."""
    successful = [r for r in search.records if r.success]
    model = IncrementalGP(search.task.kernel, search.grid.points, n_outputs=2, noise=search.task.noise)
    kept = 0
    for rec in successful:
        out = new_simulator.run_trial(np.asarray(rec.params))
        if out.success:
            model.add(rec.params, (out.angle, out.distance))
            kept += 1
    before = evaluate(search, new_simulator, targets)
    after = evaluate(search, new_simulator, targets, models=(model.mean[:, 0], model.mean[:, 1]))
    return TransferResult(len(successful), kept, before, after)
