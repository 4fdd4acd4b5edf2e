import numpy as np
import pytest

from thesislib.seeding import make_rng, seed_sequence, torch_generator


def test_same_seed_and_names_give_the_same_stream():
    a = make_rng(7, "sampler", "se").standard_normal(5)
    b = make_rng(7, "sampler", "se").standard_normal(5)
    np.testing.assert_array_equal(a, b)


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

    x = torch.randn(3, generator=torch_generator(1, "ae"))
    y = torch.randn(3, generator=torch_generator(1, "ae"))
    assert torch.equal(x, y)


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True])
def test_bad_seed_is_a_clear_error(bad):
    with pytest.raises((TypeError, ValueError), match="run_seed"):
        make_rng(bad, "x")
