"""The discretised movement-parameter space and the test targets (thesis §3.3.1, §3.4.1).

The parameter space is a product grid: ``resolution`` evenly spaced values
per joint over ``[-limit_j, +limit_j]``, ordered like ``itertools.product``
(the last joint varies fastest). The 2-link striker uses 10x10 or 150x150
points, the 5-link striker 7 values per joint (16,807 points).

The 140 test targets are 20 angles (-65 ... 30 degrees, step 5) times 7
distances (5 ... 35 cm, step 5), ordered by angle first.
"""

from __future__ import annotations

import numpy as np

from ..envs.striker_oneshot import joint_limits

__all__ = ["ParameterGrid", "TEST_ANGLES", "TEST_DISTANCES", "test_targets"]

TEST_ANGLES = np.arange(-65, 31, 5, dtype=np.float64)
TEST_DISTANCES = np.arange(5, 36, 5, dtype=np.float64)


def test_targets() -> np.ndarray:
    """``(140, 2)`` test targets ``(angle in degrees, distance in cm)``, angle-major order."""
    a, d = np.meshgrid(TEST_ANGLES, TEST_DISTANCES, indexing="ij")
    return np.stack([a.ravel(), d.ravel()], axis=1)


class ParameterGrid:
    """A product grid over joint displacements.

    Args:
        limits: ``(D,)`` half-range of each parameter; values span ``[-limit, +limit]``.
        resolution: values per parameter, one integer for all or one per parameter.

    Attributes:
        axes: list of ``D`` arrays with the values of each parameter.
        points: ``(m, D)`` all grid points, last parameter varying fastest.
        shape: ``(r_1, ..., r_D)``.
    """

    def __init__(self, limits, resolution):
        limits = np.asarray(limits, dtype=np.float64).reshape(-1)
        if limits.size == 0:
            raise ValueError("limits is empty: the grid needs at least one parameter")
        if not np.all(np.isfinite(limits)) or np.any(limits <= 0):
            raise ValueError(f"limits must be positive half-ranges; got {limits.tolist()}")
        res = np.broadcast_to(np.asarray(resolution), limits.shape)
        if not np.all(res == np.round(res)) or np.any(res < 2):
            raise ValueError(f"resolution must be an integer >= 2 per parameter; got {np.asarray(resolution).tolist()}")
        self.limits = limits
        self.shape = tuple(int(r) for r in res)
        self.axes = [np.linspace(-lim, lim, r) for lim, r in zip(limits, self.shape)]
        mesh = np.meshgrid(*self.axes, indexing="ij")
        self.points = np.stack([m.ravel() for m in mesh], axis=1)
        self.coords = np.stack(np.unravel_index(np.arange(self.size), self.shape), axis=1)

    @classmethod
    def for_striker(cls, n_links: int, resolution) -> "ParameterGrid":
        """The grid of the ``n_links`` striker: joint 0 in +-pi/2, the others in +-pi."""
        return cls(joint_limits(n_links), resolution)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def dim(self) -> int:
        return len(self.shape)

    def index_of(self, coords) -> int:
        """Flat index of integer grid coordinates ``coords`` (D,)."""
        return int(np.ravel_multi_index(tuple(int(c) for c in coords), self.shape))

    def as_image(self, values) -> np.ndarray:
        """``values`` (m,) reshaped to the grid shape, for plotting 2-D grids."""
        return np.asarray(values).reshape(self.shape)
