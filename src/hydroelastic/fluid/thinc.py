"""Conservative, sharpening advection of the liquid fraction: THINC/WLIC in split flux form (docs/method.md step 1).

docs/method.md step 1 allows a conservative or sharpening variant of CIP for ``phi``. This
module is one: THINC (Xiao, Honma and Kono 2005, "A simple algebraic interface capturing
scheme using hyperbolic tangent function") with the weighted line interface calculation
of Yokoi (2007, THINC/WLIC), directionally split, in flux form.

One sweep along axis ``a`` (face velocities ``U`` normal to the faces, the staggered
grid's own; ``X`` the coordinate across the upwind cell in cell widths)::

    phi_i <- phi_i - (F_{i+1/2} - F_{i-1/2}) + c_i dt (U_{i+1/2} - U_{i-1/2}) / dx

* ``F`` (in cell fractions) is the integral of the upwind cell's reconstruction over the
  part of it that crosses the face in ``dt`` (length ``L = |U| dt / dx``), signed with
  ``U``. Each face flux is a function of that face's data only, so both neighbours use the
  same number: the sum of phi changes only by the fluxes through the domain's faces.
* Reconstruction in the upwind cell (WLIC): ``w_a P_THINC + (1 - w_a) phi_i``, the weight
  ``w_a = |n_a| / (|n_x| + |n_y| + |n_z|)`` from the normal of phi at the start of the step,
  Youngs' stencil (differences across the cell smoothed (1, 2, 1) over the 3 x 3 (x 3)
  neighbours; central differences are the option ``normal="central"``): a surface across the
  sweep gets the tanh profile, one along it the cell's own value (a line parallel to the sweep).
  THINC::

      P(X) = (1 + gamma tanh(beta (X - X~))) / 2,   gamma = sign(phi_{i+1} - phi_{i-1})

  with ``X~`` the closed form that makes the cell mean equal ``phi_i``, and the flux the
  closed-form integral of ``P`` (log cosh, written so that it does not overflow). Cells
  with ``phi <= EPS`` or ``>= 1 - EPS`` or at a local extremum along the sweep use the
  donor value (first-order upwind).
* The last term is the divergence correction of Weymouth and Yue (2010): with
  ``c_i = 1`` where phi >= 1/2 at the start of the step and 0 elsewhere, held over all
  sweeps, each split step is bounded for a CFL up to 1/2 (in a cell with ``c = 1`` the gas
  fraction ``1 - phi`` is transported without a divergence term), and summed over the
  sweeps it is ``c dt div U``, zero for a discretely divergence-free velocity. So in a
  closed or periodic box with div U = 0 the total of phi is conserved to rounding.

phi is clipped to [0, 1] after every sweep; the clip only removes rounding-level
excursions (the scheme is bounded for CFL <= 1/2; the fluid step uses 0.25).

The sweep order alternates as for CIP (``reverse = step % 2``). Halos and scratch are
handled as in :mod:`.cip`: the caller fills phi's halos (width >= 3); a sweep updates the
interior along its own axis and those already swept, and two halo rows along the axes
still to sweep, into a scratch copy. One code path serves 2D and 3D (``sz = 0``: no z
sweep).

THINC/WLIC conserves the liquid and keeps thin structures but rounds sharp corners; with the
one-sided free-surface particles it is worse than without (M2 only adds liquid, and a conservative
scheme never loses it again). The default stays ``"cip"`` (``numerics.phi_scheme``):
docs/architecture.md, "Liquid fraction advection". Measured studies (the scheme against CIP on the
interface problems and the dam break, and the variants tried: central normals, beta, plain split
THINC): docs/notes/liquid-fraction-schemes.md.
"""
from __future__ import annotations

import math

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, prange
from ..grid.staggered import spacing3, uniform_spacing

#: Steepness of the tanh profile (Xiao et al. 2005 use 3.5: the jump spans about one cell).
BETA = 3.5
#: Cells with phi <= EPS or >= 1 - EPS are treated as full / empty (donor flux).
EPS = 1e-6
#: Interface normal of the WLIC weights: "central" differences or "youngs" (smoothed 3 x 3 (x 3)).
NORMAL = "youngs"
#: Halo rows a sweep reads beyond the rows it updates (upwind cell and its far neighbour).
HALO = 2
_LN2 = math.log(2.0)


# ----------------------------------------------------------------------------- per-point kernels
@cell_kernel
def _logcosh(x):
    """log(cosh(x)) without overflow."""
    ax = abs(x)
    return ax + math.log1p(math.exp(-2.0 * ax)) - _LN2


@cell_kernel
def _thinc_integral(fm, f0, fp, x0, x1, beta, eps):
    """Integral over X in [x0, x1] (cell widths) of the THINC profile of a cell with mean f0 between fm and fp."""
    if f0 <= eps or f0 >= 1.0 - eps or (fp - f0) * (f0 - fm) <= 0.0:
        return f0 * (x1 - x0)
    gamma = 1.0 if fp > fm else -1.0
    e = math.exp(beta)
    b = math.exp(beta * gamma * (2.0 * f0 - 1.0))
    xt = math.log((e - b) / (b - 1.0 / e)) / (2.0 * beta)
    return 0.5 * (x1 - x0) + gamma / (2.0 * beta) * (_logcosh(beta * (x1 - xt)) - _logcosh(beta * (x0 - xt)))


@cell_kernel
def _face_flux(f, wgt, vel, i, j, k, a, ai, aj, ak, dt, dx, beta, eps):
    """Signed flux (cell fractions) through the face between cell (i, j, k) - offset and (i, j, k), along axis a."""
    un = vel[i, j, k]  # the face's storage index is that of its high cell
    length = abs(un) * dt / dx
    if un >= 0.0:
        p, q, r = i - ai, j - aj, k - ak   # upwind: the low cell, its high end [1 - L, 1]
        x0, x1 = 1.0 - length, 1.0
    else:
        p, q, r = i, j, k                  # upwind: the high cell, its low end [0, L]
        x0, x1 = 0.0, length
    f0 = f[p, q, r]
    w = wgt[a, p, q, r]
    part = _thinc_integral(f[p - ai, q - aj, r - ak], f0, f[p + ai, q + aj, r + ak], x0, x1, beta, eps)
    integral = w * part + (1.0 - w) * f0 * length
    return integral if un >= 0.0 else -integral


@cell_kernel
def _update_point(f_in, flux, cfull, vel, f_out, i, j, k, ai, aj, ak, dt, dx):
    """One cell of the split flux-form sweep along an axis, with the Weymouth-Yue divergence term."""
    div = (vel[i + ai, j + aj, k + ak] - vel[i, j, k]) * dt / dx
    value = f_in[i, j, k] - (flux[i + ai, j + aj, k + ak] - flux[i, j, k]) + cfull[i, j, k] * div
    f_out[i, j, k] = min(max(value, 0.0), 1.0)


@cell_kernel
def _youngs_difference(f, i, j, k, ai, aj, ak, bi, bj, bk, ci, cj, ck):
    """Difference of f across (i, j, k) along offset a, smoothed (1, 2, 1) along the transverse offsets b, c."""
    total = 0.0
    for mb in range(-1, 2):
        wb = 2.0 if mb == 0 else 1.0
        for mc in range(-1, 2):
            wc = 2.0 if mc == 0 else 1.0
            p, q, r = i + mb * bi + mc * ci, j + mb * bj + mc * cj, k + mb * bk + mc * ck
            total += wb * wc * (f[p + ai, q + aj, r + ak] - f[p - ai, q - aj, r - ak])
    return total


@cell_kernel
def _weight_point(f, wgt, cfull, i, j, k, sz, youngs, rx, ry, rz):
    """WLIC weights |n_a| / sum |n| from the normal of f, and c = [f >= 1/2], at (i, j, k).

    ``youngs``: the normal from Youngs' (1, 2, 1)-smoothed differences (3 x 3 (x 3) cells; in 2D the
    z offsets are 0 and it is the 2D Youngs stencil), else central differences. ``rx, ry, rz``:
    each axis' difference times h_min / h_a, the gradient's components on box cells (1 on cubes).
    """
    if youngs:
        nx = abs(_youngs_difference(f, i, j, k, 1, 0, 0, 0, 1, 0, 0, 0, sz))
        ny = abs(_youngs_difference(f, i, j, k, 0, 1, 0, 1, 0, 0, 0, 0, sz))
        nz = abs(_youngs_difference(f, i, j, k, 0, 0, sz, 1, 0, 0, 0, 1, 0))
    else:
        nx = abs(f[i + 1, j, k] - f[i - 1, j, k])
        ny = abs(f[i, j + 1, k] - f[i, j - 1, k])
        nz = abs(f[i, j, k + sz] - f[i, j, k - sz])
    nx, ny, nz = nx * rx, ny * ry, nz * rz
    s = nx + ny + nz
    if s > 0.0:
        wgt[0, i, j, k] = nx / s
        wgt[1, i, j, k] = ny / s
        wgt[2, i, j, k] = nz / s
    else:
        wgt[0, i, j, k] = 1.0
        wgt[1, i, j, k] = 1.0
        wgt[2, i, j, k] = 1.0
    cfull[i, j, k] = 1.0 if f[i, j, k] >= 0.5 else 0.0


# ----------------------------------------------------------------------------- loop drivers
@loop_driver
def _flux_kernel(f_in, wgt, vel, flux, i0, i1, j0, j1, k0, k1, a, ai, aj, ak, dt, dx, beta, eps):
    """Face fluxes along axis a over the storage box of faces [i0, i1) x [j0, j1) x [k0, k1)."""
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                flux[i, j, k] = _face_flux(f_in, wgt, vel, i, j, k, a, ai, aj, ak, dt, dx, beta, eps)


@loop_driver
def _update_kernel(f_in, flux, cfull, vel, f_out, i0, i1, j0, j1, k0, k1, ai, aj, ak, dt, dx):
    """Split sweep along an axis over the storage box of cells [i0, i1) x [j0, j1) x [k0, k1)."""
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                _update_point(f_in, flux, cfull, vel, f_out, i, j, k, ai, aj, ak, dt, dx)


@loop_driver
def _weight_kernel(f, wgt, cfull, i0, i1, j0, j1, k0, k1, sz, youngs, rx, ry, rz):
    """WLIC weights and the Weymouth-Yue indicator over the storage box."""
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                _weight_point(f, wgt, cfull, i, j, k, sz, youngs, rx, ry, rz)


# ----------------------------------------------------------------------------- public wrapper
_SCRATCH: dict[tuple, tuple] = {}


def _scratch(shape: tuple) -> tuple:
    """Two phi scratch arrays, the weights (3, *shape), the indicator c and the face fluxes per axis, once per shape."""
    s = _SCRATCH.get(shape)
    if s is None:
        faces = tuple(np.zeros(tuple(n + (d == a) for d, n in enumerate(shape)), dtype=FLOAT) for a in range(3))
        s = (np.zeros(shape, dtype=FLOAT), np.zeros(shape, dtype=FLOAT), np.zeros((3, *shape), dtype=FLOAT),
             np.zeros(shape, dtype=FLOAT), faces)
        _SCRATCH[shape] = s
    return s


def thinc_advect(f, u, v, w, dt, dx, lo, hi, sz, reverse=False, beta=BETA, eps=EPS, wlic=True,
                 normal=NORMAL) -> None:
    """Advance the fraction f (in [0, 1], cell centres) in place by one step dt (s) in the face velocities (m/s).

    ``u, v, w`` are the x-, y- and z-face arrays of the staggered grid (``w`` unused in 2D);
    dx in m, one cell size or one per axis; ``[lo, hi)`` the interior storage range of the cells; halos
    of f (width >= 3) and of the velocities filled by the caller. CFL |U| dt / dx <= 1/2 per axis keeps f in
    [0, 1] (asserted nowhere; the fluid step's CFL is 0.25). ``wlic=False``: plain split THINC
    (weights 1), kept for comparison.
    """
    for arr in (f, u, v, w):
        if arr.dtype != FLOAT or not arr.flags.c_contiguous:
            raise TypeError("THINC arrays must be C-contiguous float64")
    shape = f.shape
    for c, vel in enumerate((u, v, w)[:3 if sz else 2]):
        want = tuple(n + (1 if d == c else 0) for d, n in enumerate(shape))
        if vel.shape != want:
            raise ValueError(f"face velocity {c} has shape {vel.shape}, expected {want}")
    lo = tuple(int(x) for x in lo)
    hi = tuple(int(x) for x in hi)
    strides = (1, 1, 1 if sz else 0)
    axes = (0, 1, 2) if sz else (0, 1)
    if reverse:
        axes = axes[::-1]
    s0, s1, wgt, cfull, fluxes = _scratch(shape)
    # weights and indicator from phi at the start of the step, wherever a sweep may read them
    wbox = []
    for d in range(3):
        wbox += [1, shape[d] - 1] if strides[d] else [0, shape[d]]
    h = spacing3(dx)
    # the normal's components are differences over 2 h_a: scaled by h_min / h_a (exactly 1 on cubes)
    r = (1.0, 1.0, 1.0) if uniform_spacing(h, sz) else tuple(min(h) / v for v in h)
    _weight_kernel(f, wgt, cfull, *wbox, int(bool(sz)), normal == "youngs", *r)
    if not wlic:  # plain split THINC: the tanh profile along every sweep
        wgt[...] = 1.0
    velocities = (u, v, w)
    source = f
    for n, a in enumerate(axes):
        later = axes[n + 1:]
        box = []
        for d in range(3):
            ext = HALO * strides[d] if d in later else 0
            box += [max(lo[d] - ext, 0), min(hi[d] + ext, shape[d])]
        target = f if n == len(axes) - 1 else (s0, s1)[n % 2]
        off = tuple(strides[d] if d == a else 0 for d in range(3))
        fbox = list(box)
        fbox[2 * a + 1] += 1  # the cells' high faces too
        _flux_kernel(source, wgt, velocities[a], fluxes[a], *fbox, a, *off, float(dt), h[a], float(beta),
                     float(eps))
        _update_kernel(source, fluxes[a], cfull, velocities[a], target, *box, *off, float(dt), h[a])
        source = target


class THINC:
    """``numerics.phi_scheme = "thinc"``: the liquid fraction by THINC/WLIC fluxes, its gradient rebuilt after.

    Conservative by itself, so it takes no volume correction. Postcondition of :meth:`advect`:
    phi in [0, 1] (at CFL <= 1/2), its halos filled and its gradient the central difference of
    the new phi (what the free-surface particles' correction M2 and the output read).
    """

    name = "thinc"

    def advect(self, grid, phi, gradient, faces, centres, dt, reverse, fill_halos) -> None:
        """One step dt (s) of phi (1) in place in the face velocities ``faces`` (m/s); ``gradient`` (1/m) rebuilt.

        ``fill_halos()`` fills phi's halos (not the gradient's) from the boundary conditions;
        ``centres`` (the cell-centre velocity CIP uses) is not needed.
        """
        from .cip import central_gradient
        lo, hi = grid.bounds()
        thinc_advect(phi, faces[0], faces[1], faces[2], dt, grid.spacing, lo, hi, grid.sz, reverse=reverse)
        fill_halos()
        gradient[:] = central_gradient(phi, grid.spacing, lo, hi, grid.sz)
