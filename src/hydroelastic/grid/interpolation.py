"""Interpolation of grid arrays at arbitrary points (m): trilinear in 3D, bilinear in 2D.

Generic: the free-surface particles (distance and phi at a particle), the coupling (pressure and
velocity at the SPH particles) and the verification problems all read grid fields at points through
:func:`trilinear` (a Numba cell kernel, for use inside other kernels) or :func:`interpolate_centres`.
"""
from __future__ import annotations

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, prange
from .staggered import CENTRE, StaggeredGrid


def storage_origin(grid: StaggeredGrid, location: str = CENTRE) -> np.ndarray:
    """Coordinates (m) of storage index (0, 0, 0) of the points at ``location`` (3 numbers)."""
    return np.array([grid.coordinates(location)[a][0] for a in range(3)], dtype=FLOAT)


def inverse_spacing(grid: StaggeredGrid) -> np.ndarray:
    """1 / h_a (1/m) per axis (3 numbers): what :func:`trilinear` scales each coordinate by.

    Each is ``1.0 / h_a``, so on cubic cells all three are the ``1.0 / dx`` of before, bit for bit.
    """
    return np.array([1.0 / h for h in grid.spacing], dtype=FLOAT)


@cell_kernel
def trilinear(a, x, y, z, ox, oy, oz, ix, iy, iz, sz):
    """Trilinear (bilinear when sz = 0) interpolant of array a at (x, y, z) (m); storage index 0 at (ox, oy, oz).

    ``ix, iy, iz``: the inverse spacings 1 / h_a (1/m) of the storage points along each axis
    (box cells: one per axis; iz unused in 2D). Indices are clamped to the array, fractions are
    not: outside it the interpolant extends linearly, so a linear field is reproduced everywhere.
    """
    n0, n1, n2 = a.shape
    sx = (x - ox) * ix
    sy = (y - oy) * iy
    i = min(max(int(np.floor(sx)), 0), n0 - 2)
    j = min(max(int(np.floor(sy)), 0), n1 - 2)
    tx = sx - i
    ty = sy - j
    k, tz = 0, 0.0
    if sz != 0:
        szf = (z - oz) * iz
        k = min(max(int(np.floor(szf)), 0), n2 - 2)
        tz = szf - k
    k1 = k + sz
    c00 = a[i, j, k] + tx * (a[i + 1, j, k] - a[i, j, k])
    c10 = a[i, j + 1, k] + tx * (a[i + 1, j + 1, k] - a[i, j + 1, k])
    c01 = a[i, j, k1] + tx * (a[i + 1, j, k1] - a[i, j, k1])
    c11 = a[i, j + 1, k1] + tx * (a[i + 1, j + 1, k1] - a[i, j + 1, k1])
    c0 = c00 + ty * (c10 - c00)
    c1 = c01 + ty * (c11 - c01)
    return c0 + tz * (c1 - c0)


@loop_driver
def _interpolate_kernel(a, points, out, ox, oy, oz, inv, sz):
    """Trilinear interpolant of a at every point (rows of points, m) into out; inv: 1 / h_a per axis."""
    for n in prange(points.shape[0]):
        out[n] = trilinear(a, points[n, 0], points[n, 1], points[n, 2], ox, oy, oz, inv[0], inv[1], inv[2], sz)


def interpolate_centres(grid: StaggeredGrid, a: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Trilinear (2D: bilinear) interpolant of the cell-centred array ``a`` (halos filled) at points (N, 3) m."""
    o = storage_origin(grid, CENTRE)
    out = np.empty(points.shape[0], dtype=FLOAT)
    if points.shape[0]:
        _interpolate_kernel(a, np.ascontiguousarray(points, dtype=FLOAT), out, o[0], o[1], o[2],
                            inverse_spacing(grid), grid.sz)
    return out
