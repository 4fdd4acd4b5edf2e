import numpy as np
import pytest
import torch

from thesislib.manifold.jacobian import decoder_jacobian
from thesislib.qd.core.latent import LatentMutation, expected_step_ratio, latent_steps, measured_step_ratio
from thesislib.seeding import make_rng


class LinearAE:
    """theta = W z + b, z = W^+ (theta - b): a decoder whose Jacobian is W everywhere."""

    def __init__(self, W):
        self.W = torch.as_tensor(W, dtype=torch.float32)
        self.b = torch.linspace(-1, 1, self.W.shape[0])
        self.Wp = torch.linalg.pinv(self.W)

    def encode(self, theta):
        return (theta - self.b) @ self.Wp.T

    def decode(self, z):
        return z @ self.W.T + self.b


@pytest.fixture
def ae():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(40, 5)) * np.array([3.0, 1.0, 0.5, 0.2, 0.05])
    return LinearAE(W)


@pytest.mark.parametrize("scaling", ["pinv", "transpose"])
def test_decoded_step_size_matches_the_first_order_identity(ae, scaling):
    sigma, M = 0.01, 5
    parents = ae.decode(torch.zeros(1, M)).repeat(4000, 1).double().numpy()
    children = LatentMutation(ae, sigma, scaling)(parents, make_rng(0, "poms-test"))
    measured = np.mean(np.sum((children - parents) ** 2, axis=1)) / (sigma * M)
    expected = expected_step_ratio(decoder_jacobian(ae.decode, torch.zeros(1, M)), scaling)[0]
    s = np.linalg.svd(ae.W.numpy(), compute_uv=False)
    if scaling == "pinv":
        assert expected == 1.0
    else:
        assert expected == pytest.approx(np.sum(s**4) / M, rel=1e-4)
    assert measured == pytest.approx(expected, rel=0.08)


def test_pinv_steps_lie_in_the_tangent_space_and_clip_flat_directions(ae):
    J = decoder_jacobian(ae.decode, torch.zeros(3, 5))
    eps = torch.randn(3, 5)
    dz, clipped = latent_steps(J, 0.1, "pinv", eps, rcond=0.05)
    assert clipped == 3  # the 0.05-scaled column is below 5 % of the largest singular value in each
    dtheta = torch.einsum("bpm,bm->bp", J, dz)
    proj = ae.W @ torch.linalg.pinv(ae.W)
    torch.testing.assert_close(dtheta @ proj.T, dtheta, atol=1e-4, rtol=1e-4)


def test_no_jacobian_scaling_uses_the_latent_spread():
    eps = torch.ones(2, 3)
    dz, _ = latent_steps(None, 0.1, "none", eps, latent_std=[1.0, 2.0, 3.0])
    torch.testing.assert_close(dz, torch.tensor([[1.0, 2.0, 3.0]] * 2))


def test_bad_scaling_is_a_clear_error(ae):
    with pytest.raises(ValueError, match="scaling must be one of transpose, pinv, none"):
        LatentMutation(ae, 0.1, "inverse")
    with pytest.raises(ValueError, match="sigma must be positive"):
        latent_steps(torch.zeros(1, 2, 1), 0.0, "pinv", torch.zeros(1, 1))


def test_measured_step_ratio_on_a_linear_decoder(ae):
    parents = ae.decode(torch.randn(500, 5)).double().numpy()
    assert measured_step_ratio(ae, parents, 0.01, "pinv", make_rng(1, "m")) == pytest.approx(1.0, rel=0.05)
    s = np.linalg.svd(ae.W.numpy(), compute_uv=False)
    assert measured_step_ratio(ae, parents, 0.01, "transpose", make_rng(1, "m")) == pytest.approx(
        np.sum(s**4) / 5, rel=0.1)


@pytest.mark.parametrize("scaling", ["transpose", "pinv"])
def test_the_gram_route_gives_the_svd_routes_latent_covariance(scaling):
    """For the fully connected AE, PoMS samples dz from the eigen-decomposition of J^T J (never forming
    J); the covariance of dz equals the SVD route's (sigma J^T J, or sigma (J^T J)^-1)."""
    from thesislib.manifold import make_model, xavier_init
    from thesislib.manifold.jacobian import decoder_gram, decoder_jacobian
    from thesislib.policies import MLPSpec
    from thesislib.qd.core.latent import latent_steps, latent_steps_from_gram

    spec = MLPSpec(6, 2, hidden=(4,))
    ae = make_model("ae-fc", spec, latent=5, hidden=12)
    xavier_init(ae, torch.Generator().manual_seed(3))
    z = torch.randn(7, 5, generator=torch.Generator().manual_seed(4))
    J, G = decoder_jacobian(ae.decode, z).double(), decoder_gram(ae.decode, z)
    torch.testing.assert_close(G, J.transpose(1, 2) @ J, rtol=1e-5, atol=1e-6)  # J is float32

    def covariance(step):
        cols = [step(torch.eye(5, dtype=torch.float64)[k].expand(7, 5)) for k in range(5)]
        return sum(c[:, :, None] * c[:, None, :] for c in cols)

    via_svd = covariance(lambda e: latent_steps(J, 0.3, scaling, e)[0])
    via_gram = covariance(lambda e: latent_steps_from_gram(G, 0.3, scaling, e)[0])
    torch.testing.assert_close(via_gram, via_svd, rtol=1e-4, atol=1e-6)
    expected = 0.3 * (J.transpose(1, 2) @ J if scaling == "transpose" else torch.linalg.inv(J.transpose(1, 2) @ J))
    torch.testing.assert_close(via_gram, expected, rtol=1e-4, atol=1e-6)
    assert decoder_gram(lambda zz: zz @ torch.ones(5, 3), z) is None  # other decoders: the Jacobian route


def test_the_matching_factor_is_the_same_on_both_routes():
    from thesislib.manifold import make_model, xavier_init
    from thesislib.policies import MLPSpec
    from thesislib.qd.core.latent import decoder_matching_factor, matching_factor

    ae = make_model("ae-fc", MLPSpec(6, 2, hidden=(4,)), latent=5, hidden=12)
    xavier_init(ae, torch.Generator().manual_seed(5))
    z = torch.randn(9, 5, generator=torch.Generator().manual_seed(6))
    assert decoder_matching_factor(ae.decode, z) == pytest.approx(matching_factor(decoder_jacobian(ae.decode, z)),
                                                                  rel=1e-4)


@pytest.mark.long  # seconds: out of make test-fast
def test_the_measured_matching_factor_is_the_first_order_one_on_a_linear_decoder(ae):
    """On a linear decoder the decoded step is the first-order one, so both factors must agree once
    each parent's mean step is averaged over enough draws for the median to be the mean."""
    from thesislib.qd.core.latent import matching_factor, measured_matching_factor

    parents = ae.decode(torch.randn(300, 5, generator=torch.Generator().manual_seed(1))).double().numpy()
    k = measured_matching_factor(ae, parents, 0.01, make_rng(2, "match"), repeats=200)
    k1 = matching_factor(decoder_jacobian(ae.decode, torch.zeros(1, 5)))  # the same J everywhere
    assert k == pytest.approx(k1, rel=0.05)


def test_the_measured_matching_factor_matches_the_decoded_steps_of_a_curved_decoder():
    """An untrained fully connected AE with a flat latent direction: pinv at k sigma makes decoded
    steps whose median squared size equals eq. 5.7's at sigma, on fresh draws."""
    from thesislib.manifold import make_model, xavier_init
    from thesislib.policies import MLPSpec
    from thesislib.qd.core.latent import LatentMutation, measured_matching_factor

    ae = make_model("ae-fc", MLPSpec(6, 2, hidden=(4,)), latent=5, hidden=12)
    xavier_init(ae, torch.Generator().manual_seed(7))
    with torch.no_grad():
        ae.decoder[0].weight[:, 4] *= 1e-3  # a latent direction the decoder barely uses
    parents = make_rng(3, "parents").uniform(-1, 1, (200, ae.decode(torch.zeros(1, 5)).shape[1]))
    sigma = 0.05
    k = measured_matching_factor(ae, parents, sigma, make_rng(4, "match"))
    with torch.no_grad():
        base = ae.decode(ae.encode(torch.as_tensor(parents, dtype=torch.float32))).double().numpy()

    def median_step(mutation):
        rng = make_rng(5, "fresh")
        return float(np.median(np.mean([np.sum((mutation(parents, rng) - base) ** 2, axis=1) for _ in range(8)],
                                       axis=0)))

    target = median_step(LatentMutation(ae, sigma, "transpose"))
    assert median_step(LatentMutation(ae, k * sigma, "pinv")) == pytest.approx(target, rel=0.15)
    assert not median_step(LatentMutation(ae, 4 * k * sigma, "pinv")) == pytest.approx(target, rel=0.15)
    assert not median_step(LatentMutation(ae, k * sigma / 4, "pinv")) == pytest.approx(target, rel=0.15)
    with pytest.raises(ValueError, match="sigma must be positive; got nan"):
        measured_matching_factor(ae, parents, float("nan"), make_rng(4, "match"))


def test_every_parent_of_a_linear_decoder_has_the_same_measured_step(ae):
    """measured_steps gives each parent's mean step: on a linear decoder they all estimate the same
    value (1 for pinv), so with many draws their median is 1 too."""
    from thesislib.qd.core.latent import measured_steps

    parents = ae.decode(torch.randn(50, 5)).double().numpy()
    steps = measured_steps(ae, parents, 0.01, "pinv", make_rng(1, "m"), repeats=400)
    assert steps.shape == (50,)
    assert np.median(steps) == pytest.approx(1.0, rel=0.05) and steps.min() > 0.8 and steps.max() < 1.2
