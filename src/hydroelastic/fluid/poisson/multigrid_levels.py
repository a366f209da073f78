"""The multigrid's level kernels (:mod:`.multigrid`): red-black Gauss-Seidel, restriction and prolongation,
and the coarse levels' coefficients by rediscretisation.

Every level of the hierarchy lives in flat buffers at an offset; the integer table ``lv`` holds each
level's sizes, offset and coarsening flags (its column names below). The method (smoother order,
transfer operators, rediscretised coarse operator) is described in :mod:`.multigrid`.
"""
from __future__ import annotations

import numpy as np

from hydroelastic.backend import cell_kernel, loop_driver, loop_index, plane_kernel, prange, serial_kernel

from .operator import fill_diagonal, neighbour_sum, neighbour_sum_2d, threaded

# Columns of the per-level integer table ``lv``.
NX, NY, NZ, OFF, CXF, CYF, CZF, SPLIT, CONFLICT, SIDE = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
_NCOL = SIDE + 6


# --------------------------------------------------------------------------
# Red-black Gauss-Seidel
# --------------------------------------------------------------------------
@plane_kernel
def _gs_plane_2d(u, f, cw, cs, invd, i, nx, ny, colour, reverse):
    """One colour of x-plane i (nz == 1): u_c = (f_c + sum c_f u_nb) / d_c."""
    base = i * ny
    bm = (i - 1) * ny if i > 0 else (nx - 1) * ny
    bp = (i + 1) * ny if i < nx - 1 else 0
    j0 = (colour + i) & 1
    nj = (ny - j0 + 1) // 2
    for t in range(nj):
        j = j0 + 2 * t if not reverse else j0 + 2 * (nj - 1 - t)
        c = base + j
        jm = c - 1 if j > 0 else base + ny - 1
        jp = c + 1 if j < ny - 1 else base
        u[c] = (f[c] + cw[c] * u[bm + j] + cw[bp + j] * u[bp + j]
                + cs[c] * u[jm] + cs[jp] * u[jp]) * invd[c]


@cell_kernel
def _gs_plane_3d(u, f, cw, cs, cb, invd, i, nx, ny, nz, colour, reverse):
    """One colour of x-plane i in 3D, rows in j, red-black stride 2 in k."""
    sx = ny * nz
    for tj in range(ny):
        j = tj if not reverse else ny - 1 - tj
        base = (i * ny + j) * nz
        bm = base - sx if i > 0 else base + (nx - 1) * sx
        bp = base + sx if i < nx - 1 else base - (nx - 1) * sx
        bs = base - nz if j > 0 else base + (ny - 1) * nz
        bn = base + nz if j < ny - 1 else base - (ny - 1) * nz
        k0 = (colour + i + j) & 1
        nk = (nz - k0 + 1) // 2
        for t in range(nk):
            k = k0 + 2 * t if not reverse else k0 + 2 * (nk - 1 - t)
            c = base + k
            km = c - 1 if k > 0 else base + nz - 1
            kp = c + 1 if k < nz - 1 else base
            u[c] = (f[c] + cw[c] * u[bm + k] + cw[bp + k] * u[bp + k]
                    + cs[c] * u[bs + k] + cs[bn + k] * u[bn + k]
                    + cb[c] * u[km] + cb[kp] * u[kp]) * invd[c]


@plane_kernel
def _gs_plane(u, f, cw, cs, cb, invd, i, nx, ny, nz, colour, reverse, threed):
    if threed:
        _gs_plane_3d(u, f, cw, cs, cb, invd, i, nx, ny, nz, colour, reverse)
    else:
        _gs_plane_2d(u, f, cw, cs, invd, i, nx, ny, colour, reverse)


@loop_driver
def colour_pass(u, f, cw, cs, cb, invd, nx, ny, nz, colour, reverse, split, threed, par):
    """One Gauss-Seidel pass over the cells with (i+j+k) % 2 == colour (u in Pa)."""
    npar = nx - split
    if reverse and split:
        _gs_plane(u, f, cw, cs, cb, invd, nx - 1, nx, ny, nz, colour, reverse, threed)
    if threaded(nx * ny * nz, par):
        for i in prange(npar):
            _gs_plane(u, f, cw, cs, cb, invd, loop_index(i), nx, ny, nz, colour, reverse, threed)
    else:
        for i in range(npar):
            _gs_plane(u, f, cw, cs, cb, invd, loop_index(i), nx, ny, nz, colour, reverse, threed)
    if split and not reverse:
        _gs_plane(u, f, cw, cs, cb, invd, nx - 1, nx, ny, nz, colour, reverse, threed)


@cell_kernel
def _init_plane_3d(u, f, invd, i, ny, nz):
    for j in range(ny):
        for k in range(nz):
            c = (i * ny + j) * nz + k
            u[c] = f[c] * invd[c] if ((i + j + k) & 1) == 0 else 0.0


@plane_kernel
def _init_plane(u, f, invd, i, ny, nz):
    if nz == 1:  # 2D: the row loop inlined without the length-1 k loop
        for j in range(ny):
            c = i * ny + j
            u[c] = f[c] * invd[c] if ((i + j) & 1) == 0 else 0.0
    else:
        _init_plane_3d(u, f, invd, i, ny, nz)


@loop_driver
def first_red_pass(u, f, invd, nx, ny, nz, par):
    """Red pass from a zero guess (red u = f/d, black u = 0), no read of u."""
    if threaded(nx * ny * nz, par):
        for i in prange(nx):
            _init_plane(u, f, invd, loop_index(i), ny, nz)
    else:
        for i in range(nx):
            _init_plane(u, f, invd, loop_index(i), ny, nz)


# --------------------------------------------------------------------------
# Transfer between levels
# --------------------------------------------------------------------------
@plane_kernel
def _restrict_plane_2d(u, f, cw, cs, diag, fc, I, nx, ny, nyc, cxf, cyf, w):
    """2D (nz == 1) coarse plane I of restrict_residual: the same sums in the same order without
    the length-1 k loops."""
    for J in range(nyc):
        s = 0.0
        for a in range(1 + cxf):
            i = (I << cxf) + a
            if i < nx:
                for b in range(1 + cyf):
                    j = (J << cyf) + b
                    if j < ny:
                        c = i * ny + j
                        s += f[c] - diag[c] * u[c] + neighbour_sum_2d(u, cw, cs, i, j, nx, ny)
        fc[I * nyc + J] = s * w


@cell_kernel
def _restrict_plane_3d(u, f, cw, cs, cb, diag, fc, I, nx, ny, nz, nyc, nzc, cxf, cyf, czf, w, threed):
    sx = ny * nz
    for J in range(nyc):
        for K in range(nzc):
            s = 0.0
            for a in range(1 + cxf):
                i = (I << cxf) + a
                if i < nx:
                    for b in range(1 + cyf):
                        j = (J << cyf) + b
                        if j < ny:
                            for e in range(1 + czf):
                                k = (K << czf) + e
                                if k < nz:
                                    c = (i * ny + j) * nz + k
                                    s += f[c] - diag[c] * u[c] + neighbour_sum(
                                        u, cw, cs, cb, c, sx, nz, i, j, k, nx, ny, nz, threed)
            fc[(I * nyc + J) * nzc + K] = s * w


@plane_kernel
def _restrict_plane(u, f, cw, cs, cb, diag, fc, I, nx, ny, nz, nyc, nzc, cxf, cyf, czf, w, threed):
    if threed:
        _restrict_plane_3d(u, f, cw, cs, cb, diag, fc, I, nx, ny, nz, nyc, nzc, cxf, cyf, czf, w, threed)
    else:
        _restrict_plane_2d(u, f, cw, cs, diag, fc, I, nx, ny, nyc, cxf, cyf, w)


@loop_driver
def restrict_residual(u, f, cw, cs, cb, diag, fc, nx, ny, nz, nxc, nyc, nzc, cxf, cyf, czf, threed, par):
    """Coarse right-hand side = average over children of the fine residual f - A u."""
    w = 1.0 / (1 << (cxf + cyf + czf))
    if threaded(nx * ny * nz, par):
        for I in prange(nxc):
            _restrict_plane(u, f, cw, cs, cb, diag, fc, loop_index(I), nx, ny, nz, nyc, nzc, cxf, cyf, czf, w, threed)
    else:
        for I in range(nxc):
            _restrict_plane(u, f, cw, cs, cb, diag, fc, loop_index(I), nx, ny, nz, nyc, nzc, cxf, cyf, czf, w, threed)


@cell_kernel
def _prolong_plane_3d(u, uc, i, ny, nz, nyc, nzc, cxf, cyf, czf, omega):
    I = i >> cxf
    for j in range(ny):
        J = j >> cyf
        for k in range(nz):
            u[(i * ny + j) * nz + k] += omega * uc[(I * nyc + J) * nzc + (k >> czf)]


@plane_kernel
def _prolong_plane(u, uc, i, ny, nz, nyc, nzc, cxf, cyf, czf, omega):
    if nz == 1:  # 2D: the row loop inlined without the length-1 k loop
        I = i >> cxf
        for j in range(ny):
            u[i * ny + j] += omega * uc[I * nyc + (j >> cyf)]
    else:
        _prolong_plane_3d(u, uc, i, ny, nz, nyc, nzc, cxf, cyf, czf, omega)


@loop_driver
def prolong_add(u, uc, nx, ny, nz, nyc, nzc, cxf, cyf, czf, omega, par):
    """u += omega * (piecewise-constant injection of the coarse correction uc)."""
    if threaded(nx * ny * nz, par):
        for i in prange(nx):
            _prolong_plane(u, uc, loop_index(i), ny, nz, nyc, nzc, cxf, cyf, czf, omega)
    else:
        for i in range(nx):
            _prolong_plane(u, uc, loop_index(i), ny, nz, nyc, nzc, cxf, cyf, czf, omega)


# --------------------------------------------------------------------------
# Coarse-level coefficients (set-up)
# --------------------------------------------------------------------------
@cell_kernel
def _series(a, c, s, has_lo, has_hi):
    """Face coefficient a[c] combined in series with its normal neighbours (1/4, 1/2, 1/4)."""
    a0 = a[c]
    am = a[c - s] if has_lo else a0
    ap = a[c + s] if has_hi else a0
    if a0 <= 0.0 or am <= 0.0 or ap <= 0.0:
        return a0
    return 2.0 / (0.5 / am + 1.0 / a0 + 0.5 / ap)


@loop_driver
def coarsen_coefficients(cw, cs, cb, kap, cwc, csc, cbc, kapc, nx, ny, nz, nxc, nyc, nzc,
                         cxf, cyf, czf, threed, series):
    """Coarse face coefficients (beta/h_c^2) and kappa as averages over the fine children."""
    sx_f = 0.25 if cxf else 1.0  # (h_fine / h_coarse)^2 along the face normal
    sy_f = 0.25 if cyf else 1.0
    sz_f = 0.25 if czf else 1.0
    wx = sx_f / (1 << (cyf + czf))
    wy = sy_f / (1 << (cxf + czf))
    wz = sz_f / (1 << (cxf + cyf))
    wk = 1.0 / (1 << (cxf + cyf + czf))
    sx = ny * nz
    for I in prange(nxc):
        i0 = I << cxf
        for J in range(nyc):
            j0 = J << cyf
            for K in range(nzc):
                k0 = K << czf
                C = (I * nyc + J) * nzc + K
                sw = 0.0
                ss = 0.0
                sb = 0.0
                sk = 0.0
                for a in range(1 + cxf):
                    i = i0 + a
                    if i < nx:
                        for b in range(1 + cyf):
                            j = j0 + b
                            if j < ny:
                                for e in range(1 + czf):
                                    k = k0 + e
                                    if k < nz:
                                        c = (i * ny + j) * nz + k
                                        sk += kap[c]
                                        # only the children on the coarse low face count
                                        if a == 0:
                                            if series and cxf:
                                                sw += _series(cw, c, sx, i > 0, i + 1 < nx)
                                            else:
                                                sw += cw[c]
                                        if b == 0:
                                            if series and cyf:
                                                ss += _series(cs, c, nz, j > 0, j + 1 < ny)
                                            else:
                                                ss += cs[c]
                                        if threed and e == 0:
                                            if series and czf:
                                                sb += _series(cb, c, 1, k > 0, k + 1 < nz)
                                            else:
                                                sb += cb[c]
                # a coarse axis of one cell would couple the cell to itself
                cwc[C] = sw * wx if nxc > 1 else 0.0
                csc[C] = ss * wy if nyc > 1 else 0.0
                if threed:
                    cbc[C] = sb * wz if nzc > 1 else 0.0
                kapc[C] = sk * wk


@serial_kernel
def _coarsen_side(side, fo, co, n1, n2, n1c, n2c, c1, c2, scale):
    w = scale / (1 << (c1 + c2))
    for A in range(n1c):
        for B in range(n2c):
            s = 0.0
            for a in range(1 + c1):
                p = (A << c1) + a
                if p < n1:
                    for b in range(1 + c2):
                        q = (B << c2) + b
                        if q < n2:
                            s += side[fo + p * n2 + q]
            side[co + A * n2c + B] = s * w


@serial_kernel
def setup_hierarchy(lv, cw, cs, cb, kap, diag, invd, side, threed, series):
    """Fill coarse coefficients, side terms and diagonals of levels 1.. from level 0."""
    nlev = lv.shape[0]
    for lev in range(nlev):
        nx, ny, nz, o = lv[lev, NX], lv[lev, NY], lv[lev, NZ], lv[lev, OFF]
        n = nx * ny * nz
        if lev > 0:
            p = lev - 1
            fx, fy, fz, fo = lv[p, NX], lv[p, NY], lv[p, NZ], lv[p, OFF]
            cxf, cyf, czf = lv[p, CXF], lv[p, CYF], lv[p, CZF]
            nf = fx * fy * fz
            ob = o if threed else 0
            nb = n if threed else 0
            fob = fo if threed else 0
            nfb = nf if threed else 0
            coarsen_coefficients(cw[fo:fo + nf], cs[fo:fo + nf], cb[fob:fob + nfb], kap[fo:fo + nf],
                                 cw[o:o + n], cs[o:o + n], cb[ob:ob + nb], kap[o:o + n],
                                 fx, fy, fz, nx, ny, nz, cxf, cyf, czf, threed, series)
            fs = lv[p, SIDE:SIDE + 6]
            cs_ = lv[lev, SIDE:SIDE + 6]
            for s in range(2):  # x sides span (y, z), y sides (x, z), z sides (x, y)
                _coarsen_side(side, fs[s], cs_[s], fy, fz, ny, nz, cyf, czf, 0.25 if cxf else 1.0)
                _coarsen_side(side, fs[2 + s], cs_[2 + s], fx, fz, nx, nz, cxf, czf, 0.25 if cyf else 1.0)
                _coarsen_side(side, fs[4 + s], cs_[4 + s], fx, fy, nx, ny, cxf, cyf, 0.25 if czf else 1.0)
        ob = o if threed else 0
        nb = n if threed else 0
        fill_diagonal(nx, ny, nz, threed, cw[o:o + n], cs[o:o + n], cb[ob:ob + nb], kap[o:o + n],
                      side, lv[lev, SIDE:SIDE + 6], diag[o:o + n], invd[o:o + n])


@serial_kernel
def dense_coarse_matrix(cw, cs, cb, diag, nx, ny, nz, threed):
    """Dense copy of the coarsest operator (same units as A)."""
    n = nx * ny * nz
    A = np.zeros((n, n))
    sx = ny * nz
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                c = (i * ny + j) * nz + k
                A[c, c] += diag[c]
                im = c - sx if i > 0 else c + (nx - 1) * sx
                ip = c + sx if i < nx - 1 else c - (nx - 1) * sx
                jm = c - nz if j > 0 else c + (ny - 1) * nz
                jp = c + nz if j < ny - 1 else c - (ny - 1) * nz
                A[c, im] -= cw[c]
                A[c, ip] -= cw[ip]
                A[c, jm] -= cs[c]
                A[c, jp] -= cs[jp]
                if threed:
                    km = c - 1 if k > 0 else c + nz - 1
                    kp = c + 1 if k < nz - 1 else c - nz + 1
                    A[c, km] -= cb[c]
                    A[c, kp] -= cb[kp]
    return A
