"""Evaluating policies: their episodes, one at a time or in batches, wherever they run.

One concept per module, the layer between the environments (:mod:`thesislib.envs`, which it
imports) and the searches (:mod:`thesislib.qd`, :mod:`thesislib.informed`, which import it):

* :mod:`.batch`      :func:`evaluate`: one episode per parameter vector, on any executor (the hot path)
* :mod:`.rollout`    one policy's episode and its failure rules; the worker side of a batch
* :mod:`.outcomes`   :class:`Evaluation` and :class:`EvaluationBatch`, the result types
* :mod:`.executors`  where a batch runs: this process, a process pool, a Dask cluster
* :mod:`.pool`       a process pool that restarts a lost worker and reruns its chunks
* :mod:`.pictures`   frames and rollout strips of the Box2D tasks and the Panda (matplotlib; imported
  only when used)

The engines the episodes run on, and their bit-for-bit self-check, are the environments'
(:mod:`thesislib.envs.registry`, :mod:`thesislib.envs.engine_check`).
"""

from __future__ import annotations

from .batch import evaluate
from .executors import SchedulerUnreachable, as_executor, open_executor, worker_count
from .outcomes import Evaluation, EvaluationBatch, failed
from .pool import WorkerLost, WorkerPool, process_pool, run_chunks

__all__ = ["evaluate", "Evaluation", "EvaluationBatch", "failed", "open_executor", "as_executor", "worker_count",
           "SchedulerUnreachable", "WorkerPool", "WorkerLost", "process_pool", "run_chunks"]
