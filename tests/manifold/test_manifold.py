import numpy as np
import pytest
import torch

from thesislib.manifold import (
    MODELS,
    TrainConfig,
    decoder_jacobian,
    decoder_jacobian_loop,
    decoder_jacobian_vmap,
    latent_grid,
    make_model,
    train,
    transformation,
)
from thesislib.policies import MLPSpec

SPEC = MLPSpec(6, 2, hidden=(4,))  # (7*4) + (5*2) = 38 parameters


@pytest.mark.parametrize("name", [m for m in MODELS if m != "pca"])
def test_models_encode_decode_and_train(name):
    torch.manual_seed(0)
    X = np.random.default_rng(0).normal(size=(40, SPEC.n_params)).astype(np.float32)
    model = make_model(name, SPEC, latent=3, hidden=16)
    z = model.encode(torch.from_numpy(X))
    assert z.shape == (40, 3) and model.decode(z).shape == (40, SPEC.n_params)
    hist = train(model, X, TrainConfig(lr=1e-2, max_epochs=15, min_epochs=5, window=5))
    assert hist.epochs >= 5 and len(hist.test) == hist.epochs
    assert hist.train[-1] < hist.train[0]


@pytest.mark.parametrize("name", ["ae-fc", "ae-cnn", "vae"])
def test_batched_jacobian_matches_the_per_output_loop(name):
    torch.manual_seed(1)
    model = make_model(name, SPEC, latent=3, hidden=16)
    Z = torch.randn(5, 3)
    J = decoder_jacobian(model.decode, Z)
    assert J.shape == (5, SPEC.n_params, 3)
    np.testing.assert_allclose(J.detach().numpy(), decoder_jacobian_loop(model.decode, Z).numpy(), atol=1e-5)
    np.testing.assert_allclose(decoder_jacobian_vmap(model.decode, Z).detach().numpy(), J.detach().numpy(), atol=1e-5)


def test_transformation_of_a_linear_decoder_is_the_squared_spectral_norm():
    W = torch.randn(20, 4)
    decode = lambda z: z @ W.T  # noqa: E731
    J = decoder_jacobian(decode, torch.randn(3, 4))
    expected = float(torch.linalg.matrix_norm(W, ord=2) ** 2)
    np.testing.assert_allclose(transformation(J), expected, rtol=1e-5)


def test_pca_is_a_linear_autoencoder():
    X = np.random.default_rng(2).normal(size=(30, 8)) @ np.random.default_rng(3).normal(size=(8, 38))
    pca = make_model("pca", SPEC, latent=8).fit(X)
    x = torch.as_tensor(X)  # float64 in, float64 out
    np.testing.assert_allclose(pca(x).numpy(), X, atol=1e-8)
    # a torch module like the autoencoders: its Jacobian is the component matrix, its state a state_dict
    J = decoder_jacobian(pca.decode, pca.encode(x[:3]).float())
    np.testing.assert_allclose(J[0].numpy(), pca.components.float().numpy(), atol=1e-6)
    again = make_model("pca", SPEC, latent=8)
    again.load_state_dict(pca.state_dict())
    assert torch.equal(again(x), pca(x))
    with pytest.raises(ValueError, match="exceeds"):
        make_model("pca", SPEC, latent=31).fit(X)


def test_torch_global_generator_is_left_alone():
    """Model initialisation and training draw from torch's global generator only inside a scope that
    restores it (thesislib.seeding.torch_scope): a caller's torch.rand sequence is unchanged."""
    from thesislib.qd import RunConfig, make_run

    vae = make_model("vae", SPEC, latent=4, hidden=8)  # (built by the test itself: nn.Linear's own draws)
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    cfg = RunConfig(env="striker2d", latent=4, hidden=16, n_init=16, batch_size=8, iterations_per_loop=1,
                    train=TrainConfig(lr=1e-3, max_epochs=3, min_epochs=2, window=2))
    make_run(cfg).run_loops(1)
    train(vae, np.zeros((8, SPEC.n_params)), TrainConfig(max_epochs=2))  # draws its sampling noise
    assert torch.equal(torch.rand(3), expected)


def test_training_options_are_checked():
    with pytest.raises(ValueError, match="window must be an integer of at least 2"):
        TrainConfig(window=1)
    with pytest.raises(ValueError, match="test_fraction must be in"):
        TrainConfig(test_fraction=1.0)
    with pytest.raises(ValueError, match="lr must be positive"):
        TrainConfig(lr=0)


def test_latent_grid_spans_the_two_main_directions():
    Z = np.random.default_rng(4).normal(size=(100, 5)) * np.array([5.0, 2.0, 0.1, 0.1, 0.1])
    pts, u, v = latent_grid(Z, n=7)
    assert pts.shape == (49, 5) and u.size == v.size == 7
    assert np.ptp(u) > np.ptp(v)


def test_bad_model_names_and_latent_sizes():
    with pytest.raises(ValueError, match="allowed models: ae-fc"):
        make_model("transformer", SPEC, 3)
    with pytest.raises(ValueError, match=r"latent size must be in \[1, 38\)"):
        make_model("ae-fc", SPEC, 38)
