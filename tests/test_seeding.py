import numpy as np
import pytest

from thesislib.seeding import make_rng, seed_sequence, torch_generator


def test_same_seed_and_names_give_the_same_stream():
    """Pinned values (two calls of one function would agree even if the stream moved)."""
    a = make_rng(7, "sampler", "se").standard_normal(3)
    assert a.tolist() == [-0.1068184642498134, 0.8639815066072756, -1.4858809049705708]
    np.testing.assert_array_equal(a, make_rng(7, "sampler", "se").standard_normal(3))


def test_names_and_seeds_separate_streams():
    base = make_rng(7, "sampler").standard_normal(5)
    assert not np.allclose(base, make_rng(7, "tie-break").standard_normal(5))
    assert not np.allclose(base, make_rng(8, "sampler").standard_normal(5))


def test_stream_is_pinned_and_the_same_in_another_process_with_another_hash_seed():
    """CRC-32 of the names, not Python's salted hash(): these values must never change (every recorded
    digest of the book derives from them), and a process with another PYTHONHASHSEED gives them too."""
    import subprocess
    import sys

    assert seed_sequence(0, "a").entropy == [0, 3904355907]
    assert seed_sequence(3, "x", "y").entropy == [3, 2363233923, 4225443349]
    assert seed_sequence(0, "a").generate_state(2).tolist() == [2598482685, 560133094]
    assert int(make_rng(0, "a").integers(0, 2**31)) == 39513258
    code = "from thesislib.seeding import make_rng; print(int(make_rng(0, 'a').integers(0, 2**31)))"
    for hash_seed in ("0", "123"):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                             env={"PYTHONHASHSEED": hash_seed, "PATH": "/usr/bin:/bin"}).stdout
        assert out.strip() == "39513258"


def test_torch_generator_is_reproducible():
    import torch

    g = torch_generator(1, "ae")
    assert g.initial_seed() == 7247206622314195496  # pinned: every autoencoder's initial weights derive from it
    x = torch.randn(3, generator=g)
    assert x.tolist() == [-0.7180171012878418, 0.2736479341983795, 0.7561922073364258]
    assert torch.equal(x, torch.randn(3, generator=torch_generator(1, "ae")))


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True])
def test_bad_seed_is_a_clear_error(bad):
    with pytest.raises((TypeError, ValueError), match="run_seed"):
        make_rng(bad, "x")
