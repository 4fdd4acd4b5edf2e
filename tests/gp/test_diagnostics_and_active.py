import math

import numpy as np
import pytest

from thesislib.gp import make_kernel
from thesislib.gp.active import max_variance_design, mean_posterior_std, random_design
from thesislib.gp.diagnostics import count_upcrossings, nearest_distance, rice_upcrossing_rate
from thesislib.seeding import make_rng


def test_count_upcrossings_on_hand_made_paths():
    paths = np.array([[-1, 1, -1, 1, 1], [1, 1, 1, 1, 1], [0, -1, 0, -1, 2]], dtype=float)
    np.testing.assert_array_equal(count_upcrossings(paths), [2, 0, 2])
    np.testing.assert_array_equal(count_upcrossings(paths, level=1.5), [0, 0, 1])


def test_rice_rates():
    assert rice_upcrossing_rate(make_kernel("se", sigma_l=0.1)) == pytest.approx(1 / (2 * math.pi * 0.1))
    assert rice_upcrossing_rate(make_kernel("rq", sigma_l=0.1, alpha=0.3)) == pytest.approx(1 / (2 * math.pi * 0.1))
    assert rice_upcrossing_rate(make_kernel("matern32", sigma_l=1.0)) == pytest.approx(math.sqrt(3) / (2 * math.pi))
    with pytest.raises(ValueError, match="not differentiable"):
        rice_upcrossing_rate(make_kernel("matern12"))


def test_nearest_distance():
    d = nearest_distance(np.array([[0.0, 0.0], [3.0, 4.0]]), np.array([[0.0, 1.0], [3.0, 0.0]]))
    np.testing.assert_allclose(d, [1.0, 4.0])
    assert np.isinf(nearest_distance(np.zeros((2, 1)), np.zeros((0, 1)))).all()


def _grid(res=8):
    g = np.linspace(0, 1, res)
    return np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)


def test_max_variance_design_never_revisits_and_is_reproducible():
    grid = _grid()
    kernel = make_kernel("se", sigma_l=0.3)
    a = max_variance_design(kernel, grid, 30, make_rng(1, "design"))
    b = max_variance_design(kernel, grid, 30, make_rng(1, "design"))
    np.testing.assert_array_equal(a, b)
    assert len(set(a.tolist())) == 30


def test_max_variance_picks_the_far_corner_after_a_corner():
    grid = _grid()
    order = max_variance_design(make_kernel("se", sigma_l=0.3), grid, 2, make_rng(0, "d"), start=[0])
    np.testing.assert_allclose(grid[order[1]], [1.0, 1.0])


def test_uncertainty_design_beats_random_on_average():
    grid = _grid(12)
    kernel = make_kernel("se", sigma_l=0.2)
    informed = mean_posterior_std(kernel, grid, max_variance_design(kernel, grid, 30, make_rng(0, "u")))
    randoms = [mean_posterior_std(kernel, grid, random_design(grid, 30, make_rng(0, "r", str(s))))[-1]
               for s in range(5)]
    assert informed[0] == pytest.approx(1.0)
    assert informed[-1] < np.median(randoms)


def test_random_design_is_distinct_and_keeps_the_start():
    order = random_design(_grid(), 20, make_rng(3, "r"), start=[5, 7])
    assert order[:2].tolist() == [5, 7]
    assert len(set(order.tolist())) == 20


def test_design_bad_inputs():
    kernel = make_kernel("se")
    with pytest.raises(ValueError, match="empty"):
        max_variance_design(kernel, np.zeros((0, 2)), 1, make_rng(0, "x"))
    with pytest.raises(ValueError, match="n_points must be in"):
        random_design(_grid(2), 5, make_rng(0, "x"))
    with pytest.raises(ValueError, match="start"):
        random_design(_grid(2), 2, make_rng(0, "x"), start=[9])
