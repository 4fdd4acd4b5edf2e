"""A grid archive of policies with the seven add conditions of thesis §4.3.2.

The archive keeps at most one policy (an *elite*) per behaviour cell. A
policy whose cell is empty is always added. When the cell is occupied, the
*add condition* decides which of the two stays:

``fitness``              the one with the higher fitness (standard MAP-Elites; ties keep the incumbent)
``random``               a fair coin flip
``timing-first``         the incumbent, always (the first policy found for a cell stays)
``timing-last``          the newcomer, always
``neighbour-similar``    the one closer (mean L2 distance in parameter space) to the elites of the
                         neighbouring cells
``neighbour-different``  the one farther from them
``hybrid``               fitness first; on equal fitness, neighbour-different

Neighbours: the cells within two steps along every continuous descriptor
dimension (Chebyshev distance <= 2, the cell itself excluded): the two rings
of 24 cells on a 2-D grid, 5^d - 1 cells in d dimensions. A categorical
dimension (the strikers' wall code) must match exactly. With no occupied
neighbour the neighbour conditions cannot judge and keep the incumbent.

Offspring of one batch are added in batch order, so the result is
deterministic. Each elite records its descriptor values, fitness, the
iteration it was added, its own id and its parent's id (lineage).
Snapshots are ``.npz`` files with a JSON header, loaded without pickle.
"""

from __future__ import annotations

import enum
import json
from itertools import product
from pathlib import Path

import numpy as np

from ...envs.descriptors import GridDescriptor
from ...files import atomic_write

__all__ = ["ADD_CONDITIONS", "AddStatus", "GridArchive", "ArchiveError"]

ADD_CONDITIONS = ("fitness", "random", "timing-first", "timing-last", "neighbour-similar", "neighbour-different",
                  "hybrid")
_FORMAT = 1


class AddStatus(enum.IntEnum):
    """What :meth:`GridArchive.add` did with one offspring (its ``status`` array holds these values)."""

    NOT_ADDED = 0  #: rejected by the add condition (or a failed evaluation)
    NEW = 1  #: filled an empty cell
    REPLACED = 2  #: replaced the cell's elite


class ArchiveError(ValueError):
    """A snapshot that does not fit (another environment, descriptor or format)."""


class GridArchive:
    """One elite per cell of a :class:`GridDescriptor`.

    Args:
        descriptor: the behaviour grid.
        n_params: length of a policy's parameter vector.
        add_condition: one of :data:`ADD_CONDITIONS`.
        rng: generator for the ``random`` condition (one per archive).
        env: name of the environment, stored in snapshots and checked on load.
    """

    def __init__(self, descriptor: GridDescriptor, n_params: int, add_condition: str = "fitness",
                 rng: np.random.Generator | None = None, env: str = ""):
        if add_condition not in ADD_CONDITIONS:
            raise ValueError(f"add_condition {add_condition!r} does not exist; allowed: {', '.join(ADD_CONDITIONS)}")
        if int(n_params) < 1:
            raise ValueError(f"n_params must be positive; got {n_params}")
        self.descriptor = descriptor
        self.n_params = int(n_params)
        self.add_condition = add_condition
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.env = env
        self._slot = np.full(descriptor.n_cells, -1, dtype=np.int64)  # cell -> row of the storage
        k = len(descriptor.bins)
        self._cap = 0
        self._store = {"params": np.zeros((0, self.n_params)), "values": np.zeros((0, k)), "fitness": np.zeros(0),
                       **{name: np.zeros(0, dtype=np.int64) for name in ("iteration", "ids", "parents", "cells")}}
        self.size = 0
        self._next_id = 0
        self._offsets = self._neighbour_offsets()

    # -- storage -----------------------------------------------------------
    def _reserve(self, n: int) -> None:
        if n <= self._cap:
            return
        cap = max(n, 2 * self._cap, 64)
        for name, a in self._store.items():
            self._store[name] = np.concatenate([a, np.zeros((cap - a.shape[0], *a.shape[1:]), dtype=a.dtype)])
        self._cap = cap

    def _neighbour_offsets(self) -> np.ndarray:
        ranges = [range(0, 1) if lo is None else range(-2, 3) for lo in self.descriptor.lows]
        offs = [o for o in product(*ranges) if any(o)]
        return np.array(offs, dtype=np.int64).reshape(-1, len(ranges))

    # -- queries -----------------------------------------------------------
    # The public arrays hold the filled cells only, in storage order (row r is the r-th elite
    # stored; a replaced elite keeps its row). They are views: copy them to keep a snapshot.
    @property
    def params(self) -> np.ndarray:
        """``(size, P)`` the elites' parameter vectors."""
        return self._store["params"][: self.size]

    @property
    def values(self) -> np.ndarray:
        """``(size, k)`` the elites' descriptor values."""
        return self._store["values"][: self.size]

    @property
    def fitness(self) -> np.ndarray:
        """``(size,)`` the elites' fitness."""
        return self._store["fitness"][: self.size]

    @property
    def iteration(self) -> np.ndarray:
        """``(size,)`` the iteration each elite was added in (0: the initial batch)."""
        return self._store["iteration"][: self.size]

    @property
    def ids(self) -> np.ndarray:
        """``(size,)`` the elites' ids (in order of addition, over the whole run)."""
        return self._store["ids"][: self.size]

    @property
    def parents(self) -> np.ndarray:
        """``(size,)`` the ids of the elites' parents (-1: none)."""
        return self._store["parents"][: self.size]

    @property
    def cells(self) -> np.ndarray:
        """``(size,)`` the elites' cell indices."""
        return self._store["cells"][: self.size]

    @property
    def coverage(self) -> float:
        """Fraction of the grid's cells that hold an elite."""
        return self.size / self.descriptor.n_cells

    def elites(self) -> dict:
        """Arrays of the elites: ``params (n, P)``, ``values (n, k)``, ``fitness``, ``iteration``,
        ``ids``, ``parents``, ``cells`` (each ``(n,)``)."""
        return {name: a[: self.size] for name, a in self._store.items()}

    def elite_at(self, cell: int) -> int:
        """Storage row of the elite in ``cell``, or -1."""
        return int(self._slot[cell])

    def neighbour_rows(self, cell: int) -> np.ndarray:
        """Storage rows of the elites in the neighbouring cells of ``cell``."""
        shape = np.array(self.descriptor.shape)
        c = np.array(np.unravel_index(int(cell), self.descriptor.shape))
        nb = c[None, :] + self._offsets
        ok = np.all((nb >= 0) & (nb < shape), axis=1)
        if not ok.any():
            return np.zeros(0, dtype=np.int64)
        flat = np.ravel_multi_index(tuple(nb[ok].T), self.descriptor.shape)
        rows = self._slot[flat]
        return rows[rows >= 0]

    def mean_neighbour_distance(self, params: np.ndarray, cell: int) -> float:
        """Mean L2 distance from ``params`` (P,) to the elites around ``cell`` (NaN if none)."""
        rows = self.neighbour_rows(cell)
        if rows.size == 0:
            return float("nan")
        return float(np.linalg.norm(self.params[rows] - params[None, :], axis=1).mean())

    # -- adding ------------------------------------------------------------
    def _newcomer_wins(self, row: int, params: np.ndarray, fitness: float, cell: int, cond: str) -> bool:
        if cond == "timing-first":
            return False
        if cond == "timing-last":
            return True
        if cond == "random":
            return bool(self.rng.random() < 0.5)
        if cond == "fitness" or (cond == "hybrid" and fitness != self.fitness[row]):
            return bool(fitness > self.fitness[row])
        # neighbour-based (and hybrid on equal fitness): compare with the neighbours' elites
        d_new = self.mean_neighbour_distance(params, cell)
        d_old = self.mean_neighbour_distance(self.params[row], cell)
        if not (np.isfinite(d_new) and np.isfinite(d_old)):
            return False
        if cond == "neighbour-similar":
            return d_new < d_old
        return d_new > d_old  # neighbour-different, hybrid tie-break

    def add(self, params, cells, values, fitness, iteration: int = 0, parents=None,
            condition: str | None = None) -> np.ndarray:
        """Offer a batch to the archive, in order.

        Args:
            params: ``(B, P)`` parameter vectors.
            cells: ``(B,)`` cell indices (-1 marks a failed evaluation, never added).
            values: ``(B, k)`` descriptor values; fitness: ``(B,)``.
            iteration: the MAP-Elites iteration, stored with each added elite.
            parents: ``(B,)`` ids of the parents (-1 for none).
            condition: the add condition of this batch, if not the archive's (one of :data:`ADD_CONDITIONS`).

        Returns:
            ``(B,)`` int8 status, the values of :class:`AddStatus`: ``NOT_ADDED`` (0), ``NEW`` (1, an
            empty cell filled), ``REPLACED`` (2, the incumbent replaced).
        """
        params = np.asarray(params, dtype=np.float64).reshape(-1, self.n_params)
        B = params.shape[0]
        cells = np.asarray(cells, dtype=np.int64).reshape(B)
        values = np.asarray(values, dtype=np.float64).reshape(B, -1)
        fitness = np.asarray(fitness, dtype=np.float64).reshape(B)
        parents = np.full(B, -1, dtype=np.int64) if parents is None else np.asarray(parents, dtype=np.int64).reshape(B)
        if np.any(cells >= self.descriptor.n_cells):
            raise ValueError(f"cell indices must be below {self.descriptor.n_cells}")
        condition = self.add_condition if condition is None else condition
        if condition not in ADD_CONDITIONS:
            raise ValueError(f"condition {condition!r} does not exist; allowed: {', '.join(ADD_CONDITIONS)}")
        status = np.full(B, AddStatus.NOT_ADDED, dtype=np.int8)
        self._reserve(self.size + B)
        for i in range(B):
            cell = cells[i]
            if cell < 0 or not np.all(np.isfinite(params[i])):
                continue
            row = self._slot[cell]
            if row < 0:
                row = self.size
                self.size += 1
                self._slot[cell] = row
                status[i] = AddStatus.NEW
            elif self._newcomer_wins(row, params[i], fitness[i], cell, condition):
                status[i] = AddStatus.REPLACED
            else:
                continue
            st = self._store
            st["params"][row], st["values"][row], st["fitness"][row] = params[i], values[i], fitness[i]
            st["iteration"][row], st["parents"][row], st["cells"][row] = iteration, parents[i], cell
            st["ids"][row] = self._next_id
            self._next_id += 1
        return status

    # -- snapshots ---------------------------------------------------------
    def _header(self) -> dict:
        d = self.descriptor
        return {"format": _FORMAT, "env": self.env, "n_params": self.n_params, "add_condition": self.add_condition,
                "descriptor": {"names": list(d.names), "lows": list(d.lows), "highs": list(d.highs),
                               "bins": list(d.bins)}, "next_id": self._next_id}

    def save(self, path) -> Path:
        """Write the archive atomically to ``path`` (``.npz``, no pickle); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: v.copy() for k, v in self.elites().items()}
        return atomic_write(path, lambda tmp: np.savez(tmp, header=np.array(json.dumps(self._header())), **arrays),
                            ".npz")

    @classmethod
    def load(cls, path, descriptor: GridDescriptor | None = None, env: str | None = None,
             rng: np.random.Generator | None = None) -> "GridArchive":
        """Read a snapshot; ``env`` / ``descriptor``, when given, must match the stored ones."""
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            arrays = {k: data[k] for k in ("params", "values", "fitness", "iteration", "ids", "parents", "cells")}
        if header.get("format") != _FORMAT:
            raise ArchiveError(f"{path}: archive format {header.get('format')!r}, expected {_FORMAT}")
        if env is not None and header["env"] != env:
            raise ArchiveError(f"{path} holds an archive of environment {header['env']!r}, not {env!r}")
        h = header["descriptor"]
        stored = GridDescriptor(tuple(h["names"]), tuple(h["lows"]), tuple(h["highs"]), tuple(h["bins"]))
        if descriptor is not None and stored != descriptor:
            raise ArchiveError(f"{path}: its behaviour grid {stored.shape} differs from {descriptor.shape}")
        archive = cls(stored, header["n_params"], header["add_condition"], rng=rng, env=header["env"])
        n = arrays["cells"].shape[0]
        archive._reserve(n)
        for k, v in arrays.items():
            archive._store[k][:n] = v
        archive.size = n
        archive._slot[arrays["cells"]] = np.arange(n)
        archive._next_id = header["next_id"]
        return archive
