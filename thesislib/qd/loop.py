"""The MAP-Elites loop (thesis §2.2.2.2, §4.3.2): initialise, then ask -> evaluate -> tell.

:class:`MapElites` owns one archive, one emitter and one generator. Evaluation
goes through :func:`thesislib.evaluate.evaluate`, so any executor works.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..envs.registry import env_class, env_info
from ..evaluate import evaluate
from ..policies import init_glorot, init_uniform
from ..seeding import make_rng
from .archive import GridArchive

__all__ = ["IterationLog", "MapElites"]


@dataclass(frozen=True)
class IterationLog:
    """What one iteration did."""

    iteration: int
    evaluations: int
    size: int
    coverage: float
    added: int
    replaced: int
    failed: int


class MapElites:
    """MAP-Elites on one environment.

    Args:
        env: environment name (see :mod:`thesislib.envs.registry`).
        emitter: an object with ``ask(archive, n, rng) -> (params, parent_ids)``.
        add_condition: the archive's add condition (§4.3.2).
        batch_size: offspring per iteration (the thesis: 200).
        n_init: initial random policies (the thesis: 2000).
        init: ``uniform`` (U(-1, 1)) or ``glorot``.
        seed: run seed; the run's generators derive from it.
        executor: where evaluations run (``None``: in process).
    """

    def __init__(self, env: str, emitter, add_condition: str = "fitness", batch_size: int = 200, n_init: int = 2000,
                 init: str = "uniform", seed: int = 0, executor=None):
        if init not in ("uniform", "glorot"):
            raise ValueError(f"init must be 'uniform' or 'glorot'; got {init!r}")
        for name, v in (("batch_size", batch_size), ("n_init", n_init)):
            if int(v) < 1:
                raise ValueError(f"{name} must be a positive integer; got {v!r}")
        self.info = env_info(env)
        self.emitter = emitter
        self.batch_size, self.n_init, self.init = int(batch_size), int(n_init), init
        self.executor = executor
        self.rng = make_rng(seed, "map-elites", env, add_condition)
        descriptor = env_class(self.info.name).descriptor
        self.archive = GridArchive(descriptor, self.info.policy.n_params, add_condition,
                                   rng=make_rng(seed, "archive", env, add_condition), env=self.info.name)
        self.iteration = 0
        self.evaluations = 0
        self.log: list[IterationLog] = []

    def _tell(self, params, parents, batch) -> IterationLog:
        status = self.archive.add(params, batch.cells, batch.descriptors, batch.fitness, self.iteration, parents)
        self.evaluations += len(batch)
        entry = IterationLog(self.iteration, self.evaluations, self.archive.size, self.archive.coverage,
                             int((status == 1).sum()), int((status == 2).sum()), batch.n_failed)
        self.log.append(entry)
        return entry

    def initialise(self) -> IterationLog:
        """Evaluate ``n_init`` random policies and fill the archive (iteration 0)."""
        init = init_uniform if self.init == "uniform" else init_glorot
        params = init(self.info.policy, self.n_init, self.rng)
        return self._tell(params, None, evaluate(self.info.name, params, self.executor, trace=False))

    def step(self) -> IterationLog:
        """One iteration: ask the emitter for a batch, evaluate it, add it."""
        if self.archive.size == 0:
            self.initialise()
        self.iteration += 1
        params, parents = self.emitter.ask(self.archive, self.batch_size, self.rng)
        return self._tell(params, parents, evaluate(self.info.name, params, self.executor, trace=False))

    def run(self, n_iterations: int, callback=None) -> list[IterationLog]:
        """Run ``n_iterations`` more iterations (initialising first if needed)."""
        if self.archive.size == 0 and not self.log:
            self.initialise()
        for _ in range(int(n_iterations)):
            entry = self.step()
            if callback is not None:
                callback(self, entry)
        return self.log

