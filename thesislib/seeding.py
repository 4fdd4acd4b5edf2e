"""One random generator per object, derived from a run seed.

Nothing in :mod:`thesislib` changes global random state. An experiment has one
integer *run seed*; every stochastic object (a search loop, a sampler, a
tie-break) gets its own generator derived from that seed and a stable name, so
adding a new random consumer never shifts the numbers another one draws::

    rng = make_rng(run_seed, "prior-samples", "matern52")

Two torch routines draw only from torch's global generator: ``nn.Linear``'s default
initialisation and ``randn_like`` (the VAE's sampling noise). They run inside
:func:`torch_scope`, which seeds that generator from the run seed and restores the
caller's state on exit, so the caller never sees it move.
"""

from __future__ import annotations

import contextlib
import zlib

import numpy as np


def _check_seed(run_seed: int) -> int:
    if isinstance(run_seed, bool) or not isinstance(run_seed, (int, np.integer)):
        raise TypeError(f"run_seed must be a non-negative integer; got {run_seed!r}")
    if run_seed < 0:
        raise ValueError(f"run_seed must be a non-negative integer; got {run_seed}")
    return int(run_seed)


def seed_sequence(run_seed: int, *names: str) -> np.random.SeedSequence:
    """A :class:`numpy.random.SeedSequence` for ``names`` under ``run_seed``.

    The names are hashed with CRC-32, which is stable across Python processes
    (unlike :func:`hash`), so the same seed and names give the same stream on
    every machine.
    """
    entropy = [_check_seed(run_seed)] + [zlib.crc32(str(n).encode("utf-8")) for n in names]
    return np.random.SeedSequence(entropy)


def make_rng(run_seed: int, *names: str) -> np.random.Generator:
    """A fresh :class:`numpy.random.Generator` owned by one object."""
    return np.random.default_rng(seed_sequence(run_seed, *names))


def torch_generator(run_seed: int, *names: str):
    """A CPU :class:`torch.Generator` seeded like :func:`make_rng`."""
    import torch

    seed = int(seed_sequence(run_seed, *names).generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
    gen = torch.Generator(device="cpu")
    gen.manual_seed(seed)
    return gen


@contextlib.contextmanager
def torch_scope(run_seed: int, *names: str):
    """Run a block with torch's global CPU generator seeded like :func:`make_rng`, then restore it.

    For torch code that has no ``generator`` argument (layer initialisation, ``randn_like``).
    """
    with seeded_torch(int(seed_sequence(run_seed, *names).generate_state(1)[0])):
        yield


@contextlib.contextmanager
def seeded_torch(seed: int):
    """:func:`torch_scope` with the integer seed given directly."""
    import torch

    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(seed))
        yield
