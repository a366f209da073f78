"""Signed distance (m) to the liquid surface phi = 0.5, in a narrow band, from the density function alone.

The free-surface particles need a distance to the interface (their radius, the band they live
in, whether they crossed into the gas); the CIP-advected liquid density function ``phi`` is
not a distance, so one is built here, near the interface only:

1. **Interface cells**: interior cells whose ``phi - 0.5`` changes sign against a face
   neighbour (halos of ``phi`` filled, so the domain edge is seen through the boundary
   condition).
2. **Surface points**: from each interface cell centre ``x_c`` a line search along the unit
   normal ``n = grad phi / |grad phi|`` (central differences) for the point
   ``p = x_c + s n`` where the trilinear interpolant of ``phi`` is 0.5 (a few secant steps
   from the linear estimate ``s = -(phi_c - 0.5) / |grad phi|``, ``|s| <= 1.5 dx``).
3. **Distance**: each surface point stands for a piece of tangent plane, a disk (2D: a
   segment) of radius ``rho = dx / 2`` about ``p`` normal to ``n``. Every cell within
   ``reach`` cells (per axis) of a point takes the distance to its nearest piece,
   ``|d| = min_p sqrt(a^2 + max(0, t - rho)^2)`` with ``a = n . (x - p)`` and ``t`` the
   tangential offset, with the sign of ``phi - 0.5`` (liquid positive). Cells no window
   reached hold ``+-far``, far = ``(reach + 1) dx``; halos are the even reflection of the
   interior (a particle by a wall reads wall-side cells).

Accuracy: the points are about one per interface cell, ~dx apart. The distance to the bare
point set would overestimate the distance to the surface by up to ``(spacing / 2)^2 / (2 |d|)``
(~0.06 dx one cell away); to the tangent pieces the error is ``~ spacing^2 / (8 R)`` on a
surface of radius of curvature ``R`` (under 0.01 dx for R = 15 dx). On the liquid side of a
convex surface it is an overestimate (the tangent planes lie in the gas), on a concave one an
underestimate. For the particles' radius (clamped to [0.1, 0.5] dx) and band test this is
plenty.

Box cells (sides h_a per axis): the level set is in metres throughout (the gradient, the
normal, the positions take each axis' own spacing). The line search is bounded by 1.5 h_max (the
crossing lies within one cell along the axis the sign changed on, at most the largest side away);
the tangent pieces have radius h_max / 2, since neighbouring surface points lie up to a cell's
largest side apart (where the surface runs along the coarse axis) and smaller pieces would leave
gaps whose distance is overestimated; ``reach`` counts cells per axis, so the band covers at
least reach h_min in every direction, and far is (reach + 1) h_min. On cubic cells every one of
these is the dx of before.

Cost: two vectorised passes over the array (the sign comparison that finds interface cells
and the fill of ``far``); every per-element loop runs over interface cells times a window of
``(2 reach + 1)^d`` cells: proportional to the interface area.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, loop_index, prange, serial_kernel
from ..grid.interpolation import interpolate_centres, storage_origin, trilinear
from ..grid.staggered import CENTRE, StaggeredGrid


# ----------------------------------------------------------------------------- kernels
@cell_kernel
def _surface_point(phi, i, j, k, ox, oy, oz, hx, hy, hz, hmin, hmax, sz, out, m):
    """Point (m) on phi = 0.5 along the normal line through the centre of cell (i, j, k); out[m] = (x, y, z, ok, n).

    ``hx, hy, hz``: the cell sizes (m); the gradient, hence the normal, is in metres.
    """
    gx = (phi[i + 1, j, k] - phi[i - 1, j, k]) * (0.5 / hx)
    gy = (phi[i, j + 1, k] - phi[i, j - 1, k]) * (0.5 / hy)
    gz = (phi[i, j, k + sz] - phi[i, j, k - sz]) * (0.5 / hz)
    norm = np.sqrt(gx * gx + gy * gy + gz * gz)
    xc = ox + i * hx
    yc = oy + j * hy
    zc = oz + k * hz
    out[m, 0], out[m, 1], out[m, 2], out[m, 3] = xc, yc, zc, 0.0
    out[m, 4], out[m, 5], out[m, 6] = 0.0, 0.0, 0.0
    if norm * hmin < 1e-9:  # a flat phi has no normal: no surface point from this cell
        return
    nx, ny, nz = gx / norm, gy / norm, gz / norm
    # the crossing lies within a cell of the centre along the axis phi - 0.5 changed sign on:
    # at most the largest side away
    limit = 1.5 * hmax
    ix, iy, iz = 1.0 / hx, 1.0 / hy, 1.0 / hz
    f0 = phi[i, j, k] - 0.5
    s0 = 0.0
    s1 = min(max(-f0 / norm, -limit), limit)
    f1 = trilinear(phi, xc + s1 * nx, yc + s1 * ny, zc + s1 * nz, ox, oy, oz, ix, iy, iz, sz) - 0.5
    # secant steps on the interpolant along the line: the linear estimate s1 is off where the
    # profile is curved (a CIP-sharpened tanh-like step), two or three steps fix that
    for _ in range(4):
        if abs(f1) < 1e-10 or f1 == f0:
            break
        s2 = s1 - f1 * (s1 - s0) / (f1 - f0)
        s2 = min(max(s2, -limit), limit)
        s0, f0 = s1, f1
        s1 = s2
        f1 = trilinear(phi, xc + s1 * nx, yc + s1 * ny, zc + s1 * nz, ox, oy, oz, ix, iy, iz, sz) - 0.5
    if abs(f1) > 0.05:  # no crossing found near the line: fall back to the linear estimate
        s1 = min(max(-(phi[i, j, k] - 0.5) / norm, -limit), limit)
    out[m, 0] = xc + s1 * nx
    out[m, 1] = yc + s1 * ny
    out[m, 2] = zc + s1 * nz
    out[m, 3] = 1.0
    out[m, 4], out[m, 5], out[m, 6] = nx, ny, nz


@loop_driver
def _surface_points_kernel(phi, cells, out, ox, oy, oz, hx, hy, hz, hmin, hmax, sz):
    """Surface point of every interface cell (rows of cells: storage i, j, k) into out (M, 7)."""
    for m in prange(cells.shape[0]):
        _surface_point(phi, cells[m, 0], cells[m, 1], cells[m, 2], ox, oy, oz, hx, hy, hz, hmin, hmax, sz, out,
                       loop_index(m))


@serial_kernel
def _stamp_distance(points, normals, dist2, ox, oy, oz, hx, hy, hz, rho, sz, reach, lo0, lo1, lo2, hi0, hi1, hi2):
    """dist2[cell] = min(dist2[cell], squared distance to the tangent piece at p) for cells within reach of each p.

    ``hx, hy, hz``: cell sizes (m); ``rho`` (m) the radius of each tangent piece. Serial: windows
    of neighbouring points overlap and a parallel min-scatter would race.
    """
    ix, iy, iz = 1.0 / hx, 1.0 / hy, 1.0 / hz
    rz = reach * sz
    for m in range(points.shape[0]):
        px, py, pz = points[m, 0], points[m, 1], points[m, 2]
        nx, ny, nz = normals[m, 0], normals[m, 1], normals[m, 2]
        ic = int(np.floor((px - ox) * ix + 0.5))
        jc = int(np.floor((py - oy) * iy + 0.5))
        kc = int(np.floor((pz - oz) * iz + 0.5)) if sz else lo2
        for i in range(max(ic - reach, lo0), min(ic + reach + 1, hi0)):
            dxp = ox + i * hx - px
            for j in range(max(jc - reach, lo1), min(jc + reach + 1, hi1)):
                dyp = oy + j * hy - py
                for k in range(max(kc - rz, lo2), min(kc + rz + 1, hi2)):
                    dzp = (oz + k * hz - pz) * sz
                    a = dxp * nx + dyp * ny + dzp * nz
                    t2 = dxp * dxp + dyp * dyp + dzp * dzp - a * a
                    e = max(np.sqrt(max(t2, 0.0)) - rho, 0.0)
                    d2 = a * a + e * e
                    if d2 < dist2[i, j, k]:
                        dist2[i, j, k] = d2


# ----------------------------------------------------------------------------- public API
@dataclass
class InterfaceBand:
    """Signed distance (m, liquid positive) near phi = 0.5 and the surface points it was built from."""

    distance: np.ndarray        # cell-centred, storage shape; +-far where no window reached
    points: np.ndarray          # (M, 3) surface points (m)
    normals: np.ndarray         # (M, 3) unit normals there, pointing into the liquid
    interface_cells: np.ndarray  # (M_0, 3) storage indices of the cells phi = 0.5 passes between
    far: float                  # (m) magnitude stored where the distance was not computed

    def at(self, grid: StaggeredGrid, positions: np.ndarray) -> np.ndarray:
        """Signed distance (m) at positions (N, 3) m, trilinear from the cell values (valid within the band)."""
        return interpolate_centres(grid, self.distance, positions)


def interface_cells(grid: StaggeredGrid, phi: np.ndarray) -> np.ndarray:
    """Storage indices (M, 3) of interior cells whose phi - 0.5 changes sign against a face neighbour."""
    liquid = phi >= 0.5
    sl = grid.interior()
    centre = liquid[sl]
    mask = np.zeros(centre.shape, dtype=bool)
    for a in range(grid.dimension):
        for shift in (-1, 1):
            nb = list(sl)
            nb[a] = slice(sl[a].start + shift, sl[a].stop + shift)
            mask |= centre != liquid[tuple(nb)]
    idx = np.argwhere(mask)
    return (idx + np.array(grid.halo)).astype(np.int64)


def surface_points(grid: StaggeredGrid, phi: np.ndarray, cells: np.ndarray | None = None):
    """Points (M, 3) m on phi = 0.5, one from each interface cell, and unit normals (M, 3) into the liquid."""
    if cells is None:
        cells = interface_cells(grid, phi)
    out = np.zeros((cells.shape[0], 7), dtype=FLOAT)
    if cells.shape[0]:
        o = storage_origin(grid, CENTRE)
        h = grid.spacing
        _surface_points_kernel(phi, cells, out, o[0], o[1], o[2], h[0], h[1], h[2], grid.min_spacing,
                               grid.max_spacing, grid.sz)
    found = out[:, 3] > 0.5
    return np.ascontiguousarray(out[found, :3]), np.ascontiguousarray(out[found, 4:7])


def _reflect_halos(grid: StaggeredGrid, a: np.ndarray) -> None:
    """Even reflection of the interior into the halos, axis by axis (a particle by a wall reads the wall-side cells)."""
    for axis in range(grid.dimension):
        g, n = grid.halo[axis], grid.cells[axis]
        src = np.arange(a.shape[axis]) - g
        src = np.where(src < 0, -1 - src, np.where(src >= n, 2 * n - 1 - src, src))
        src = np.clip(src, 0, n - 1) + g
        a[...] = np.take(a, src, axis=axis)


def signed_distance_band(grid: StaggeredGrid, phi: np.ndarray, reach: int = 6) -> InterfaceBand:
    """Signed distance (m, liquid positive) to phi = 0.5 in the cells within ``reach`` cells of the surface.

    ``reach`` counts cells along each axis, so on box cells the band covers at least
    ``reach h_min`` (m) in every direction; ``far`` is ``(reach + 1) h_min``.
    """
    cells = interface_cells(grid, phi)
    points, normals = surface_points(grid, phi, cells)
    far = (reach + 1) * grid.min_spacing
    dist2 = np.full(phi.shape, far * far, dtype=FLOAT)
    if points.shape[0]:
        o = storage_origin(grid, CENTRE)
        lo, hi = grid.bounds()
        h = grid.spacing
        _stamp_distance(points, normals, dist2, o[0], o[1], o[2], h[0], h[1], h[2], 0.5 * grid.max_spacing,
                        grid.sz, int(reach), *lo, *hi)
    distance = np.sqrt(dist2)
    distance[phi < 0.5] *= -1.0
    _reflect_halos(grid, distance)
    return InterfaceBand(distance=distance, points=points, normals=normals, interface_cells=cells, far=far)


def enclosed_volume(grid: StaggeredGrid, distance: np.ndarray) -> float:
    """Volume (m^d) inside phi = 0.5 from the signed distance (m, liquid positive): sum of clamp(1/2 + d/h, 0, 1) V_cell.

    The cell fraction of a grid-aligned plane at distance d; cells the band did not reach
    (``+-far``) count 1 or 0. On cubic cells h = dx. On box cells h = h_max, the largest side:
    a ramp of width h summed down a column of cells of side h_a is exact for a plane normal to
    that axis whenever h / h_a is a whole number (both kinks of the ramp then fall at the same
    place between samples), which h_max gives for whole aspect ratios along every axis, where
    h_min would give a ramp narrower than the coarse cells (off by up to half a cell).
    """
    d = distance[grid.interior()]
    return float(np.sum(np.clip(0.5 + d / grid.max_spacing, 0.0, 1.0))) * grid.cell_volume
