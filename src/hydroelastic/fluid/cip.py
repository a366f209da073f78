"""CIP advection (docs/method.md step 1, M3): one time step of df/dt + u . grad f = 0 carrying f and grad f.

CIP (Yabe) carries a quantity ``f`` and its gradient ``g = grad f`` and interpolates
upstream with the cubic Hermite polynomial through ``f`` and ``g`` at the two ends of
the upwind cell. Differentiating the advection equation gives the gradient's own
non-advective source term (M3)::

    d g_m/dt + u . grad g_m = - (d u_n / d x_m) g_n          (sum over n)

which is integrated here with central differences of the advecting velocity.

Multidimensional variant: directional splitting
-----------------------------------------------
Each call does one 1D sweep per axis, in the order x, y, z (``reverse=True``: z, y, x;
pass ``reverse = step % 2`` so that alternating calls make the splitting symmetric).
The sweep along axis ``a`` solves df/dt + u_a df/dx_a = 0 exactly as 1D CIP:

* ``f`` and ``g_a`` by the 1D CIP cubic through (f, g_a) at the point and its upwind
  neighbour;
* the transverse gradients ``g_b``, ``g_c`` are shifted along ``a`` by a four-point upwind
  cubic (Lagrange through the points -1, 0, +1, +2 upwind cells away, third-order upwind);
* the sources of the split equation, with the departure point X = x - u_a dt of the sweep::

      g_a <- g_a* (1 - dt du_a/dx_a),   g_b <- g_b* - dt (du_a/dx_b) g_a*,   (b != a)

  i.e. exactly the chain rule d f(X)/dx_m for that departure point, so a linear f in a
  linear velocity keeps ``g == grad f`` to round-off. Summed over the sweeps these are
  the full source term above.

Why this variant (measured orders, fitted slopes from :mod:`..verification.cip_advection`,
CFL 0.3, RMS error; 1D sin^4 N = 32..128 one period; 2D sin^4 x sin^4 at velocity (1, 0.5)
N = 32..128; 3D product of sines at (1, 0.5, 0.25) N = 16..32):

=====================================  =====  =====  =====
transverse-gradient shift               1D     2D     3D
=====================================  =====  =====  =====
Hermite, central slopes (Catmull-Rom)   3.0    2.0    2.0
four-point upwind cubic (used)          3.0    3.0    3.0
=====================================  =====  =====  =====

The Hermite shift with central-difference slopes reproduces only quadratics (its
interpolation error is O(dx^3) per step, so the carried g_b is second order and drags f
down to second order); the four-point cubic reproduces cubics and keeps the scheme third
order in every dimension, at the same stencil width (two cells upwind, one downwind). The
unsplit 2D "type-A" CIP would need a separate 3D type-M formula: splitting gives one code
path for 2D and 3D, where the z sweep is simply not called (sz = 0).

Halos and scratch
-----------------
The caller fills every halo (width 2; edges and corners too, i.e. axis by axis over the
full extent of the other axes) of ``f``, ``grad`` and of the advecting velocities before
the call; ``cip_advect`` writes only the interior ``[lo, hi)``. A later sweep needs the
earlier sweeps' results two cells into the halo of its own axis, so each sweep updates
the interior along its own axis and the axes already swept, and the storage range
``[lo - 2, hi + 2)`` along the axes still to sweep; those values go to a scratch copy
(cached per array shape), never into the caller's halo. The advected velocity must have
CFL = |u| dt / dx <= 1 (the departure point stays in the upwind cell).
"""
from __future__ import annotations

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, plane_kernel, prange
from ..grid.staggered import spacing3

#: Halo width the sweeps read: one upwind cell for CIP, two for the transverse cubic.
HALO = 2


# ----------------------------------------------------------------------------- per-point kernels
@plane_kernel
def _cip_cubic(f0, f1, g0, g1, d, xi):
    """Value and slope at xi of the cubic with (f0, g0) at 0 and (f1, g1) at d (1D CIP profile)."""
    d2 = d * d
    a = (g0 + g1) / d2 + 2.0 * (f0 - f1) / (d2 * d)
    b = 3.0 * (f1 - f0) / d2 - (2.0 * g0 + g1) / d
    value = ((a * xi + b) * xi + g0) * xi + f0
    slope = (3.0 * a * xi + 2.0 * b) * xi + g0
    return value, slope


@plane_kernel
def _upwind_cubic_shift(g, m, i, j, k, si, sj, sk, t):
    """g[m] at t in [0, 1] upwind steps (si, sj, sk) from (i, j, k): cubic through -1, 0, +1, +2 steps."""
    gd = g[m, i - si, j - sj, k - sk]  # one cell downwind
    g0 = g[m, i, j, k]
    g1 = g[m, i + si, j + sj, k + sk]
    g2 = g[m, i + 2 * si, j + 2 * sj, k + 2 * sk]
    # Lagrange weights on the nodes -1, 0, 1, 2 at t; at t = 0 they are exactly (0, 1, 0, 0).
    tp, tm, t2 = t + 1.0, t - 1.0, t - 2.0
    return (-t * tm * t2 * gd + 3.0 * tp * tm * t2 * g0 - 3.0 * tp * t * t2 * g1 + tp * t * tm * g2) / 6.0


@plane_kernel
def _difference(vel, i, j, k, di, dj, dk, dx):
    """Central difference of vel along (di, dj, dk) (1/s), one-sided at the array edge, 0 for a zero offset."""
    n0, n1, n2 = vel.shape
    # Clamping only happens on the outermost halo layer, whose results no later sweep reads
    # for an interior point; a zero offset (z in 2D, sz = 0) gives exactly 0.
    ip, jp, kp = min(i + di, n0 - 1), min(j + dj, n1 - 1), min(k + dk, n2 - 1)
    im, jm, km = max(i - di, 0), max(j - dj, 0), max(k - dk, 0)
    steps = (ip - im) + (jp - jm) + (kp - km)
    return (vel[ip, jp, kp] - vel[im, jm, km]) / (max(steps, 1) * dx)


@plane_kernel
def _sweep_point(f_in, g_in, vel, f_out, g_out, i, j, k, a, ai, aj, ak, b, bi, bj, bk, c, ci, cj, ck,
                 dt, dx, hb, hc, fmin, fmax):
    """One point of the 1D CIP sweep along axis a (offsets ai, aj, ak, spacing dx) with transverse axes
    b, c (spacings hb, hc)."""
    u = vel[i, j, k]
    s = 1 if u >= 0.0 else -1
    si, sj, sk = -s * ai, -s * aj, -s * ak  # step to the upwind neighbour
    xi = -u * dt  # departure point relative to the point (m)
    fv, ga = _cip_cubic(f_in[i, j, k], f_in[i + si, j + sj, k + sk], g_in[a, i, j, k],
                        g_in[a, i + si, j + sj, k + sk], -s * dx, xi)
    t = abs(u) * dt / dx  # departure distance in upwind cells
    gb = _upwind_cubic_shift(g_in, b, i, j, k, si, sj, sk, t)
    # Source of the split gradient equation: chain rule of f(x - u_a(x) dt) (M3).
    g_out[a, i, j, k] = ga * (1.0 - dt * _difference(vel, i, j, k, ai, aj, ak, dx))
    g_out[b, i, j, k] = gb - dt * _difference(vel, i, j, k, bi, bj, bk, hb) * ga
    if ci == 0 and cj == 0 and ck == 0:
        # 2D: c is the unused z axis, whose gradient stays what it is (zero); skipping its
        # shift and difference saves a quarter of the sweep
        g_out[c, i, j, k] = g_in[c, i, j, k]
    else:
        gc = _upwind_cubic_shift(g_in, c, i, j, k, si, sj, sk, t)
        g_out[c, i, j, k] = gc - dt * _difference(vel, i, j, k, ci, cj, ck, hc) * ga
    f_out[i, j, k] = min(max(fv, fmin), fmax)


@cell_kernel
def _central_point(f, g, i, j, k, sz, inv2x, inv2y, inv2z):
    """Write central differences of f at (i, j, k) into g (z difference is 0 when sz = 0); inv2* = 1 / (2 h)."""
    g[0, i, j, k] = (f[i + 1, j, k] - f[i - 1, j, k]) * inv2x
    g[1, i, j, k] = (f[i, j + 1, k] - f[i, j - 1, k]) * inv2y
    g[2, i, j, k] = (f[i, j, k + sz] - f[i, j, k - sz]) * inv2z


@cell_kernel
def _source_point(f_new, f_old, g, i, j, k, sz, inv2x, inv2y, inv2z):
    """Add the central gradient of f_new - f_old at (i, j, k) to g."""
    g[0, i, j, k] += (f_new[i + 1, j, k] - f_old[i + 1, j, k] - f_new[i - 1, j, k] + f_old[i - 1, j, k]) * inv2x
    g[1, i, j, k] += (f_new[i, j + 1, k] - f_old[i, j + 1, k] - f_new[i, j - 1, k] + f_old[i, j - 1, k]) * inv2y
    g[2, i, j, k] += (f_new[i, j, k + sz] - f_old[i, j, k + sz] - f_new[i, j, k - sz] + f_old[i, j, k - sz]) * inv2z


# ----------------------------------------------------------------------------- loop drivers
@loop_driver
def _sweep_kernel(f_in, g_in, vel, f_out, g_out, i0, i1, j0, j1, k0, k1, a, ai, aj, ak, b, bi, bj, bk,
                  c, ci, cj, ck, dt, dx, hb, hc, fmin, fmax):
    """1D CIP sweep along axis a over the storage box [i0, i1) x [j0, j1) x [k0, k1), reading *_in, writing *_out."""
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                _sweep_point(f_in, g_in, vel, f_out, g_out, i, j, k, a, ai, aj, ak, b, bi, bj, bk,
                             c, ci, cj, ck, dt, dx, hb, hc, fmin, fmax)


@loop_driver
def _central_kernel(f, g, i0, i1, j0, j1, k0, k1, sz, inv2x, inv2y, inv2z):
    """Central-difference gradient of f into g over the storage box."""
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                _central_point(f, g, i, j, k, sz, inv2x, inv2y, inv2z)


@loop_driver
def _source_kernel(f_new, f_old, g, i0, i1, j0, j1, k0, k1, sz, inv2x, inv2y, inv2z):
    """Add the central gradient of f_new - f_old to g over the storage box."""
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                _source_point(f_new, f_old, g, i, j, k, sz, inv2x, inv2y, inv2z)


# ----------------------------------------------------------------------------- public wrappers
_SCRATCH: dict[tuple, tuple] = {}


def _scratch(shape: tuple) -> tuple:
    """Two (f, grad) scratch pairs for arrays of this shape, allocated once and reused."""
    pair = _SCRATCH.get(shape)
    if pair is None:
        pair = tuple((np.zeros(shape, dtype=FLOAT), np.zeros((3, *shape), dtype=FLOAT)) for _ in range(2))
        _SCRATCH[shape] = pair
    return pair


def _check(f, grad, *others):
    """Raise unless the arrays are C-contiguous float64 of one shape (grad: (3, *shape))."""
    for arr in (f, grad, *others):
        if arr.dtype != FLOAT or not arr.flags.c_contiguous:
            raise TypeError("CIP arrays must be C-contiguous float64")
    if grad.shape != (3, *f.shape) or any(o.shape != f.shape for o in others):
        raise ValueError(f"shape mismatch: f {f.shape}, grad {grad.shape}, others {[o.shape for o in others]}")


def cip_advect(f, grad, ua, va, wa, dt, dx, lo, hi, sz, clip_range=None, reverse=False) -> None:
    """Advance f (own unit) and grad = grad f (unit/m) in place by one CIP step dt (s), velocities in m/s (M3).

    ``dx``: the cell size (m), one number or one per axis (x, y, z).
    """
    _check(f, grad, ua, va, wa)
    h = spacing3(dx)
    lo = tuple(int(v) for v in lo)
    hi = tuple(int(v) for v in hi)
    shape = f.shape
    strides = (1, 1, 1 if sz else 0)
    axes = (0, 1, 2) if sz else (0, 1)  # 2D: no z sweep, the same kernel otherwise
    if reverse:
        axes = axes[::-1]
    fmin, fmax = (-np.inf, np.inf) if clip_range is None else (float(clip_range[0]), float(clip_range[1]))
    velocities = (ua, va, wa)
    scratch = _scratch(shape)
    source = (f, grad)
    for n, a in enumerate(axes):
        later = axes[n + 1:]
        box = []
        for d in range(3):
            # Axes still to be swept need this sweep's result HALO cells into their halo.
            ext = HALO * strides[d] if d in later else 0
            box += [max(lo[d] - ext, 0), min(hi[d] + ext, shape[d])]
        target = (f, grad) if n == len(axes) - 1 else scratch[n % 2]
        b, c = [d for d in range(3) if d != a]
        off = [tuple(strides[d] if e == d else 0 for e in range(3)) for d in (a, b, c)]
        _sweep_kernel(source[0], source[1], velocities[a], target[0], target[1], *box,
                      a, *off[0], b, *off[1], c, *off[2], float(dt), h[a], h[b], h[c], fmin, fmax)
        source = target


def cip_gradient_source(f_new, f_old, grad, dx, lo, hi, sz) -> None:
    """Add the central gradient (unit/m; dx in m, one or per axis) of f_new - f_old to grad over [lo, hi):
    Yabe's non-advection update of g."""
    _check(f_new, grad, f_old)
    h = spacing3(dx)
    _source_kernel(f_new, f_old, grad, lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], int(bool(sz)),
                   0.5 / h[0], 0.5 / h[1], 0.5 / h[2])


def central_gradient(f, dx, lo, hi, sz, out=None) -> np.ndarray:
    """Central-difference gradient (unit/m; dx in m, one or per axis) of f over [lo, hi), shape (3, *f.shape):
    a new array, zero elsewhere, or written into ``out`` over [lo, hi) only (the rest of it left as is)."""
    grad = np.zeros((3, *f.shape), dtype=FLOAT) if out is None else out
    _check(f, grad)
    h = spacing3(dx)
    _central_kernel(f, grad, lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], int(bool(sz)), 0.5 / h[0], 0.5 / h[1], 0.5 / h[2])
    return grad


class ClippedCIP:
    """``numerics.phi_scheme = "cip"``: M3 on the liquid fraction and its carried gradient, clipped to [0, 1].

    ``volume_correction`` (``numerics.phi_volume_correction``): the step's change of sum(phi), less
    what came in through the domain's faces, is put back on the interface cells afterwards
    (:mod:`.volume_correction`).
    Postcondition of :meth:`advect`: phi in [0, 1] and its gradient carried along the
    characteristics of the cell-centre velocity; the halos are left to the caller.
    """

    name = "cip"

    def __init__(self, volume_correction: bool = False):
        self.volume_correction = bool(volume_correction)

    def advect(self, grid, phi, gradient, faces, centres, dt, reverse, fill_halos) -> None:
        """One step dt (s) of phi (1) and ``gradient`` (1/m) in place, in the ``centres`` velocity (m/s).

        ``faces`` (the face velocities) and ``fill_halos`` are not needed by CIP: the arguments
        every phi scheme takes (:class:`hydroelastic.fluid.thinc.THINC`).
        """
        from .volume_correction import boundary_inflow, restore_liquid_volume
        lo, hi = grid.bounds()
        interior = grid.interior()
        before = float(np.sum(phi[interior])) + boundary_inflow(grid, phi, faces, dt) if self.volume_correction else 0.0
        cip_advect(phi, gradient, centres[0], centres[1], centres[2], dt, grid.spacing, lo, hi, grid.sz,
                   clip_range=(0.0, 1.0), reverse=reverse)
        if self.volume_correction:
            restore_liquid_volume(phi, interior, before)
