"""Chapter 3's experiments: budgets per scale, learning curves and their summaries.

:class:`Budget` holds the sizes of every experiment in the chapter, with the
thesis' own values at ``full`` scale; :func:`budget` returns the preset of a
scale. :func:`learning_curve` runs one search and tests its models on the 140
targets at chosen trial counts, which is what Figs. 3.6 and 3.8 plot;
:func:`learning_curves` runs several, side by side on an executor if given.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .. import scale as _scale
from .grid import ParameterGrid
from .search import Search, SearchConfig
from .testing import TestResult, assess_models

__all__ = ["Budget", "budget", "eval_points", "LearningCurve", "learning_curve", "learning_curves",
           "first_useful_trial"]


@dataclass(frozen=True)
class Budget:
    """Sizes of chapter 3's experiments (thesis values at ``full`` scale).

    Attributes:
        res_small, trials_small, seeds_small: the 10x10 selection study (Fig. 3.5).
        res_2link, trials_2link, every_2link, seeds_2link: the 150x150 study (Figs. 3.6-3.7).
        trials_5link, seeds_5link, dense_5link: the 5-link study (Fig. 3.8), 7 values per joint,
            tested after every trial up to ``dense_5link`` and every 25 trials after that.
        res_truth: resolution of the exhaustive 2-link map shown for reference.
        sweep: run the kernel / lengthscale / PIDF-covariance sweep.
    """

    res_small: int
    trials_small: int
    seeds_small: int
    res_2link: int
    trials_2link: int
    every_2link: int
    seeds_2link: int
    trials_5link: int
    seeds_5link: int
    dense_5link: int
    res_truth: int
    sweep: bool


_PRESETS = {
    "smoke": Budget(10, 30, 2, 30, 30, 10, 1, 12, 1, 3, 15, False),
    "book": Budget(10, 70, 10, 150, 150, 10, 3, 300, 3, 10, 60, True),
    "full": Budget(10, 70, 20, 150, 150, 1, 5, 300, 5, 300, 150, True),
}


def budget(scale: str | None = None) -> Budget:
    """The chapter-3 budget of ``scale`` (default: the current scale)."""
    return _PRESETS[_scale.current() if scale is None else _scale.validate(scale)]


def eval_points(n_trials: int, every: int, dense_until: int = 10) -> list[int]:
    """Trial counts at which to test: every trial up to ``dense_until``, then every ``every``."""
    pts = set(range(1, min(dense_until, n_trials) + 1)) | set(range(every, n_trials + 1, every)) | {n_trials}
    return sorted(pts)


@dataclass
class LearningCurve:
    """Test results of one run at increasing trial counts."""

    config: SearchConfig
    search: Search
    results: list[TestResult]

    @property
    def trials(self) -> np.ndarray:
        return np.array([r.trial for r in self.results])

    @property
    def mean(self) -> np.ndarray:
        return np.array([r.mean for r in self.results])

    @property
    def std(self) -> np.ndarray:
        return np.array([r.std for r in self.results])

    @property
    def failed(self) -> np.ndarray:
        return np.array([r.n_failed for r in self.results])

    def at(self, trial: int) -> TestResult:
        """The test result at ``trial`` (the last one at or before it)."""
        best = None
        for r in self.results:
            if r.trial <= trial:
                best = r
        if best is None:
            raise ValueError(f"no test result at or before trial {trial}")
        return best


def learning_curve(simulator, grid: ParameterGrid, config: SearchConfig, at: list[int], targets=None) -> LearningCurve:
    """Run one search and test its models after each trial count in ``at``."""
    search = Search(simulator, grid, config)
    results = []
    for n in sorted(at):
        search.run(n - len(search.records))
        if len(search.records) < n and results:
            break
        results.append(assess_models(search, targets=targets))
    return LearningCurve(config, search, results)


def learning_curves(simulator, grid: ParameterGrid, configs, at: list[int], targets=None,
                    executor=None) -> list[LearningCurve]:
    """:func:`learning_curve` for each of ``configs``, in their order: one after another in this
    process, or side by side on ``executor`` (e.g. :func:`thesislib.evaluation.pool.process_pool`), each search in
    one worker with a copy of ``simulator`` and one BLAS thread (two workers with the default thread
    per core would share the cores and be no faster than one process). Searches are deterministic and
    their results do not depend on BLAS' thread count, so both give the same curves
    (``tests/informed/test_learning_curves.py``). Each returned search holds ``simulator`` itself again;
    its trial counters do not include the trials the workers ran."""
    configs = list(configs)
    if executor is None:
        return [learning_curve(simulator, grid, c, at, targets) for c in configs]
    run = functools.partial(_one_thread_curve, simulator, grid, at=at, targets=targets)
    curves = list(executor.map(run, configs))
    for curve in curves:
        curve.search.sim = simulator
    return curves


def _one_thread_curve(simulator, grid, config, at, targets):
    """:func:`learning_curve` in a worker, on one BLAS thread."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return learning_curve(simulator, grid, config, at, targets)


def first_useful_trial(curve: LearningCurve, max_error: float = 15.0, max_failed: int = 14) -> float:
    """First trial count whose models reach a mean test error below ``max_error`` cm with at
    most ``max_failed`` failed test cases (a "partly useful" model); NaN if never."""
    for r in curve.results:
        if r.n_failed <= max_failed and np.isfinite(r.mean) and r.mean < max_error:
            return float(r.trial)
    return float("nan")
