"""The discrete variable-density pressure operator A of docs/method.md equation M5.

M5 reads  div(grad p / rho) = div u*/dt [+ (p - p^n)/(rho c^2 dt^2)].  Written
with the sign that makes it symmetric positive (semi-)definite, the cell-centred
finite-volume form on a uniform grid of box cells of sides (hx, hy, hz) is

    (A p)_c = sum_a (1/h_a^2) sum_{f normal to a} beta_f (p_c - p_nb(f)) + kappa_c p_c,

the flux through a face, beta (p_c - p_nb) / h_a times its area, divided by the
cell volume: the area over the volume is 1/h_a, so each axis' faces carry
1/h_a^2 (one 1/dx^2 on cubic cells).  beta = 1/rho on the faces (m^3/kg) and
kappa >= 0 is the compressibility term (1/(rho c^2 dt^2)).  ``A p`` then has
units of beta*p/m^2 (1/s^2 when p is in Pa), and the right-hand side stays the
cell's divergence / dt whatever the cell shape.

``dx`` is one spacing (cubic cells) or the three (hx, hy, hz) (see
:func:`hydroelastic.grid.staggered.spacing3`); on cubic cells every axis uses the same 1/(dx*dx), so
either form gives the same numbers bit for bit.

Storage used by the compiled kernels (here and in :mod:`.multigrid`): every
cell-shaped array is flattened in C order, cell (i, j, k) at
``c = (i*ny + j)*nz + k``.  Face coefficients are stored *per cell, on its low
face*: ``cw[c]`` is the x-face between cells i-1 and i, already divided by dx^2.
The high face of cell c is the low face of its (wrapped) neighbour, so one index
serves both the neighbour value and the coefficient.  On non-periodic axes the
boundary face coefficient is stored as 0, which makes the wrapped neighbour drop
out; this is why the kernels never branch on boundary conditions.  Dirichlet
faces add ``2 beta / h_a^2`` to the diagonal through six per-side arrays.
"""
from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

from hydroelastic.backend import FLOAT, cell_kernel, loop_driver, loop_index, plane_kernel, prange
from hydroelastic.grid.staggered import spacing3

_KINDS = ("neumann", "dirichlet", "periodic")

#: Loops over fewer cells than this run serially: a parallel launch costs more.
PARALLEL_MIN_CELLS = 4096


@cell_kernel
def threaded(n, par):
    """True when a loop over n cells should run in threads: enough cells and par (more than one
    thread in use, numba.get_num_threads() > 1, passed in: calling it here would stop caching)."""
    # With one thread a prange loop still runs as a separately compiled gufunc whose body cannot
    # prove its indices non-negative: it does not vectorise, and its plain loop twin is up to
    # 10x faster (measured on a 96-cell row).
    return n >= PARALLEL_MIN_CELLS and par


def parse_bc(bc, threed: bool):
    """Return (periodic[3], dirichlet[6]) flags from ``bc`` (dimensionless booleans).

    ``dirichlet`` is ordered (x-lo, x-hi, y-lo, y-hi, z-lo, z-hi).  In 2D the
    z axis is never coupled, whatever ``bc`` says for it.
    """
    axes = list(bc)
    if len(axes) == 2:
        axes.append(("neumann", "neumann"))
    if len(axes) != 3:
        raise ValueError("bc needs one (low, high) pair per axis")
    periodic = np.zeros(3, dtype=np.bool_)
    dirichlet = np.zeros(6, dtype=np.bool_)
    for a, sides in enumerate(axes):
        if isinstance(sides, str):
            sides = (sides, sides)
        lo, hi = (s.lower() for s in sides)
        for s in (lo, hi):
            if s not in _KINDS:
                raise ValueError(f"unknown boundary condition {s!r}")
        if (lo == "periodic") != (hi == "periodic"):
            raise ValueError("periodic must be set on both sides of an axis")
        if a == 2 and not threed:
            continue  # 2D: no z-coupling, the z axis is neumann-like
        periodic[a] = lo == "periodic"
        dirichlet[2 * a] = lo == "dirichlet"
        dirichlet[2 * a + 1] = hi == "dirichlet"
    return periodic, dirichlet


def check_shapes(beta_x, beta_y, beta_z, b_shape):
    """Validate face-array shapes against the cell shape; return (nx, ny, nz, threed)."""
    nx, ny, nz = b_shape
    if beta_x.shape != (nx + 1, ny, nz) or beta_y.shape != (nx, ny + 1, nz):
        raise ValueError("beta_x must be (nx+1, ny, nz) and beta_y (nx, ny+1, nz)")
    threed = nz > 1
    if threed and (beta_z is None or beta_z.shape != (nx, ny, nz + 1)):
        raise ValueError("beta_z must be (nx, ny, nz+1) in 3D")
    return nx, ny, nz, threed


def inverse_squares(dx) -> tuple[float, float, float]:
    """(1/hx^2, 1/hy^2, 1/hz^2) in 1/m^2: each the same 1.0 / (h * h) a cubic grid computes."""
    return tuple(1.0 / (h * h) for h in spacing3(dx))


def is_singular(dirichlet, kappa) -> bool:
    """True when A has the constants as null space (no dirichlet face, kappa == 0)."""
    return (not dirichlet.any()) and (kappa is None or not np.any(kappa > 0.0))


# --------------------------------------------------------------------------
# Level-0 coefficients from the face betas
# --------------------------------------------------------------------------
@loop_driver
def fill_fine_coefficients(beta_x, beta_y, beta_z, kappa, inv_hx2, inv_hy2, inv_hz2, periodic, dirichlet,
                           threed, cw, cs, cb, kap, side, side_off):
    """Fill low-face coefficients (beta / h_a^2 for the faces normal to axis a), kappa and dirichlet side terms."""
    nx, ny, nz = kappa.shape
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                c = (i * ny + j) * nz + k
                kap[c] = kappa[i, j, k]
                # Face 0 couples cell 0 with cell n-1 only on a periodic axis
                # (and not when n == 1: the cell would couple to itself).
                if i > 0 or (periodic[0] and nx > 1):
                    cw[c] = beta_x[i, j, k] * inv_hx2
                else:
                    cw[c] = 0.0
                if j > 0 or (periodic[1] and ny > 1):
                    cs[c] = beta_y[i, j, k] * inv_hy2
                else:
                    cs[c] = 0.0
                if threed:
                    if k > 0 or (periodic[2] and nz > 1):
                        cb[c] = beta_z[i, j, k] * inv_hz2
                    else:
                        cb[c] = 0.0
    # Dirichlet p = 0 on the face, ghost half a cell out: 2 beta / h_a^2.
    for j in range(ny):
        for k in range(nz):
            m = j * nz + k
            side[side_off[0] + m] = 2.0 * beta_x[0, j, k] * inv_hx2 if dirichlet[0] else 0.0
            side[side_off[1] + m] = 2.0 * beta_x[nx, j, k] * inv_hx2 if dirichlet[1] else 0.0
    for i in range(nx):
        for k in range(nz):
            m = i * nz + k
            side[side_off[2] + m] = 2.0 * beta_y[i, 0, k] * inv_hy2 if dirichlet[2] else 0.0
            side[side_off[3] + m] = 2.0 * beta_y[i, ny, k] * inv_hy2 if dirichlet[3] else 0.0
    for i in range(nx):
        for j in range(ny):
            m = i * ny + j
            lo = 0.0
            hi = 0.0
            if threed:
                if dirichlet[4]:
                    lo = 2.0 * beta_z[i, j, 0] * inv_hz2
                if dirichlet[5]:
                    hi = 2.0 * beta_z[i, j, nz] * inv_hz2
            side[side_off[4] + m] = lo
            side[side_off[5] + m] = hi


@loop_driver
def fill_diagonal(nx, ny, nz, threed, cw, cs, cb, kap, side, side_off, diag, invd):
    """Diagonal of A (1/s^2 per Pa) = sum of face coefficients + kappa + dirichlet terms."""
    for i in prange(nx):
        ip = i + 1 if i < nx - 1 else 0
        for j in range(ny):
            jp = j + 1 if j < ny - 1 else 0
            for k in range(nz):
                c = (i * ny + j) * nz + k
                d = cw[c] + cw[(ip * ny + j) * nz + k] + cs[c] + cs[(i * ny + jp) * nz + k] + kap[c]
                if threed:
                    kp = k + 1 if k < nz - 1 else 0
                    d += cb[c] + cb[(i * ny + j) * nz + kp]
                if i == 0:
                    d += side[side_off[0] + j * nz + k]
                if i == nx - 1:
                    d += side[side_off[1] + j * nz + k]
                if j == 0:
                    d += side[side_off[2] + i * nz + k]
                if j == ny - 1:
                    d += side[side_off[3] + i * nz + k]
                if threed:
                    if k == 0:
                        d += side[side_off[4] + i * ny + j]
                    if k == nz - 1:
                        d += side[side_off[5] + i * ny + j]
                diag[c] = d
                # An isolated cell (n = 1 everywhere, singular) has d = 0.
                invd[c] = 1.0 / d if d > 0.0 else 0.0


# --------------------------------------------------------------------------
# Applying A (and the residual) on flat arrays
# --------------------------------------------------------------------------
@cell_kernel
def neighbour_sum(u, cw, cs, cb, c, sx, sy, i, j, k, nx, ny, nz, threed):
    """Sum over faces of coefficient * neighbour value (same units as A p)."""
    im = c - sx if i > 0 else c + (nx - 1) * sx
    ip = c + sx if i < nx - 1 else c - (nx - 1) * sx
    jm = c - sy if j > 0 else c + (ny - 1) * sy
    jp = c + sy if j < ny - 1 else c - (ny - 1) * sy
    s = cw[c] * u[im] + cw[ip] * u[ip] + cs[c] * u[jm] + cs[jp] * u[jp]
    if threed:
        km = c - 1 if k > 0 else c + nz - 1
        kp = c + 1 if k < nz - 1 else c - nz + 1
        s += cb[c] * u[km] + cb[kp] * u[kp]
    return s


@plane_kernel
def neighbour_sum_2d(u, cw, cs, i, j, nx, ny):
    """neighbour_sum at cell (i, j) of a 2D (nz == 1) grid: the same terms in the same order, inlined
    and without the k offsets (the 2D rows of A u and of the restriction run 3-4x faster, measured)."""
    c = i * ny + j
    im = c - ny if i > 0 else c + (nx - 1) * ny
    ip = c + ny if i < nx - 1 else c - (nx - 1) * ny
    jm = c - 1 if j > 0 else c + ny - 1
    jp = c + 1 if j < ny - 1 else c - ny + 1
    return cw[c] * u[im] + cw[ip] * u[ip] + cs[c] * u[jm] + cs[jp] * u[jp]


@plane_kernel
def _apply_plane_2d(u, out, cw, cs, diag, i, nx, ny):
    """2D (nz == 1) plane i of A u, without the length-1 k loop."""
    dot = 0.0
    for j in range(ny):
        c = i * ny + j
        v = diag[c] * u[c] - neighbour_sum_2d(u, cw, cs, i, j, nx, ny)
        out[c] = v
        dot += u[c] * v
    return dot


@cell_kernel
def _apply_plane_3d(u, out, cw, cs, cb, diag, i, nx, ny, nz, threed):
    dot = 0.0
    for j in range(ny):
        for k in range(nz):
            c = (i * ny + j) * nz + k
            v = diag[c] * u[c] - neighbour_sum(u, cw, cs, cb, c, ny * nz, nz, i, j, k, nx, ny, nz, threed)
            out[c] = v
            dot += u[c] * v
    return dot


@plane_kernel
def _apply_plane(u, out, cw, cs, cb, diag, i, nx, ny, nz, threed):
    if threed:
        return _apply_plane_3d(u, out, cw, cs, cb, diag, i, nx, ny, nz, threed)
    return _apply_plane_2d(u, out, cw, cs, diag, i, nx, ny)


@loop_driver
def apply_flat(u, out, cw, cs, cb, diag, nx, ny, nz, threed, par):
    """out = A u on flat arrays; returns u . A u (units of A p times p)."""
    dot = 0.0
    if threaded(nx * ny * nz, par):
        for i in prange(nx):
            dot += _apply_plane(u, out, cw, cs, cb, diag, loop_index(i), nx, ny, nz, threed)
    else:
        for i in range(nx):
            dot += _apply_plane(u, out, cw, cs, cb, diag, loop_index(i), nx, ny, nz, threed)
    return dot


def fine_level_arrays(beta_x, beta_y, beta_z, dx, bc, kappa, arrays=None):
    """Build the level-0 flat coefficient arrays of A; returns a dict of arrays (1/(m^2) units).

    ``dx``: one spacing (m) or (hx, hy, hz).
    """
    nx, ny, nz = beta_y.shape[0], beta_x.shape[1], beta_x.shape[2]
    threed = nz > 1
    periodic, dirichlet = parse_bc(bc, threed)
    n = nx * ny * nz
    if arrays is None:
        arrays = {name: np.empty(n, dtype=FLOAT) for name in ("cw", "cs", "cb", "kap", "diag", "invd")}
        arrays["side"] = np.empty(2 * (ny * nz + nx * nz + nx * ny), dtype=FLOAT)
    side_off = np.cumsum([0, ny * nz, ny * nz, nx * nz, nx * nz, nx * ny]).astype(np.int64)
    bx = np.ascontiguousarray(beta_x, dtype=FLOAT)
    by = np.ascontiguousarray(beta_y, dtype=FLOAT)
    bz = np.ascontiguousarray(beta_z if threed else np.zeros((1, 1, 1)), dtype=FLOAT)
    kp = np.zeros((nx, ny, nz), dtype=FLOAT) if kappa is None else np.ascontiguousarray(kappa, dtype=FLOAT)
    inv_hx2, inv_hy2, inv_hz2 = inverse_squares(dx)
    fill_fine_coefficients(bx, by, bz, kp, inv_hx2, inv_hy2, inv_hz2, periodic, dirichlet, threed,
                           arrays["cw"], arrays["cs"], arrays["cb"], arrays["kap"],
                           arrays["side"], side_off)
    fill_diagonal(nx, ny, nz, threed, arrays["cw"], arrays["cs"], arrays["cb"], arrays["kap"],
                  arrays["side"], side_off, arrays["diag"], arrays["invd"])
    return arrays


def apply_operator(beta_x, beta_y, beta_z, p, dx, bc, kappa=None):
    """Return A p on the cell grid (p in Pa, dx in m: one spacing or (hx, hy, hz); beta in m^3/kg -> A p in 1/s^2)."""
    nx, ny, nz, threed = check_shapes(beta_x, beta_y, beta_z, p.shape)
    arr = fine_level_arrays(beta_x, beta_y, beta_z, dx, bc, kappa)
    u = np.ascontiguousarray(p, dtype=FLOAT).ravel()
    out = np.empty_like(u)
    apply_flat(u, out, arr["cw"], arr["cs"], arr["cb"], arr["diag"], nx, ny, nz, threed, numba.get_num_threads() > 1)
    return out.reshape(nx, ny, nz)


def assemble_matrix(beta_x, beta_y, beta_z, dx, bc, kappa=None):
    """Return A as a scipy CSR matrix over flattened cells (C order), entries in 1/m^2 * beta.

    ``dx``: one spacing (m) or (hx, hy, hz); the faces normal to axis a carry beta / h_a^2.
    """
    nx, ny, nz = beta_y.shape[0], beta_x.shape[1], beta_x.shape[2]
    threed = nz > 1
    periodic, dirichlet = parse_bc(bc, threed)
    n = nx * ny * nz
    index = np.arange(n).reshape(nx, ny, nz)
    inv_h2 = inverse_squares(dx)
    rows, cols, vals = [], [], []
    diag = np.zeros(n) if kappa is None else np.asarray(kappa, dtype=float).ravel().copy()
    faces = [(0, beta_x), (1, beta_y)] + ([(2, beta_z)] if threed else [])
    for axis, beta in faces:
        inv_dx2 = inv_h2[axis]
        m = index.shape[axis]
        beta = np.asarray(beta, dtype=float)
        # interior faces 1..m-1 join cells f-1 and f
        take = lambda a, s: np.take(a, s, axis=axis)  # noqa: E731
        lo_cells = [take(index, np.arange(0, m - 1))]
        hi_cells = [take(index, np.arange(1, m))]
        coef = [take(beta, np.arange(1, m)) * inv_dx2]
        if periodic[axis] and m > 1:
            lo_cells.append(take(index, [m - 1]))
            hi_cells.append(take(index, [0]))
            coef.append(take(beta, [0]) * inv_dx2)
        a = np.concatenate([x.ravel() for x in lo_cells])
        b = np.concatenate([x.ravel() for x in hi_cells])
        c = np.concatenate([x.ravel() for x in coef])
        np.add.at(diag, a, c)
        np.add.at(diag, b, c)
        rows += [a, b]
        cols += [b, a]
        vals += [-c, -c]
        if dirichlet[2 * axis]:
            np.add.at(diag, take(index, 0).ravel(), 2.0 * take(beta, 0).ravel() * inv_dx2)
        if dirichlet[2 * axis + 1]:
            np.add.at(diag, take(index, m - 1).ravel(), 2.0 * take(beta, m).ravel() * inv_dx2)
    rows.append(np.arange(n))
    cols.append(np.arange(n))
    vals.append(diag)
    A = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    return A.tocsr()
