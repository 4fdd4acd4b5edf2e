"""Chapter 3's learning curves side by side on a process pool equal the serial ones, bit for bit."""

import pickle

import numpy as np
import pytest

from thesislib.envs import PuckProperties, StrikerOneShot
from thesislib.evaluation.pool import process_pool
from thesislib.informed import ParameterGrid, SearchConfig
from thesislib.informed.experiment import learning_curves


def test_a_pickled_striker_is_the_same_simulator():
    sim = StrikerOneShot(2, puck=PuckProperties(friction=0.3), outcome="rest", max_rest_time=5.0)
    sim.run_trial([0.3, -0.4])
    copy = pickle.loads(pickle.dumps(sim))
    assert (copy.n_links, copy.puck, copy.outcome, copy.max_rest_time) == (2, sim.puck, "rest", 5.0)
    assert copy.trials_run == sim.trials_run == 1
    for d in ([0.3, -0.4], [-0.8, 1.2]):
        a, b = sim.run_trial(d), copy.run_trial(d)
        assert (a.success, a.angle, a.distance) == (b.success, b.angle, b.distance)


def _same(a, b):
    assert a.config == b.config
    assert a.search.records == b.search.records
    np.testing.assert_array_equal(a.search.angle_model(), b.search.angle_model())
    np.testing.assert_array_equal(a.search.distance_model(), b.search.distance_model())
    np.testing.assert_array_equal(a.search.scores(), b.search.scores())
    assert len(a.results) == len(b.results)
    for x, y in zip(a.results, b.results):
        assert x.trial == y.trial
        np.testing.assert_array_equal(x.errors, y.errors)
        np.testing.assert_array_equal(x.failed, y.failed)


@pytest.mark.slow
def test_learning_curves_on_a_pool_equal_the_serial_ones():
    # the book's 150 x 150 grid: large enough for BLAS to split its work over threads in this process
    # (the workers run on one thread each)
    sim, grid = StrikerOneShot(2), ParameterGrid.for_striker(2, 150)
    configs = [SearchConfig(method=m, kernel=k, sigma_l2=0.01, pidf_cov=5.0, seed=s)
               for m, k, s in (("informed", "se", 0), ("random", "se", 1), ("uidf", "rq", 0), ("bo", "se", 2))]
    at = [4, 12]
    serial = learning_curves(sim, grid, configs, at)
    with process_pool(2) as pool:
        pooled = learning_curves(sim, grid, configs, at, executor=pool)
    for a, b in zip(serial, pooled):
        _same(a, b)
    assert all(c.search.sim is sim for c in pooled)  # the caller's simulator, for what the notebook does next
