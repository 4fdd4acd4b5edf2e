"""Behaviour descriptors: continuous values binned into the cells of a grid archive.

Each environment of chapters 4 and 5 describes an episode by a few numbers
(where the ball ended, how high it flew, how the walker moved) and a
:class:`GridDescriptor` turns them into one integer cell index. The
strikers add a categorical dimension, the *wall-bounce code*.

Wall-bounce codes (17): 0 = no wall touched; 1-4 = only wall S, E, N or W;
5-16 = an ordered pair of two *different* walls, the first two distinct walls
the puck touched: ``5 + 3 * first + rank of second among the other three``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WALLS", "wall_code", "GridDescriptor"]

WALLS = ("S", "E", "N", "W")


def wall_code(sequence) -> int:
    """The 17-valued wall-bounce code of a sequence of wall contacts (ids 0..3 = S, E, N, W)."""
    distinct: list[int] = []
    for w in sequence:
        w = int(w)
        if not 0 <= w < 4:
            raise ValueError(f"wall ids must be 0..3 (S, E, N, W); got {w}")
        if w not in distinct:
            distinct.append(w)
            if len(distinct) == 2:
                break
    if not distinct:
        return 0
    if len(distinct) == 1:
        return 1 + distinct[0]
    first, second = distinct
    others = [w for w in range(4) if w != first]
    return 5 + 3 * first + others.index(second)


@dataclass(frozen=True)
class GridDescriptor:
    """A product grid over behaviour dimensions.

    Attributes:
        names: name of each dimension.
        lows, highs: value range of each continuous dimension (values are clipped into it).
        bins: number of cells along each dimension. A dimension with ``lows[i] is None``
            is categorical: its value is already an integer in ``[0, bins[i])``.
    """

    names: tuple[str, ...]
    lows: tuple
    highs: tuple
    bins: tuple[int, ...]

    @property
    def n_cells(self) -> int:
        return int(np.prod(self.bins))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(int(b) for b in self.bins)

    def coords(self, values) -> tuple[int, ...]:
        """Per-dimension bin indices of one descriptor ``values`` (k,)."""
        out = []
        for v, lo, hi, n in zip(values, self.lows, self.highs, self.bins):
            if lo is None:
                c = int(v)
            else:
                c = int(np.floor((float(v) - lo) / (hi - lo) * n))
            out.append(min(max(c, 0), n - 1))
        return tuple(out)

    def index(self, values) -> int:
        """The flat cell index of descriptor ``values`` (row-major over the dimensions)."""
        return int(np.ravel_multi_index(self.coords(values), self.shape))
