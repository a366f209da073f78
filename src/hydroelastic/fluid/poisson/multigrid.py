"""Geometric multigrid-preconditioned conjugate gradients (MGPCG) for docs/method.md M5.

Solves A p = b for the variable-density pressure operator of
:mod:`.operator` (M5: div(grad p / rho) = div u*/dt [+ (p - p^n)/(rho c^2 dt^2)]).

Method
------
* Cell-centred hierarchy: each coarsened axis is halved, n_c = ceil(n/2).  For
  odd n the last coarse cell has one fine child; the missing child counts as an
  inactive cell with zero coefficients, zero kappa and zero residual, i.e. the
  coarse cell is "half full".  Periodic axes keep wrapping on every level.
* Which axes a level coarsens (semi-coarsening, :func:`coarsened_axes`): the
  faces normal to axis a carry beta / h_a^2, so on cells longer than they are
  tall (hx = 4 hy) the short axis couples 16 times more strongly.  Point
  Gauss-Seidel then smooths the error only along the strong axes; along a weak
  axis it stays oscillatory, and a coarse grid coarsened along that axis cannot
  represent it (full coarsening: the iteration count grows with the aspect
  ratio).  So each level halves only the axes (with n > 1) whose spacing is
  within a factor sqrt(2) of the smallest spacing of that level, and doubles
  their spacing; the others keep theirs.  Each such level brings the cells
  closer to cubes (4:1 -> 2:1 -> 1:1), from where every axis is coarsened, as
  on cubic cells, whose hierarchy is therefore the full-coarsening one.
* Coarse operator by rediscretisation: a coarse face coefficient is the average
  of the fine faces that make up the coarse face, divided by the coarse spacing
  squared along the face normal (a quarter of the fine beta / h^2 on a coarsened
  axis, unchanged on a kept one); kappa and the dirichlet boundary betas are
  averaged likewise.  (The Galerkin product P^T A P with piecewise-constant P
  would be twice as stiff on smooth modes, which is why rediscretisation
  converges better here.)
* Restriction = average of the child residuals (fused with the residual
  computation, so the fine residual is never stored); prolongation =
  piecewise-constant injection.  Restriction is a positive multiple of P^T.
* Smoother: red-black Gauss-Seidel, nu sweeps red->black before the coarse
  correction and nu sweeps black->red after, each pass in the exact reverse
  order of the pre-smoothing pass, so the V-cycle is a symmetric positive
  definite preconditioner for CG.  A periodic axis of odd length puts two
  cells of the same colour side by side across the wrap; the last x-plane is
  then swept serially after (before, when reversed) the parallel planes, which
  keeps each pass deterministic and its reverse its exact adjoint.
* Coarsest grid (<= ``coarse_cells`` cells): dense inverse, or for the
  singular all-neumann problem the pseudo-inverse (A + s J/n)^-1 - J/(n s).
* The whole CG loop and V-cycle run inside compiled code; the hierarchy lives
  in preallocated flat buffers (one per quantity, levels at offsets), cached on
  the solver object per grid shape, while every coefficient is rebuilt on
  every ``solve`` (the matrix changes every time step).

Singular problems (no dirichlet face, kappa == 0): b is projected onto zero
mean and the zero-mean solution is returned (the warm start's mean is not
kept).  ``SolveInfo.residual`` is then relative to the projected b.
"""
from __future__ import annotations

import math
import time

import numba
import numpy as np

from hydroelastic.backend import FLOAT, loop_driver, prange, serial_kernel
from hydroelastic.grid.staggered import spacing3

from .multigrid_levels import (CONFLICT, CXF, CYF, CZF, NX, NY, NZ, OFF, SIDE, SPLIT, colour_pass, dense_coarse_matrix,
                               first_red_pass, prolong_add, restrict_residual, setup_hierarchy)
from .operator import (apply_flat, check_shapes, fill_fine_coefficients, inverse_squares, is_singular,
                       parse_bc, threaded)
from .solver import SolveInfo

# --------------------------------------------------------------------------
# V-cycle and conjugate gradients
# --------------------------------------------------------------------------
@serial_kernel
def _dense_solve(Ainv, f, u):
    n = f.shape[0]
    for a in range(n):
        s = 0.0
        for b in range(n):
            s += Ainv[a, b] * f[b]
        u[a] = s


@serial_kernel
def vcycle(lv, cw, cs, cb, diag, invd, ubuf, fbuf, Ainv, nu, omega, threed, par):
    """ubuf[level 0] = M^-1 fbuf[level 0]: one symmetric V-cycle from a zero guess."""
    nlev = lv.shape[0]
    # typed values, not literals: with literal arguments Numba compiles colour_pass once per
    # (colour, direction), four copies of the smoother (20 s of a first run's compile, measured)
    RED, BLACK = numba.int64(0), numba.int64(1)
    FORWARD, BACKWARD = numba.boolean(False), numba.boolean(True)
    for lev in range(nlev - 1):
        nx, ny, nz, o = lv[lev, NX], lv[lev, NY], lv[lev, NZ], lv[lev, OFF]
        n = nx * ny * nz
        u, f = ubuf[o:o + n], fbuf[o:o + n]
        a, s, d, iv = cw[o:o + n], cs[o:o + n], diag[o:o + n], invd[o:o + n]
        b = cb[o:o + n] if threed else cb[0:0]
        split = lv[lev, SPLIT]
        for sweep in range(nu):
            if sweep == 0 and lv[lev, CONFLICT] == 0:
                first_red_pass(u, f, iv, nx, ny, nz, par)
            else:
                if sweep == 0:
                    u[:] = 0.0
                colour_pass(u, f, a, s, b, iv, nx, ny, nz, RED, FORWARD, split, threed, par)
            colour_pass(u, f, a, s, b, iv, nx, ny, nz, BLACK, FORWARD, split, threed, par)
        q = lv[lev + 1]
        nc = q[NX] * q[NY] * q[NZ]
        restrict_residual(u, f, a, s, b, d, fbuf[q[OFF]:q[OFF] + nc], nx, ny, nz,
                          q[NX], q[NY], q[NZ], lv[lev, CXF], lv[lev, CYF], lv[lev, CZF], threed, par)
    q = lv[nlev - 1]
    nc = q[NX] * q[NY] * q[NZ]
    _dense_solve(Ainv, fbuf[q[OFF]:q[OFF] + nc], ubuf[q[OFF]:q[OFF] + nc])
    for lev in range(nlev - 2, -1, -1):
        nx, ny, nz, o = lv[lev, NX], lv[lev, NY], lv[lev, NZ], lv[lev, OFF]
        n = nx * ny * nz
        u, f = ubuf[o:o + n], fbuf[o:o + n]
        a, s, iv = cw[o:o + n], cs[o:o + n], invd[o:o + n]
        b = cb[o:o + n] if threed else cb[0:0]
        q = lv[lev + 1]
        nc = q[NX] * q[NY] * q[NZ]
        prolong_add(u, ubuf[q[OFF]:q[OFF] + nc], nx, ny, nz, q[NY], q[NZ],
                    lv[lev, CXF], lv[lev, CYF], lv[lev, CZF], omega, par)
        split = lv[lev, SPLIT]
        for sweep in range(nu):  # exact adjoint of the pre-smoothing: black then red, reversed
            colour_pass(u, f, a, s, b, iv, nx, ny, nz, BLACK, BACKWARD, split, threed, par)
            colour_pass(u, f, a, s, b, iv, nx, ny, nz, RED, BACKWARD, split, threed, par)


@loop_driver
def residual_norm2(b, q, r, par):
    """r = b - q; returns r . r."""
    s = 0.0
    if threaded(b.shape[0], par):
        for c in prange(b.shape[0]):
            v = b[c] - q[c]
            r[c] = v
            s += v * v
    else:
        for c in range(b.shape[0]):
            v = b[c] - q[c]
            r[c] = v
            s += v * v
    return s


@loop_driver
def update_solution(x, r, d, q, alpha, par):
    """x += alpha d, r -= alpha q; returns r . r."""
    s = 0.0
    if threaded(x.shape[0], par):
        for c in prange(x.shape[0]):
            x[c] += alpha * d[c]
            v = r[c] - alpha * q[c]
            r[c] = v
            s += v * v
    else:
        for c in range(x.shape[0]):
            x[c] += alpha * d[c]
            v = r[c] - alpha * q[c]
            r[c] = v
            s += v * v
    return s


@loop_driver
def dot_and_sums(r, z, par):
    """Returns (r . z, sum z, sum r)."""
    rz = 0.0
    sz = 0.0
    sr = 0.0
    if threaded(r.shape[0], par):
        for c in prange(r.shape[0]):
            rz += r[c] * z[c]
            sz += z[c]
            sr += r[c]
    else:
        for c in range(r.shape[0]):
            rz += r[c] * z[c]
            sz += z[c]
            sr += r[c]
    return rz, sz, sr


@loop_driver
def update_direction(d, z, beta, shift, par):
    """d = (z - shift) + beta d."""
    if threaded(d.shape[0], par):
        for c in prange(d.shape[0]):
            d[c] = z[c] - shift + beta * d[c]
    else:
        for c in range(d.shape[0]):
            d[c] = z[c] - shift + beta * d[c]


@serial_kernel
def pcg(x, b, d, q, lv, cw, cs, cb, diag, invd, ubuf, fbuf, Ainv, nu, omega, threed,
        singular, tol, maxiter, par):
    """Preconditioned CG on A x = b until ||r|| <= tol; returns (iterations, ||r||)."""
    nx, ny, nz = lv[0, NX], lv[0, NY], lv[0, NZ]
    n = nx * ny * nz
    r, z = fbuf[0:n], ubuf[0:n]
    b0 = cb[0:n] if threed else cb[0:0]
    apply_flat(x, q, cw[0:n], cs[0:n], b0, diag[0:n], nx, ny, nz, threed, par)
    rr = residual_norm2(b, q, r, par)
    if math.sqrt(rr) <= tol:
        return 0, math.sqrt(rr)
    vcycle(lv, cw, cs, cb, diag, invd, ubuf, fbuf, Ainv, nu, omega, threed, par)
    rz, sz, sr = dot_and_sums(r, z, par)
    # Singular A: the constant part of z is invisible to A; remove it so that
    # the iterate does not drift (r has zero mean up to round-off).
    shift = sz / n if singular else 0.0
    rz -= shift * sr
    update_direction(d, z, 0.0, shift, par)
    for it in range(1, maxiter + 1):
        dq = apply_flat(d, q, cw[0:n], cs[0:n], b0, diag[0:n], nx, ny, nz, threed, par)
        if not dq > 0.0:
            return it, math.sqrt(rr)
        alpha = rz / dq
        rr = update_solution(x, r, d, q, alpha, par)
        if math.sqrt(rr) <= tol:
            return it, math.sqrt(rr)
        vcycle(lv, cw, cs, cb, diag, invd, ubuf, fbuf, Ainv, nu, omega, threed, par)
        rz_new, sz, sr = dot_and_sums(r, z, par)
        shift = sz / n if singular else 0.0
        rz_new -= shift * sr
        update_direction(d, z, rz_new / rz, shift, par)
        rz = rz_new
    return maxiter, math.sqrt(rr)


# --------------------------------------------------------------------------
# Hierarchy layout and the solver object
# --------------------------------------------------------------------------
#: A level coarsens the axes whose spacing is below this factor times the level's smallest one.
#: sqrt(2) sits halfway (in log) between the ratios 1 (coarsen both) and 2 (coarsen the short axis
#: only), so a power-of-two aspect ratio is halved at each level whatever its rounding, and the cells
#: of a level are never more than sqrt(2):1 apart once cubic-ish (couplings within 2:1).
SEMI_COARSENING_RATIO = math.sqrt(2.0)


def coarsened_axes(spacing, live, semi=True):
    """Flags (x, y, z) of the axes one level halves: among the ``live`` ones (n > 1 and coupled),
    those with spacing < SEMI_COARSENING_RATIO * the smallest live spacing (all live ones if not ``semi``)."""
    if not semi or not any(live):
        return [int(v) for v in live]
    h_min = min(h for h, on in zip(spacing, live) if on)
    return [int(on and h < SEMI_COARSENING_RATIO * h_min) for h, on in zip(spacing, live)]


def build_levels(shape, periodic, threed, coarse_cells, spacing=None, semi=True):
    """Integer level table (see the column names above), total cell count and side-array length.

    ``spacing``: the fine cells' (hx, hy, hz) (None: cubic), which picks the coarsened axes of each
    level (:func:`coarsened_axes`; cubic cells coarsen every axis with n > 1).
    """
    rows = []
    nx, ny, nz = shape
    h = [1.0, 1.0, 1.0] if spacing is None else list(spacing3(spacing))
    off = 0
    side_off = 0
    while True:
        cxf, cyf, czf = coarsened_axes(h, [nx > 1, ny > 1, threed and nz > 1], semi)
        last = nx * ny * nz <= coarse_cells or not (cxf or cyf or czf)
        if last:
            cxf = cyf = czf = 0
        odd = [periodic[0] and nx > 1 and nx % 2 == 1, periodic[1] and ny > 1 and ny % 2 == 1,
               threed and periodic[2] and nz > 1 and nz % 2 == 1]
        sides = np.cumsum([0, ny * nz, ny * nz, nx * nz, nx * nz, nx * ny]) + side_off
        side_off = int(sides[-1] + nx * ny)
        rows.append([nx, ny, nz, off, cxf, cyf, czf, int(odd[0]), int(any(odd))] + list(sides))
        off += nx * ny * nz
        if last:
            break
        nx, ny, nz = (nx + 1) // 2 if cxf else nx, (ny + 1) // 2 if cyf else ny, (nz + 1) // 2 if czf else nz
        h = [v * 2.0 if f else v for v, f in zip(h, (cxf, cyf, czf))]
    return np.array(rows, dtype=np.int64), off, side_off


class MGPCGSolver:
    """Multigrid-preconditioned CG for A p = b (the default pressure solver)."""

    name = "mgpcg"

    def __init__(self, nu: int = 1, omega: float = 1.0, coarse_cells: int = 64, series: bool = False,
                 coarsening: str = "semi"):
        """nu: smoothing sweeps per side; omega: coarse-correction scale; coarse_cells: dense size;
        coarsening: "semi" (the axes picked by the cell spacings, :func:`coarsened_axes`) or "full"
        (every axis on every level, whatever the cells' shape; the same on cubic cells)."""
        if coarsening not in ("semi", "full"):
            raise ValueError(f"coarsening must be 'semi' or 'full', got {coarsening!r}")
        self.nu = int(nu)
        self.omega = float(omega)
        self.coarse_cells = int(coarse_cells)
        self.series = bool(series)
        self.coarsening = coarsening
        self._key = None

    def _storage(self, shape, periodic, threed, spacing):
        # the hierarchy depends on the spacings' ratios only
        h_min = min(spacing)
        key = (shape, tuple(periodic), threed, tuple(h / h_min for h in spacing))
        if key != self._key:
            lv, ncell, nside = build_levels(shape, periodic, threed, self.coarse_cells, spacing,
                                            self.coarsening == "semi")
            n0 = int(np.prod(shape))
            self._buf = {name: np.zeros(ncell, dtype=FLOAT)
                         for name in ("cw", "cs", "kap", "diag", "invd", "u", "f")}
            self._buf["cb"] = np.zeros(ncell if threed else 1, dtype=FLOAT)
            self._buf["side"] = np.zeros(nside, dtype=FLOAT)
            for name in ("x", "b", "d", "q"):
                self._buf[name] = np.zeros(n0, dtype=FLOAT)
            self._lv, self._key = lv, key
        return self._lv, self._buf

    def levels(self):
        """Grid sizes (nx, ny, nz) of the hierarchy built by the last solve."""
        return [tuple(int(v) for v in row[:3]) for row in self._lv]

    def solve(self, beta_x, beta_y, beta_z, b, dx, bc, kappa=None, x0=None, rtol=1e-8, maxiter=200):
        """Solve A p = b (p in the units of b*dx^2/beta, Pa for M5) to relative residual rtol.

        ``dx``: one spacing (m, cubic cells) or the cells' (hx, hy, hz).
        """

        t0 = time.perf_counter()
        nx, ny, nz, threed = check_shapes(beta_x, beta_y, beta_z, b.shape)
        periodic, dirichlet = parse_bc(bc, threed)
        singular = is_singular(dirichlet, kappa)
        spacing = spacing3(dx)
        if not threed:
            spacing = spacing[:2] + (spacing[0],)  # z is not coupled in 2D: its spacing plays no part
        lv, B = self._storage((nx, ny, nz), periodic, threed, spacing)
        n = nx * ny * nz
        bx = np.ascontiguousarray(beta_x, dtype=FLOAT)
        by = np.ascontiguousarray(beta_y, dtype=FLOAT)
        bz = np.ascontiguousarray(beta_z, dtype=FLOAT) if threed else np.zeros((1, 1, 1))
        kp = np.zeros((nx, ny, nz)) if kappa is None else np.ascontiguousarray(kappa, dtype=FLOAT)
        fill_fine_coefficients(bx, by, bz, kp, *inverse_squares(spacing), periodic, dirichlet, threed,
                               B["cw"][:n], B["cs"][:n], B["cb"][:n] if threed else B["cb"][:0],
                               B["kap"][:n], B["side"], lv[0, SIDE:SIDE + 6])
        setup_hierarchy(lv, B["cw"], B["cs"], B["cb"], B["kap"], B["diag"], B["invd"], B["side"], threed, self.series)
        q = lv[-1]
        o, m = int(q[OFF]), int(q[NX] * q[NY] * q[NZ])
        A = dense_coarse_matrix(B["cw"][o:o + m], B["cs"][o:o + m],
                                B["cb"][o:o + m] if threed else B["cb"][:0],
                                B["diag"][o:o + m], int(q[NX]), int(q[NY]), int(q[NZ]), threed)
        if singular:
            s = max(float(np.mean(np.diag(A))), 1e-300)
            Ainv = np.linalg.inv(A + s / m) - 1.0 / (m * s)
        else:
            Ainv = np.linalg.inv(A)
        t1 = time.perf_counter()

        par = numba.get_num_threads() > 1  # threads for loops over >= PARALLEL_MIN_CELLS cells
        rhs, x = B["b"], B["x"]
        rhs[:] = np.asarray(b, dtype=FLOAT).ravel()
        if singular:
            rhs -= rhs.mean()  # compatibility: only the zero-mean part of b is in range(A)
        bnorm = float(np.linalg.norm(rhs))
        if x0 is None:
            x[:] = 0.0
        else:
            x[:] = np.asarray(x0, dtype=FLOAT).ravel()
        if bnorm == 0.0:
            x[:] = 0.0
            return SolveInfo(np.zeros((nx, ny, nz)), 0, 0.0, True, t1 - t0, time.perf_counter() - t1)
        it, _ = pcg(x, rhs, B["d"], B["q"], lv, B["cw"], B["cs"], B["cb"], B["diag"], B["invd"],
                    B["u"], B["f"], Ainv, self.nu, self.omega, threed, singular, rtol * bnorm, int(maxiter), par)
        if singular:
            x -= x.mean()
        # true residual, not the recursively updated one
        q0 = B["q"]
        apply_flat(x, q0, B["cw"][:n], B["cs"][:n], B["cb"][:n] if threed else B["cb"][:0],
                   B["diag"][:n], nx, ny, nz, threed, par)
        res = float(np.linalg.norm(rhs - q0)) / bnorm
        p = x.reshape(nx, ny, nz).copy()
        t2 = time.perf_counter()
        return SolveInfo(p, int(it), res, bool(res <= rtol * (1.0 + 1e-6)), t1 - t0, t2 - t1)
