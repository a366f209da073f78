"""Viscous stress with variable viscosity and the Smagorinsky LES eddy viscosity (docs/method.md step 3).

The viscous acceleration of velocity component ``c`` on its faces is the
divergence of ``tau = mu (grad u + grad u^T)`` divided by the face density:
normal stresses use ``mu`` at the cell centres either side, shear stresses the
mean ``mu`` of the four cells around each cell edge. Written in this
conservative form, a jump in viscosity across the interface keeps the
tangential stress continuous.
"""
from __future__ import annotations

import numpy as np

from ..backend import loop_driver, plane_kernel, prange
from ..grid.staggered import spacing3, uniform_spacing


@plane_kernel
def _viscous_cell(uc, ud0, ud1, mu, rho, i, j, k, c, d0, d1, sz, inv_dx2):
    # offsets of the component's own axis and of the two transverse axes
    ci, cj, ck = (1 if c == 0 else 0), (1 if c == 1 else 0), (1 if c == 2 else 0)
    acc = 2.0 * (mu[i, j, k] * (uc[i + ci, j + cj, k + ck] - uc[i, j, k])
                 - mu[i - ci, j - cj, k - ck] * (uc[i, j, k] - uc[i - ci, j - cj, k - ck]))
    for t in range(2):
        d = d0 if t == 0 else d1
        if d == 2 and sz == 0:
            continue
        ud = ud0 if t == 0 else ud1
        di, dj, dk = (1 if d == 0 else 0), (1 if d == 1 else 0), (1 if d == 2 else 0)
        mu_hi = 0.25 * (mu[i - ci, j - cj, k - ck] + mu[i, j, k]
                        + mu[i - ci + di, j - cj + dj, k - ck + dk] + mu[i + di, j + dj, k + dk])
        s_hi = (uc[i + di, j + dj, k + dk] - uc[i, j, k]) \
            + (ud[i + di, j + dj, k + dk] - ud[i + di - ci, j + dj - cj, k + dk - ck])
        mu_lo = 0.25 * (mu[i - ci - di, j - cj - dj, k - ck - dk] + mu[i - di, j - dj, k - dk]
                        + mu[i - ci, j - cj, k - ck] + mu[i, j, k])
        s_lo = (uc[i, j, k] - uc[i - di, j - dj, k - dk]) + (ud[i, j, k] - ud[i - ci, j - cj, k - ck])
        acc += mu_hi * s_hi - mu_lo * s_lo
    rho_f = 0.5 * (rho[i - ci, j - cj, k - ck] + rho[i, j, k])
    return acc * inv_dx2 / rho_f


@plane_kernel
def _viscous_box_cell(uc, ud0, ud1, mu, rho, i, j, k, c, d0, d1, sz, ic, i0, i1):
    """_viscous_cell on box cells: each difference over its own axis' spacing (ic = 1/h_c; i0, i1 = 1/h_d0,
    1/h_d1): d/dx_c (2 mu du_c/dx_c) + sum_d d/dx_d (mu (du_c/dx_d + du_d/dx_c)), over rho_f."""
    ci, cj, ck = (1 if c == 0 else 0), (1 if c == 1 else 0), (1 if c == 2 else 0)
    acc = 2.0 * (mu[i, j, k] * (uc[i + ci, j + cj, k + ck] - uc[i, j, k])
                 - mu[i - ci, j - cj, k - ck] * (uc[i, j, k] - uc[i - ci, j - cj, k - ck])) * ic * ic
    for t in range(2):
        d = d0 if t == 0 else d1
        if d == 2 and sz == 0:
            continue
        ud = ud0 if t == 0 else ud1
        idd = i0 if t == 0 else i1
        di, dj, dk = (1 if d == 0 else 0), (1 if d == 1 else 0), (1 if d == 2 else 0)
        mu_hi = 0.25 * (mu[i - ci, j - cj, k - ck] + mu[i, j, k]
                        + mu[i - ci + di, j - cj + dj, k - ck + dk] + mu[i + di, j + dj, k + dk])
        s_hi = (uc[i + di, j + dj, k + dk] - uc[i, j, k]) * idd \
            + (ud[i + di, j + dj, k + dk] - ud[i + di - ci, j + dj - cj, k + dk - ck]) * ic
        mu_lo = 0.25 * (mu[i - ci - di, j - cj - dj, k - ck - dk] + mu[i - di, j - dj, k - dk]
                        + mu[i - ci, j - cj, k - ck] + mu[i, j, k])
        s_lo = (uc[i, j, k] - uc[i - di, j - dj, k - dk]) * idd + (ud[i, j, k] - ud[i - ci, j - cj, k - ck]) * ic
        acc += (mu_hi * s_hi - mu_lo * s_lo) * idd
    rho_f = 0.5 * (rho[i - ci, j - cj, k - ck] + rho[i, j, k])
    return acc / rho_f


@loop_driver
def _add_viscous(uc, ud0, ud1, mu, rho, out, c, d0, d1, lo0, lo1, lo2, hi0, hi1, hi2, sz, inv_dx2, dt):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                out[i, j, k] += dt * _viscous_cell(uc, ud0, ud1, mu, rho, i, j, k, c, d0, d1, sz, inv_dx2)


@loop_driver
def _add_viscous_box(uc, ud0, ud1, mu, rho, out, c, d0, d1, lo0, lo1, lo2, hi0, hi1, hi2, sz, ic, i0, i1, dt):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                out[i, j, k] += dt * _viscous_box_cell(uc, ud0, ud1, mu, rho, i, j, k, c, d0, d1, sz, ic, i0, i1)


def add_viscous_acceleration(vel, mu, rho, c, dx, dt, lo, hi, sz, out):
    """Add ``dt`` times the viscous acceleration (m/s^2) of component ``c`` to ``out`` on its faces.

    ``vel`` are the three face-velocity arrays (m/s), ``mu`` the cell-centre dynamic
    viscosity (Pa s, LES included), ``rho`` the cell-centre density (kg/m^3); ``dx`` (m) one
    cell size or one per axis (box cells take each difference over its own axis' spacing).
    """
    d0, d1 = [d for d in range(3) if d != c]
    h = spacing3(dx)
    if uniform_spacing(h, sz):
        _add_viscous(vel[c], vel[d0], vel[d1], mu, rho, out, c, d0, d1, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2],
                     sz, 1.0 / (h[0] * h[0]), dt)
    else:
        _add_viscous_box(vel[c], vel[d0], vel[d1], mu, rho, out, c, d0, d1, lo[0], lo[1], lo[2], hi[0], hi[1],
                         hi[2], sz, 1.0 / h[c], 1.0 / h[d0], 1.0 / h[d1], dt)


@plane_kernel
def _strain_rate_norm_cell(u, v, w, i, j, k, sz, ix, iy, iz):
    # |S| = sqrt(2 S_ij S_ij) at the cell centre: normal rates from the two faces,
    # shear rates from central differences of the face velocities averaged to centres;
    # ix, iy, iz = 1 / h per axis
    sxx = (u[i + 1, j, k] - u[i, j, k]) * ix
    syy = (v[i, j + 1, k] - v[i, j, k]) * iy
    szz = (w[i, j, k + sz] - w[i, j, k]) * iz * sz
    hx, hy, hz = 0.25 * ix, 0.25 * iy, 0.25 * iz
    dudy = hy * (u[i, j + 1, k] + u[i + 1, j + 1, k] - u[i, j - 1, k] - u[i + 1, j - 1, k])
    dvdx = hx * (v[i + 1, j, k] + v[i + 1, j + 1, k] - v[i - 1, j, k] - v[i - 1, j + 1, k])
    dudz = hz * (u[i, j, k + sz] + u[i + 1, j, k + sz] - u[i, j, k - sz] - u[i + 1, j, k - sz])
    dwdx = hx * (w[i + 1, j, k] + w[i + 1, j, k + sz] - w[i - 1, j, k] - w[i - 1, j, k + sz]) * sz
    dvdz = hz * (v[i, j, k + sz] + v[i, j + 1, k + sz] - v[i, j, k - sz] - v[i, j + 1, k - sz])
    dwdy = hy * (w[i, j + 1, k] + w[i, j + 1, k + sz] - w[i, j - 1, k] - w[i, j - 1, k + sz]) * sz
    sxy = 0.5 * (dudy + dvdx)
    sxz = 0.5 * (dudz + dwdx)
    syz = 0.5 * (dvdz + dwdy)
    return np.sqrt(2.0 * (sxx * sxx + syy * syy + szz * szz + 2.0 * (sxy * sxy + sxz * sxz + syz * syz)))


@loop_driver
def _add_eddy_viscosity(u, v, w, rho, mu, lo0, lo1, lo2, hi0, hi1, hi2, sz, ix, iy, iz, cs_dx2):
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                mu[i, j, k] += rho[i, j, k] * cs_dx2 * _strain_rate_norm_cell(u, v, w, i, j, k, sz, ix, iy, iz)


def filter_width(dx, sz) -> float:
    """The LES filter width (m): the cell size on cubes, Deardorff's (h_x h_y h_z)^(1/3) (2D: sqrt(h_x h_y))
    on box cells."""
    h = spacing3(dx)
    if uniform_spacing(h, sz):
        return h[0]
    sides = h[:3 if sz else 2]
    return float(np.prod(sides)) ** (1.0 / len(sides))


def add_smagorinsky_viscosity(vel, rho, mu, smagorinsky, dx, lo, hi, sz):
    """Add the Smagorinsky eddy viscosity rho (C_s Delta)^2 |S| (Pa s) to ``mu`` at the interior cell centres;
    ``dx`` (m) one cell size or one per axis, Delta its :func:`filter_width`."""
    u, v, w = vel
    h = spacing3(dx)
    _add_eddy_viscosity(u, v, w, rho, mu, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], sz, 1.0 / h[0], 1.0 / h[1],
                        1.0 / h[2], (smagorinsky * filter_width(dx, sz)) ** 2)
