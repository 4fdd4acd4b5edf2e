"""One random generator per object, derived from a run seed.

Nothing in :mod:`thesislib` touches global random state. An experiment has one
integer *run seed*; every stochastic object (a search loop, a sampler, a
tie-break) gets its own generator derived from that seed and a stable name, so
adding a new random consumer never shifts the numbers another one draws::

    rng = make_rng(run_seed, "prior-samples", "matern52")
"""

from __future__ import annotations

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
