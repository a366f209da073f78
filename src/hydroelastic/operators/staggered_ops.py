"""Boundary-free stencils between staggered locations (faces <-> centres), 2D and 3D in one path.

Every function works on storage arrays with halos already filled and writes the
interior range ``[lo, hi)`` it is given; ``sz`` is the z stride (0 in 2D).
Names say from where to where, following ``docs/grid.md``.
"""
from __future__ import annotations

import numpy as np

from ..backend import FLOAT, loop_driver, plane_kernel, prange
from ..grid.staggered import spacing3, uniform_spacing


@plane_kernel
def _divergence_cell(u, v, w, i, j, k, sz, inv_dx):
    return ((u[i + 1, j, k] - u[i, j, k]) + (v[i, j + 1, k] - v[i, j, k])
            + (w[i, j, k + sz] - w[i, j, k]) * sz) * inv_dx


@plane_kernel
def _divergence_cell_box(u, v, w, i, j, k, sz, inv_hx, inv_hy, inv_hz):
    return ((u[i + 1, j, k] - u[i, j, k]) * inv_hx + (v[i, j + 1, k] - v[i, j, k]) * inv_hy
            + (w[i, j, k + sz] - w[i, j, k]) * sz * inv_hz)


@loop_driver
def _divergence(u, v, w, out, lo0, lo1, lo2, hi0, hi1, hi2, sz, inv_dx):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                out[i, j, k] = _divergence_cell(u, v, w, i, j, k, sz, inv_dx)


@loop_driver
def _divergence_box(u, v, w, out, lo0, lo1, lo2, hi0, hi1, hi2, sz, inv_hx, inv_hy, inv_hz):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                out[i, j, k] = _divergence_cell_box(u, v, w, i, j, k, sz, inv_hx, inv_hy, inv_hz)


def divergence_faces_to_centres(u, v, w, dx, lo, hi, sz, out=None):
    """Divergence (1/s) of the face velocity (m/s) at cell centres, interior cells only.

    ``dx``: one spacing (m) or one per axis, (hx, hy) in 2D or (hx, hy, hz): the finite-volume
    divergence sum_a (u_a,high - u_a,low) / h_a. On cubic cells (all spacings equal) it is the
    sum of the differences times the one 1/dx, as it always was, so either form of ``dx`` gives
    the same numbers bit for bit there.
    """
    if out is None:
        out = np.zeros((v.shape[0], u.shape[1], u.shape[2]), dtype=FLOAT)
    h = spacing3(dx)
    if uniform_spacing(h, sz):  # in 2D nothing differences along z: its spacing plays no part
        _divergence(u, v, w, out, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], sz, 1.0 / h[0])
    else:
        _divergence_box(u, v, w, out, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], sz,
                        1.0 / h[0], 1.0 / h[1], 1.0 / h[2])
    return out


@loop_driver
def _centre_velocity(u, v, w, out, sz):
    n0, n1, n2 = out.shape[1], out.shape[2], out.shape[3]
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
                out[0, i, j, k] = 0.5 * (u[i, j, k] + u[i + 1, j, k])
                out[1, i, j, k] = 0.5 * (v[i, j, k] + v[i, j + 1, k])
                out[2, i, j, k] = 0.5 * (w[i, j, k] + w[i, j, k + 1]) if sz == 1 else 0.0


def velocity_faces_to_centres(u, v, w, sz):
    """Cell-centre velocity (m/s), shape (3, *centre shape), averaged from the two faces per axis."""
    out = np.zeros((3, v.shape[0], u.shape[1], u.shape[2]), dtype=FLOAT)
    _centre_velocity(u, v, w, out, sz)
    return out


@loop_driver
def _velocity_at_xfaces(u, v, w, ua, va, wa, lo0, lo1, lo2, hi0, hi1, hi2, sz):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                ua[i, j, k] = u[i, j, k]
                va[i, j, k] = 0.25 * (v[i - 1, j, k] + v[i, j, k] + v[i - 1, j + 1, k] + v[i, j + 1, k])
                wa[i, j, k] = 0.25 * sz * (w[i - 1, j, k] + w[i, j, k] + w[i - 1, j, k + sz] + w[i, j, k + sz])


@loop_driver
def _velocity_at_yfaces(u, v, w, ua, va, wa, lo0, lo1, lo2, hi0, hi1, hi2, sz):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                ua[i, j, k] = 0.25 * (u[i, j - 1, k] + u[i, j, k] + u[i + 1, j - 1, k] + u[i + 1, j, k])
                va[i, j, k] = v[i, j, k]
                wa[i, j, k] = 0.25 * sz * (w[i, j - 1, k] + w[i, j, k] + w[i, j - 1, k + sz] + w[i, j, k + sz])


@loop_driver
def _velocity_at_zfaces(u, v, w, ua, va, wa, lo0, lo1, lo2, hi0, hi1, hi2, sz):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                ua[i, j, k] = 0.25 * (u[i, j, k - 1] + u[i, j, k] + u[i + 1, j, k - 1] + u[i + 1, j, k])
                va[i, j, k] = 0.25 * (v[i, j, k - 1] + v[i, j, k] + v[i, j + 1, k - 1] + v[i, j + 1, k])
                wa[i, j, k] = w[i, j, k]


@loop_driver
def _velocity_at_centres_range(u, v, w, ua, va, wa, lo0, lo1, lo2, hi0, hi1, hi2, sz):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                ua[i, j, k] = 0.5 * (u[i, j, k] + u[i + 1, j, k])
                va[i, j, k] = 0.5 * (v[i, j, k] + v[i, j + 1, k])
                wa[i, j, k] = 0.5 * sz * (w[i, j, k] + w[i, j, k + sz])


_VELOCITY_AT = {"x-face": _velocity_at_xfaces, "y-face": _velocity_at_yfaces, "z-face": _velocity_at_zfaces,
                "centre": _velocity_at_centres_range}


def velocity_faces_to_location(u, v, w, location, lo, hi, sz, out):
    """Velocity (m/s) interpolated from the faces to the points of ``location``, written into ``out`` (3 arrays)."""
    ua, va, wa = out
    _VELOCITY_AT[location](u, v, w, ua, va, wa, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], sz)
    return out


@loop_driver
def _face_average(c, out, axis, lo0, lo1, lo2, hi0, hi1, hi2):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                if axis == 0:
                    out[i, j, k] = 0.5 * (c[i - 1, j, k] + c[i, j, k])
                elif axis == 1:
                    out[i, j, k] = 0.5 * (c[i, j - 1, k] + c[i, j, k])
                else:
                    out[i, j, k] = 0.5 * (c[i, j, k - 1] + c[i, j, k])


def centres_to_faces_average(c, axis, lo, hi, out):
    """Arithmetic mean of the two cell-centre values either side of each face normal to ``axis``."""
    _face_average(c, out, axis, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])
    return out
