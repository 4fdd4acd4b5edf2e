"""The MAP-Elites loop (thesis §2.2.2.2, §4.3.2, Algorithm 2): one loop for chapters 4 and 5.

:class:`MapElites` owns one archive, one emitter and one generator:
initialise (``n_init`` random policies), then ask -> evaluate -> tell. A
*loop* is ``iterations_per_loop`` iterations followed by the loop hook: with a
manifold model (PoMS, DDE) the :class:`~thesislib.qd.core.retraining.Retraining`
hook retrains it on the archive, and the emitter's ``begin_loop`` sees the new
model. Chapter 4 runs it with an :class:`~thesislib.qd.core.emitters.IsoEmitter` and
no model; chapter 5 builds it from a :class:`~thesislib.qd.methods.config.RunConfig`
(:func:`thesislib.qd.methods.build.make_run`, whose :class:`~thesislib.qd.methods.build.Run`
keeps the configuration beside the loop, which makes it checkpointable:
:mod:`thesislib.qd.io.checkpoints`). Every setting but the environment, the emitter and the add
condition is a keyword; the initial batch is evaluated by one path (:meth:`MapElites._start`), once. Evaluation goes
through :func:`thesislib.evaluation.evaluate`, so any executor works. This module knows
nothing of method names, configurations or files: those layers sit above it.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np
import torch

from ...envs.registry import ENGINES, env_class, env_info
from ...evaluation import evaluate
from ...policies import init_glorot, init_uniform
from ...seeding import make_rng
from .accounting import INITIAL, count_by_kind
from .archive import ADD_CONDITIONS, AddStatus, GridArchive
from .retraining import Retraining

__all__ = ["LogEntry", "MapElites", "EmptyStart", "initial_population_rng"]


@dataclass(frozen=True)
class LogEntry:
    """What one iteration did (iteration 0: the initial batch), and the archive after it."""

    loop: int
    iteration: int
    evaluations: int
    size: int
    coverage: float
    added: int  # offspring that filled an empty cell
    replaced: int  # offspring that replaced an elite
    failed: int  # failed evaluations (crashed simulator, NaN policy...)
    mixing_ratio: float  # share of parameter-space children of a latent emitter (NaN otherwise)
    fitness_sum: float
    fitness_mean: float  # NaN with an empty archive
    fitness_min: float
    #: what each kind of child did, ``{kind: [made, new, replaced, failed]}``
    #: (:mod:`thesislib.qd.core.accounting`); ``None`` in logs written before the counts existed
    operators: dict | None = None

    def to_dict(self) -> dict:
        return asdict(self)


class MapElites:
    """MAP-Elites on one environment.

    Args:
        env: environment name (see :mod:`thesislib.envs.registry`).
        emitter: a :class:`~thesislib.qd.core.emitters.Emitter`.
        add_condition: the archive's add condition (§4.3.2).
        batch_size: offspring per iteration (the thesis: 200).
        n_init: initial random policies (the thesis: 2000).
        init: the initial population, ``uniform`` (U(-1, 1)) or ``glorot``.
        seed: run seed; the run's generators derive from it.
        executor: where evaluations run (``None``: in process).
        iterations_per_loop: iterations per loop (:meth:`run_loops`).
        retraining: the loop hook that owns a manifold model (``None``: no model).
        rng, archive_rng: the loop's and the archive's generators (default: derived from ``seed``).
        init_rng: the generator of the initial population (default: derived from ``seed``, ``env`` and
            ``init`` only, so every run of a comparison on the same environment and seed starts from
            the same ``n_init`` policies, whatever its method or add condition).
        torch_threads: torch threads while :meth:`run_loops` trains and mutates.
        name: what a progress bar calls the run (default: the emitter's name; a built run: its method).
        initial_add_condition: the add condition of the initial batch, if not the archive's (the
            authors' code builds its first archive from each cell's first policy: ``timing-first``).
        engine: how episodes are stepped (:data:`~thesislib.envs.registry.ENGINES`; all give the same
            evaluations).
    """

    def __init__(self, env: str, emitter, add_condition: str = "fitness", *, batch_size: int = 200,
                 n_init: int = 2000, init: str = "uniform", seed: int = 0, executor=None,
                 iterations_per_loop: int = 100, retraining: Retraining | None = None,
                 rng: np.random.Generator | None = None, archive_rng: np.random.Generator | None = None,
                 init_rng: np.random.Generator | None = None, torch_threads: int = 1,
                 initial_add_condition: str | None = None, engine: str = "compiled", name: str | None = None):
        if init not in ("uniform", "glorot"):
            raise ValueError(f"init must be 'uniform' or 'glorot'; got {init!r}")
        for field, v in (("batch_size", batch_size), ("n_init", n_init), ("iterations_per_loop", iterations_per_loop)):
            if int(v) < 1:
                raise ValueError(f"{field} must be a positive integer; got {v!r}")
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {', '.join(ENGINES)}; got {engine!r}")
        self.info = env_info(env)
        self.engine = engine
        self.emitter = emitter
        self.batch_size, self.n_init, self.init = int(batch_size), int(n_init), init
        self.iterations_per_loop = int(iterations_per_loop)
        self.executor = executor
        self.retraining = retraining
        self.torch_threads = int(torch_threads)
        if initial_add_condition is not None and initial_add_condition not in ADD_CONDITIONS:
            raise ValueError(f"initial_add_condition must be one of {', '.join(ADD_CONDITIONS)} or None; "
                             f"got {initial_add_condition!r}")
        self.initial_add_condition = initial_add_condition
        self.rng = rng if rng is not None else make_rng(seed, "map-elites", env, add_condition)
        self.init_rng = init_rng if init_rng is not None else initial_population_rng(seed, self.info.name, init)
        self.archive = GridArchive(env_class(self.info.name).descriptor, self.info.policy.n_params, add_condition,
                                   rng=archive_rng if archive_rng is not None else make_rng(seed, "archive", env,
                                                                                            add_condition),
                                   env=self.info.name)
        self.name = emitter.name if name is None else str(name)  # what a progress bar calls the run
        self.loop = 0
        self.target_loops = 0
        #: stop before ``target_loops`` once the archive holds at least this many elites (checked after the
        #: initial batch and after every loop; ``None``: run every loop). A checkpoint keeps it.
        self.stop_size: int | None = None
        self.iteration = 0
        self.evaluations = 0
        self.log: list[LogEntry] = []
        self.timing = {"rollouts": 0.0, "other": 0.0}  # seconds in evaluations vs everything else
        self.meta: dict = {}  # free-form labels saved with a checkpoint (the CLI stores the scale)

    @property
    def model(self):
        """The manifold model (``None`` for a method without one)."""
        return None if self.retraining is None else self.retraining.model


    # -- one batch -------------------------------------------------------------
    def _entry(self, status: np.ndarray, failed: int, operators: dict) -> LogEntry:
        fit = self.archive.fitness
        empty = fit.size == 0  # every initial policy failed
        entry = LogEntry(self.loop, self.iteration, self.evaluations, self.archive.size, self.archive.coverage,
                         int((status == AddStatus.NEW).sum()), int((status == AddStatus.REPLACED).sum()), failed,
                         self.emitter.mixing_ratio if self.iteration else float("nan"), float(fit.sum()),
                         float("nan") if empty else float(fit.mean()), float("nan") if empty else float(fit.min()),
                         operators)
        self.log.append(entry)
        return entry

    def _evaluate_and_add(self, params, parents, t0: float) -> tuple[LogEntry, np.ndarray]:
        t1 = time.perf_counter()
        batch = evaluate(self.info.name, params, self.executor, engine=self.engine, trace=False)
        t2 = time.perf_counter()
        condition = self.initial_add_condition if not self.iteration else None
        status = self.archive.add(params, batch.cells, batch.descriptors, batch.fitness, self.iteration, parents,
                                  condition=condition)
        self.evaluations += len(batch)
        if self.iteration:
            names, kinds = self.emitter.kind_names, self.emitter.child_kinds(len(batch))
        else:
            names, kinds = (INITIAL,), np.zeros(len(batch), dtype=np.int64)
        operators = count_by_kind(names, kinds, status, batch.ok)
        if self.iteration:
            self.emitter.tell(status)
        if self.retraining is not None:
            if self.iteration:
                self.retraining.added(self.archive, params, batch.cells, status, self.emitter.decoded(len(batch)))
            else:
                self.retraining.fit(self.archive, self.loop)
        entry = self._entry(status, batch.n_failed, operators)
        self.timing["rollouts"] += t2 - t1
        self.timing["other"] += (t1 - t0) + (time.perf_counter() - t2)
        return entry, status

    def initialise(self) -> LogEntry:
        """Evaluate ``n_init`` random policies, fill the archive and fit the model (iteration 0)."""
        t0 = time.perf_counter()
        init = init_uniform if self.init == "uniform" else init_glorot
        params = init(self.info.policy, self.n_init, self.init_rng)
        return self._evaluate_and_add(params, None, t0)[0]

    def _start(self) -> bool:
        """The one initialisation path: evaluate the initial batch (iteration 0) unless the run has
        (its log then holds it); whether it did now."""
        if self.log:
            return False
        self.initialise()
        return True

    def step(self) -> LogEntry:
        """One iteration: ask the emitter for a batch, evaluate it, tell the archive and the emitter.

        Raises :class:`EmptyStart` if the initial batch filled no cell (every initial policy failed):
        there is nothing to mutate, and drawing more random policies would change the run's budget
        behind its back."""
        self._start()
        if self.archive.size == 0:
            raise EmptyStart(f"every one of the {self.n_init} initial policies failed on {self.info.name}, so the "
                             "archive is empty and there is nothing to mutate; the log's iteration 0 counts the "
                             "failures (see evaluate's failure reasons): fix the environment or the policies' "
                             "initial distribution")
        t0 = time.perf_counter()
        self.iteration += 1
        params, parents = self.emitter.ask(self.archive, self.batch_size, self.rng)
        return self._evaluate_and_add(params, parents, t0)[0]

    def run(self, n_iterations: int, callback=None) -> list[LogEntry]:
        """Run ``n_iterations`` more iterations (initialising first if needed); ``callback(self, entry)``
        after each."""
        self._start()
        for _ in range(int(n_iterations)):
            entry = self.step()
            if callback is not None:
                callback(self, entry)
        return self.log

    # -- loops (Algorithm 2) --------------------------------------------------
    def run_loop(self) -> None:
        """One loop: ``iterations_per_loop`` iterations, then the loop hook (retrain, refresh the errors)."""
        self._start()
        t = time.perf_counter()
        self.emitter.begin_loop(self.archive)
        self.timing["other"] += time.perf_counter() - t
        for _ in range(self.iterations_per_loop):
            self.step()
        self.loop += 1
        if self.retraining is not None:
            t = time.perf_counter()
            self.retraining.fit(self.archive, self.loop)
            self.timing["other"] += time.perf_counter() - t

    @property
    def reached_stop_size(self) -> bool:
        """Whether the archive holds at least :attr:`stop_size` elites (never, without a stop size)."""
        return self.stop_size is not None and self.archive.size >= self.stop_size

    def checkpoint_sizes(self) -> list[int]:
        """The archive's size at each checkpoint so far: after the initial batch (index 0) and after each
        loop (index k: loop k done), read from the log."""
        per_loop = self.batch_size * self.iterations_per_loop
        by_evaluations = {e.evaluations: e.size for e in self.log}
        return [by_evaluations[self.n_init + k * per_loop] for k in range(self.loop + 1)
                if self.n_init + k * per_loop in by_evaluations]

    @property
    def finished(self) -> bool:
        """Whether the run is done: its ``target_loops`` loops, or its stop size reached."""
        return self.loop >= self.target_loops or self.reached_stop_size

    def run_loops(self, loops: int, after_each: Callable[["MapElites"], None] | None = None,
                  progress: bool = False) -> "MapElites":
        """Run until ``loops`` loops are done (counting loops already done), or until the archive holds
        :attr:`stop_size` elites, with ``torch_threads`` torch threads. ``after_each(self)`` runs after the initial
        batch (if this call makes it) and after every loop: :func:`thesislib.qd.io.checkpoints.run_loops` writes a
        checkpoint there."""
        before = torch.get_num_threads()
        torch.set_num_threads(self.torch_threads)
        try:
            return self._run_loops(int(loops), after_each, progress)
        finally:
            torch.set_num_threads(before)

    def _run_loops(self, loops: int, after_each, progress: bool) -> "MapElites":
        self.target_loops = loops
        if self._start() and after_each is not None:
            after_each(self)
        bar = _progress_bar(loops, self.loop, f"{self.name} on {self.info.name}") if progress else None
        while self.loop < loops and not self.reached_stop_size:
            self.run_loop()
            if after_each is not None:
                after_each(self)
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        return self


class EmptyStart(RuntimeError):
    """The initial batch filled no cell: a search has nothing to mutate (:meth:`MapElites.step`)."""


def initial_population_rng(seed: int, env: str, init: str) -> np.random.Generator:
    """The generator of a run's initial population: one per (seed, environment, initial distribution),
    shared by every method and add condition, so that a comparison's runs start from the same policies
    (and can be compared seed by seed)."""
    return make_rng(seed, "initial-population", env, init)


def _progress_bar(total: int, initial: int, desc: str):
    from tqdm.auto import tqdm  # optional (environment.txt), so only when a bar is asked for

    return tqdm(total=total, initial=initial, desc=desc, unit="loop")
