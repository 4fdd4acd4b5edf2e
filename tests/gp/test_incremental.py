import numpy as np
import pytest

from thesislib.gp import ExactGP, make_kernel
from thesislib.gp.incremental import IncrementalGP
from thesislib.seeding import make_rng


def _grid(res=25):
    g = np.linspace(-1, 1, res)
    return np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)


@pytest.mark.parametrize("name", ["se", "matern52", "rq"])
def test_rank_one_updates_equal_a_recompute_and_a_direct_fit(name):
    grid = _grid()
    kernel = make_kernel(name, sigma_l=0.3)
    gp = IncrementalGP(kernel, grid, n_outputs=2, noise=1e-6)
    rng = make_rng(0, "incremental", name)
    idx = rng.choice(len(grid), 40, replace=False)
    Y = rng.normal(size=(40, 2))
    for i, j in enumerate(idx):  # 40 adds also exercise the capacity growth (16 -> 32 -> 64)
        gp.add(grid[j], Y[i])
    mean, var = gp.mean.copy(), gp.var.copy()
    gp.recompute()
    np.testing.assert_allclose(mean, gp.mean, atol=1e-8)
    np.testing.assert_allclose(var, gp.var, atol=1e-8)
    direct = ExactGP(kernel, noise=1e-6).fit(grid[idx], Y[:, 1]).predict(grid)
    np.testing.assert_allclose(mean[:, 1], direct.mean, atol=1e-8)
    np.testing.assert_allclose(var, direct.var, atol=1e-8)
    qm, qv = gp.predict(grid[:7] + 0.01)
    ref = ExactGP(kernel, noise=1e-6).fit(grid[idx], Y[:, 0]).predict(grid[:7] + 0.01)
    np.testing.assert_allclose(qm[:, 0], ref.mean, atol=1e-8)
    np.testing.assert_allclose(qv, ref.var, atol=1e-8)


def test_variance_never_grows_and_starts_at_the_prior():
    grid = _grid(10)
    gp = IncrementalGP(make_kernel("se", sigma_f=2.0, sigma_l=0.4), grid, n_outputs=0)
    np.testing.assert_allclose(gp.var, 4.0)
    previous = gp.var.copy()
    for j in (3, 50, 77, 3):
        gp.add(grid[j])
        assert np.all(gp.var <= previous + 1e-12)
        previous = gp.var.copy()


def test_a_repeated_point_without_noise_is_floored_and_counted():
    grid = _grid(5)
    gp = IncrementalGP(make_kernel("se", sigma_l=0.5), grid, n_outputs=1, noise=0.0)
    gp.add(grid[3], (1.0,))
    gp.add(grid[3], (1.0,))
    assert gp.cholesky_retries == 1
    assert np.all(np.isfinite(gp.mean)) and np.all(np.isfinite(gp.var))


def test_bad_inputs():
    grid = _grid(5)
    gp = IncrementalGP(make_kernel("se"), grid, n_outputs=2)
    with pytest.raises(ValueError, match="x must have 2 values"):
        gp.add([0.0, 0.0, 0.0], (1.0, 2.0))
    with pytest.raises(ValueError, match="y must have 2 values"):
        gp.add([0.0, 0.0], (1.0,))
    with pytest.raises(ValueError, match="NaN"):
        gp.add([np.nan, 0.0], (1.0, 2.0))
    with pytest.raises(ValueError, match="empty"):
        IncrementalGP(make_kernel("se"), np.zeros((0, 2)))
