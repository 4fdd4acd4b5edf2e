import math

import numpy as np
import pytest
import torch

from thesislib.gp import (
    KERNELS,
    Matern,
    Periodic,
    RationalQuadratic,
    SquaredExponential,
    make_kernel,
    squared_distances,
)
from thesislib.gp.reference import to_gpytorch
from thesislib.seeding import make_rng

HYPER = {"sigma_f": 1.3, "sigma_l": 0.37}


def _points(seed, n, dim):
    return make_rng(seed, "kernel-test", str(n), str(dim)).uniform(-1.0, 1.0, (n, dim))


def _gpytorch_matrix(kernel, A, B):
    with torch.no_grad():
        return to_gpytorch(kernel, A.shape[1])(torch.as_tensor(A), torch.as_tensor(B)).to_dense().numpy()


@pytest.mark.parametrize("name", sorted(KERNELS))
@pytest.mark.parametrize("dim", [1, 2, 4])
def test_kernel_matrices_are_symmetric_positive_semidefinite(name, dim):
    X = _points(0, 60, dim)
    K = make_kernel(name, **HYPER)(X)
    np.testing.assert_allclose(K, K.T, atol=1e-14)
    assert np.linalg.eigvalsh(K).min() > -1e-9 * K.shape[0]


@pytest.mark.parametrize("name", sorted(KERNELS))
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_kernels_equal_gpytorch(name, dim):
    A, B = _points(1, 25, dim), _points(2, 17, dim)
    kernel = make_kernel(name, **HYPER)
    np.testing.assert_allclose(kernel(A, B), _gpytorch_matrix(kernel, A, B), atol=1e-6, rtol=0)


def test_composite_kernels_equal_gpytorch():
    A, B = _points(3, 20, 2), _points(4, 11, 2)
    kernel = 0.5 * make_kernel("se", sigma_l=0.3) + make_kernel("matern32", sigma_l=0.8) * make_kernel("rq", alpha=2.0)
    np.testing.assert_allclose(kernel(A, B), _gpytorch_matrix(kernel, A, B), atol=1e-6, rtol=0)
    np.testing.assert_allclose(kernel.diag(A), np.diag(kernel(A)), atol=1e-14)


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_diag_equals_the_matrix_diagonal(name):
    X = _points(5, 30, 3)
    kernel = make_kernel(name, **HYPER)
    np.testing.assert_allclose(kernel.diag(X), np.diag(kernel(X)), atol=1e-14)


def test_known_values_at_one_lengthscale():
    x0, x1 = np.array([[0.0]]), np.array([[0.5]])  # d = sigma_l
    sf2 = 2.0**2
    assert SquaredExponential(2.0, 0.5)(x0, x1)[0, 0] == pytest.approx(sf2 * math.exp(-0.5))
    r = math.sqrt(5.0)
    assert Matern(2.0, 0.5, nu=2.5)(x0, x1)[0, 0] == pytest.approx(sf2 * (1 + r + r * r / 3) * math.exp(-r))
    r = math.sqrt(3.0)
    assert Matern(2.0, 0.5, nu=1.5)(x0, x1)[0, 0] == pytest.approx(sf2 * (1 + r) * math.exp(-r))
    assert Matern(2.0, 0.5, nu=0.5)(x0, x1)[0, 0] == pytest.approx(sf2 * math.exp(-1.0))
    assert RationalQuadratic(2.0, 0.5, alpha=3.0)(x0, x1)[0, 0] == pytest.approx(sf2 * (1 + 1 / 6) ** -3)


def test_rq_tends_to_se_and_alpha_none_is_half_the_dimension():
    X = _points(6, 40, 1)
    se = SquaredExponential(1.0, 0.3)(X)
    assert np.abs(RationalQuadratic(1.0, 0.3, alpha=1e6)(X) - se).max() < 1e-5
    X3 = _points(7, 10, 3)
    np.testing.assert_allclose(RationalQuadratic(1.0, 0.3)(X3), RationalQuadratic(1.0, 0.3, alpha=1.5)(X3))


def test_periodic_repeats_with_its_period():
    kernel = Periodic(1.0, 0.7, period=0.25)
    K = kernel(np.array([[0.1]]), np.array([[0.1], [0.35], [0.6], [1.1]]))
    np.testing.assert_allclose(K, 1.0, atol=1e-12)


def test_original_code_convention_is_squared():
    kernel = SquaredExponential.from_original_code(lenscale=0.01, kernel_sigma=4.0)
    assert kernel.sigma_l == pytest.approx(0.1)
    assert kernel.sigma_f == pytest.approx(2.0)
    # code: k = sigma * exp(-0.5 d^2 / lenscale)
    d = 0.07
    assert kernel(np.array([[0.0]]), np.array([[d]]))[0, 0] == pytest.approx(4.0 * math.exp(-0.5 * d * d / 0.01))


def test_unknown_kernel_lists_the_allowed_names():
    with pytest.raises(ValueError, match="allowed kernels: se, matern12, matern32, matern52, rq, periodic"):
        make_kernel("gaussian")


@pytest.mark.parametrize(
    "name, kwargs, field",
    [
        ("se", {"sigma_l": -1.0}, "sigma_l"),
        ("se", {"sigma_f": 0.0}, "sigma_f"),
        ("rq", {"alpha": float("nan")}, "alpha"),
        ("periodic", {"period": -2}, "period"),
        ("se", {"sigma_l": "wide"}, "sigma_l"),
        ("se", {"alpha": 1.0}, "alpha"),
    ],
)
def test_bad_hyperparameters_name_the_field(name, kwargs, field):
    with pytest.raises((ValueError, TypeError), match=field):
        make_kernel(name, **kwargs)


def test_bad_nu_and_bad_shapes():
    with pytest.raises(ValueError, match="nu must be one of 0.5, 1.5, 2.5"):
        Matern(nu=2.0)
    kernel = SquaredExponential()
    with pytest.raises(ValueError, match="same number of columns"):
        kernel(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"shape \(n, D\)"):
        kernel(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="NaN"):
        kernel(np.array([0.0, np.nan]))
    with pytest.raises(TypeError):
        kernel + 1.0


def test_euclidean_periodic_variant_is_not_a_valid_kernel_beyond_one_dimension():
    # The thesis' literal eq. 2.18d (sin^2 of the Euclidean distance) agrees with the
    # default in 1-D but has negative eigenvalues in 2-D: the reason for the default.
    X1 = _points(8, 40, 1)
    np.testing.assert_allclose(
        Periodic(1.0, 0.5, 0.4, distance="euclidean")(X1), Periodic(1.0, 0.5, 0.4)(X1), atol=1e-14
    )
    X2 = _points(9, 60, 2)
    assert np.linalg.eigvalsh(Periodic(1.3, 0.37, 1.0, distance="euclidean")(X2)).min() < -1e-3
    with pytest.raises(ValueError, match="distance must be one of"):
        Periodic(distance="manhattan")


def test_squared_distances_exact_and_expanded_paths_agree():
    low = _points(10, 30, 3)
    d2 = squared_distances(low, low)
    assert np.all(np.diag(d2) == 0.0)
    np.testing.assert_allclose(d2, ((low[:, None] - low[None]) ** 2).sum(-1), atol=1e-15)
    high = _points(11, 30, 40)
    d2 = squared_distances(high, high)
    assert np.all(np.diag(d2) == 0.0) and d2.min() >= 0.0
    np.testing.assert_allclose(d2, ((high[:, None] - high[None]) ** 2).sum(-1), atol=1e-12)
