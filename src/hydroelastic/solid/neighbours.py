"""Cell-list neighbour search for SPH particles: all pairs closer than a radius, cost linear in N.

Particles are binned into a uniform grid of cells no smaller than the search radius
(counting sort, O(N)); each particle then visits the 3^d cells around its own. The
result is a compressed-row list: the neighbours of particle ``a`` (itself excluded) are
``indices[offsets[a]:offsets[a + 1]]``. The list is built in two passes (count, then
fill in the same order), so it is deterministic and each row can be filled in parallel.

:class:`NeighbourList` keeps a list built with a margin (Verlet skin) and rebuilds it
only when some particle has moved more than half the skin since the last build, which
for a solid (whose particles keep their neighbours) is rarely.
"""
from __future__ import annotations

import numba
import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, loop_index, prange, serial_kernel


@serial_kernel
def _bin_particles(cell_of, n_cells):
    # counting sort of particle indices by cell: particles of cell c are order[start[c]:start[c + 1]]
    start = np.zeros(n_cells + 1, dtype=np.int64)
    for a in range(cell_of.shape[0]):
        start[cell_of[a] + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(cell_of.shape[0], dtype=np.int64)
    for a in range(cell_of.shape[0]):
        order[fill[cell_of[a]]] = a
        fill[cell_of[a]] += 1
    return start, order


@cell_kernel
def _visit(a, x, cells, dims, start, order, r2, out, write_at):
    # count (write_at < 0) or write the neighbours of particle a; returns the count
    d = x.shape[1]
    c = (cells[a, 0], cells[a, 1], cells[a, 2] if d == 3 else 0)
    nz = 1 if d == 3 else 0
    count = 0
    for oi in range(-1, 2):
        i = c[0] + oi
        if i < 0 or i >= dims[0]:
            continue
        for oj in range(-1, 2):
            j = c[1] + oj
            if j < 0 or j >= dims[1]:
                continue
            for ok in range(-nz, nz + 1):
                k = c[2] + ok
                if k < 0 or k >= dims[2]:
                    continue
                cell = i + dims[0] * (j + dims[1] * k)
                for s in range(start[cell], start[cell + 1]):
                    b = order[s]
                    if b == a:
                        continue
                    dist2 = 0.0
                    for q in range(d):
                        delta = x[a, q] - x[b, q]
                        dist2 += delta * delta
                    if dist2 < r2:
                        if write_at >= 0:
                            out[write_at + count] = b
                        count += 1
    return count


@loop_driver
def _count(x, cells, dims, start, order, r2, counts):
    dummy = np.empty(0, dtype=np.int64)
    count_only = numba.int64(-1)  # typed, not the literal -1: _fill's call then shares the compile
    for a in prange(x.shape[0]):
        counts[a] = _visit(loop_index(a), x, cells, dims, start, order, r2, dummy, count_only)


@loop_driver
def _fill(x, cells, dims, start, order, r2, offsets, indices):
    for a in prange(x.shape[0]):
        _visit(loop_index(a), x, cells, dims, start, order, r2, indices, offsets[a])


def neighbour_list(positions: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Neighbours (CSR offsets, indices) of each particle within ``radius`` (m) of it, itself excluded."""
    x = np.ascontiguousarray(positions, dtype=FLOAT)
    n, d = x.shape
    if n == 0:
        return np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo = x.min(axis=0)
    extent = x.max(axis=0) - lo
    size = float(radius)
    # a sparse cloud in a large box would need more cells than particles; larger cells keep memory O(N)
    while np.prod(np.floor(extent / size) + 1.0) > 8 * n + 64:
        size *= 1.5
    dims = np.ones(3, dtype=np.int64)
    dims[:d] = (np.floor(extent / size) + 1).astype(np.int64)
    cells = np.minimum(np.floor((x - lo) / size).astype(np.int64), dims[:d] - 1)
    cell_of = cells[:, 0].copy()
    stride = 1
    for k in range(1, d):
        stride *= dims[k - 1]
        cell_of += stride * cells[:, k]
    start, order = _bin_particles(cell_of, int(np.prod(dims)))
    counts = np.empty(n, dtype=np.int64)
    r2 = float(radius) ** 2
    _count(x, cells, dims, start, order, r2, counts)
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    indices = np.empty(offsets[-1], dtype=np.int64)
    _fill(x, cells, dims, start, order, r2, offsets, indices)
    return offsets, indices


def brute_force_neighbours(positions: np.ndarray, radius: float) -> list[set[int]]:
    """All pairs within ``radius`` (m) by O(N^2) distances: the reference for tests."""
    x = np.asarray(positions, dtype=FLOAT)
    d2 = np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=-1)
    np.fill_diagonal(d2, np.inf)
    return [set(np.nonzero(row < radius ** 2)[0].tolist()) for row in d2]


class NeighbourList:
    """A neighbour list within ``radius + skin`` (m), rebuilt only when particles have moved > skin / 2."""

    def __init__(self, radius: float, skin: float):
        self.radius = float(radius)
        self.skin = float(skin)
        self.offsets = np.zeros(1, dtype=np.int64)
        self.indices = np.zeros(0, dtype=np.int64)
        self.builds = 0
        self._built_at: np.ndarray | None = None

    def update(self, positions: np.ndarray) -> bool:
        """Rebuild the list if any particle moved more than skin / 2 since the last build; True if rebuilt."""
        if self._built_at is not None and self._built_at.shape == positions.shape:
            moved2 = np.max(np.sum((positions - self._built_at) ** 2, axis=1)) if len(positions) else 0.0
            # two particles each moving skin / 2 towards each other is the worst case the margin covers
            if moved2 <= (0.5 * self.skin) ** 2:
                return False
        self.offsets, self.indices = neighbour_list(positions, self.radius + self.skin)
        self._built_at = positions.copy()
        self.builds += 1
        return True
