import numpy as np
import pytest

from thesislib.gp import CholeskyError, ExactGP, make_kernel, robust_cholesky, sample_posterior, sample_prior
from thesislib.gp.reference import gpytorch_posterior
from thesislib.seeding import make_rng


def _data(seed=0, n=12, m=40, dim=2):
    rng = make_rng(seed, "posterior-test")
    X = rng.uniform(0, 1, (n, dim))
    y = np.sin(3 * X).sum(axis=1) + 0.1 * rng.standard_normal(n)
    Xs = rng.uniform(-0.2, 1.2, (m, dim))
    return X, y, Xs


@pytest.mark.parametrize("name", ["se", "matern52", "rq", "matern12"])
@pytest.mark.parametrize("noise", [1e-8, 1e-2])
def test_posterior_equals_a_direct_solve(name, noise):
    X, y, Xs = _data()
    kernel = make_kernel(name, sigma_f=1.4, sigma_l=0.3)
    post = ExactGP(kernel, noise=noise).fit(X, y).predict(Xs, full_cov=True)
    A = kernel(X) + noise * np.eye(len(X))
    Ks = kernel(X, Xs)
    mean = Ks.T @ np.linalg.solve(A, y)
    cov = kernel(Xs) - Ks.T @ np.linalg.solve(A, Ks)
    np.testing.assert_allclose(post.mean, mean, atol=1e-8)
    np.testing.assert_allclose(post.cov, cov, atol=1e-8)
    np.testing.assert_allclose(post.var, np.clip(np.diag(cov), 0, None), atol=1e-8)


@pytest.mark.parametrize("name", ["se", "matern32", "rq"])
def test_posterior_equals_gpytorch(name):
    X, y, Xs = _data(seed=1, dim=3)
    kernel = make_kernel(name, sigma_l=0.5)
    ours = ExactGP(kernel, noise=1e-3).fit(X, y).predict(Xs)
    mean, var = gpytorch_posterior(kernel, X, y, Xs, noise=1e-3)
    np.testing.assert_allclose(ours.mean, mean, atol=1e-6)
    np.testing.assert_allclose(ours.var, var, atol=1e-6)


def test_no_data_gives_the_prior():
    kernel = make_kernel("se", sigma_f=2.0)
    post = ExactGP(kernel).fit(np.zeros((0, 2)), np.zeros(0)).predict(np.ones((5, 2)))
    np.testing.assert_array_equal(post.mean, 0.0)
    np.testing.assert_allclose(post.var, 4.0)


def test_variance_shrinks_near_data_and_ignores_the_targets():
    X, y, Xs = _data(seed=2, dim=1)
    kernel = make_kernel("se", sigma_l=0.2)
    gp = ExactGP(kernel, noise=1e-6)
    var_a = gp.fit(X, y).predict(Xs).var
    var_b = gp.fit(X, -5 * y + 3).predict(Xs).var
    np.testing.assert_allclose(var_a, var_b, atol=1e-12)
    assert np.all(var_a <= kernel.diag(Xs) + 1e-12)
    at_data = gp.predict(X).var
    assert at_data.max() < 1e-5


def test_duplicate_inputs_without_noise_are_rescued_by_jitter_and_counted():
    X = np.array([[0.0], [0.5], [0.5], [1.0]])
    gp = ExactGP(make_kernel("se", sigma_l=1.0), noise=0.0).fit(X, np.array([0.0, 1.0, 1.0, 0.0]))
    assert gp.cholesky_retries >= 1
    assert gp.jitter > 0
    assert np.all(np.isfinite(gp.predict(np.linspace(0, 1, 9)).mean))


def test_indefinite_or_nan_matrix_raises_a_clear_error():
    with pytest.raises(CholeskyError, match="not positive definite"):
        robust_cholesky(np.array([[1.0, 2.0], [2.0, 1.0]]), max_tries=3)
    with pytest.raises(CholeskyError, match="NaN"):
        robust_cholesky(np.array([[1.0, np.nan], [np.nan, 1.0]]))


def test_bad_inputs_are_clear_errors():
    gp = ExactGP(make_kernel("se"))
    with pytest.raises(ValueError, match="one value per row"):
        gp.fit(np.zeros((3, 1)), np.zeros(2))
    with pytest.raises(ValueError, match="noise"):
        ExactGP(make_kernel("se"), noise=-1.0)
    with pytest.raises(TypeError, match="Kernel"):
        ExactGP("se")
    gp.fit(np.zeros((2, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="2 columns"):
        gp.predict(np.zeros((1, 3)))


def test_prior_samples_have_the_kernel_covariance():
    kernel = make_kernel("matern52", sigma_f=1.5, sigma_l=0.4)
    x = np.linspace(0, 1, 6)
    samples = sample_prior(kernel, x, 20000, make_rng(0, "prior-samples"))
    assert samples.shape == (20000, 6)
    np.testing.assert_allclose(np.cov(samples.T), kernel(x), atol=0.08)


def test_posterior_samples_match_the_posterior():
    X, y, Xs = _data(seed=3, n=5, m=4, dim=1)
    gp = ExactGP(make_kernel("se", sigma_l=0.3), noise=1e-2).fit(X, y)
    samples = sample_posterior(gp, Xs, 20000, make_rng(0, "posterior-samples"))
    post = gp.predict(Xs)
    np.testing.assert_allclose(samples.mean(axis=0), post.mean, atol=0.05)
    np.testing.assert_allclose(samples.var(axis=0), post.var, atol=0.05)


@pytest.mark.long  # seconds: out of make test-fast
def test_the_gpytorch_cross_check_runs_under_the_pins():
    """Chapter 2 loads torch only through gpytorch: the cross-check turns oneDNN off like the rest of
    the library, so its claims file records no problem (a book built before said "torch's oneDNN is on")."""
    import subprocess
    import sys

    code = ("import thesislib, numpy as np; from thesislib import dispatch; "
            "from thesislib.gp.kernels import SquaredExponential; "
            "from thesislib.gp.reference import gpytorch_posterior; "
            "X = np.linspace(0, 1, 5)[:, None]; "
            "gpytorch_posterior(SquaredExponential(0.3), X, np.sin(X[:, 0]), X, 1e-4); "
            "print(dispatch.problems())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "oneDNN" not in out.stdout, out.stdout
