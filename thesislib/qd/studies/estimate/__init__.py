"""What a plan costs before it runs: ``python -m thesislib chapter4|chapter5 --estimate``.

For the chosen scale, studies and budget factor it prints the evaluations per
environment, the evaluations per core-second measured on this machine, the
autoencoder training time, and the wall time on N local cores or N Dask workers.

Every rate comes from a short calibration on this machine (:func:`calibration`),
cached in ``$THESISLIB_CACHE`` (default ``~/.cache/thesislib``) under a key that
names the CPU, the core count, the rollout engine that runs and the library
versions, so a new machine or a rebuilt engine calibrates again:

* **evaluations per core-second**, per environment: the policies a short MAPE-Iso
  run evaluates (its random start and two batches of mutants), serial, timed
  around :func:`~thesislib.evaluation.evaluate`;
* **scaling**: one search batch (200 policies) on a process pool of 2 workers
  against 1 (and, with ``dask=True``, on a 2-worker Dask LocalCluster); N workers
  are assumed to keep the efficiency measured with 2 (one batch is split into
  chunks, one round trip per iteration): a cluster's own network is not measured;
* **training**: seconds per epoch per training policy of the environment's
  autoencoder (batch 64; chapter 4's four models each apart: an AE-CNN epoch
  costs about six AE-FC epochs), and one T(z) map, each after an untimed warm-up;
* **latent mutation** (chapter 5's latent methods): seconds per latent child of
  PoMS's Jacobian-scaled mutation (eq. 5.7) through the environment's
  autoencoder, one torch thread, in batches of 150 parents.

Each figure is the median of :data:`ROUNDS` rounds, each repeating its work for
:data:`ROUND_SECONDS` (the scaling: the ratio of the same batches run serially
and then on the workers, per round). Short single timings are not enough on a
shared machine: on this project's, one pooled Kicker batch (about 0.5 s) ran at
253 to 422 evaluations per second in five rounds in a row, and a first training
in a process took 4x the time of the next (calibration version 1 timed each
figure once).

The estimate's own model of a run: evaluations at the calibrated rate, spread
over the workers, plus each retraining (chapter 5: serially, in the run's
process; chapter 4: its model jobs, one collection per worker) on the archive
sizes given (chapter 4: the mean size the committed collections' logs give after
the study's evaluations, if any collection on its task is committed, else every
cell of the behaviour grid reached so far at most; chapter 5: the sizes its
committed runs show at the same evaluation counts, else the same bound). Chapter
5's retrainings take the mean epochs its committed runs of the same scale, method,
task and training (learning rate and epoch cap) stopped at (the slope rule); a
retraining later than any such run reached takes the mean of all their
retrainings from loop 1 on (``--out`` may hold runs of the plan made so far, a
pilot's, which count as committed ones); without any such run, the cap. Chapter 4's are counted at the
cap, an upper bound. A latent method's children cost the calibrated mutation each,
at the share of latent children the committed (or made) runs of the method counted
(issue 39's accounting), else all of them (a bound).
With ``--out`` holding runs of the plan made so far, chapter 5's estimate also prints what is left (the
plan less the loops each made run has done; with ``--loops``, of that stage) and, per method, the made
runs' recorded time beside its own price of the same loops. Their time is wall time and counts whatever
ran beside them: the line gives their rollouts' evaluations per second against the calibrated rate, so
a slow share of the machine shows as such and not as an error of the cost model.
A chapter-4 study with a stop size costs each collection the mean of the evaluations
its committed logs take to reach that size (past their end, extrapolated; see
:func:`_to_size`), each committed collection counted once.

The package, one job per module: :mod:`.calibrate` (this machine's rates, measured once and cached),
:mod:`.chapter4` and :mod:`.chapter5` (each chapter's cost model, reading its committed runs),
:mod:`.report` (the printed estimate).
"""

from __future__ import annotations

from .calibrate import cache_path, calibration, machine_key, mutation_seconds_per_child
from .chapter4 import estimate_chapter4
from .chapter5 import estimate_chapter5
from .report import Estimate

__all__ = ["Estimate", "calibration", "estimate_chapter4", "estimate_chapter5", "cache_path", "machine_key",
           "mutation_seconds_per_child"]
