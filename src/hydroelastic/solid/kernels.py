"""Cubic-spline SPH kernel W(r, h) and its gradient, in 1D, 2D and 3D (docs/method.md section 4).

Monaghan's M4 cubic spline with support radius 2h, q = r / h:

    W = sigma_d / h^d * { 1 - 3/2 q^2 + 3/4 q^3     (0 <= q < 1)
                        { 1/4 (2 - q)^3              (1 <= q < 2)
                        { 0                          (q >= 2)

normalised so that its integral over R^d is 1: sigma_1 = 2/3, sigma_2 = 10 / (7 pi),
sigma_3 = 1 / pi. W has units 1/m^d, grad W 1/m^(d+1).

The ``_w`` / ``_dwdr`` functions are compiled per-particle bodies (inlined into the
loop drivers of :mod:`.sph_solid`, :mod:`.strain`); ``kernel`` / ``kernel_gradient`` are
their vectorised NumPy twins for tests, gauges and set-up.
"""
from __future__ import annotations

import math

import numpy as np

from ..backend import FLOAT, loop_driver, loop_index, particle_kernel, prange

#: Support radius in units of h.
SUPPORT = 2.0


def dimension_token(dim: int) -> tuple:
    """A tuple of ``dim`` zeros that the pair kernels take as their ``dims`` argument (dimensionless).

    The kernels read the dimension as ``len(dims)``, a compile-time constant of the tuple's
    type, so Numba compiles one copy per dimension with the other's branches and loop bounds
    folded away (measured: the 2D pair loops about 1.5x faster than with ``x.shape[1]``).
    """
    return (0.0,) * int(dim)


@particle_kernel
def _sigma(dim):
    # normalisation of the M4 spline per dimension: integral of W over R^d is 1
    if dim == 1:
        return 2.0 / 3.0
    if dim == 2:
        return 10.0 / (7.0 * math.pi)
    return 1.0 / math.pi


@particle_kernel
def _h_power(h, n):
    # h^n for the small integer n of the kernels, by multiplication: pow() with a run-time exponent
    # was the largest single cost of the pair loops (measured)
    out = h
    for _ in range(n - 1):
        out *= h
    return out


@particle_kernel
def _w(r, h, dim):
    q = r / h
    if q >= 2.0:
        return 0.0
    s = _sigma(dim) / _h_power(h, dim)
    if q < 1.0:
        return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    t = 2.0 - q
    return s * 0.25 * t * t * t


@particle_kernel
def _dwdr(r, h, dim):
    q = r / h
    if q >= 2.0:
        return 0.0
    s = _sigma(dim) / _h_power(h, dim + 1)
    if q < 1.0:
        return s * (-3.0 * q + 2.25 * q * q)
    t = 2.0 - q
    return -0.75 * s * t * t


def normalisation(dim: int) -> float:
    """The constant sigma_d of the cubic spline in ``dim`` dimensions (dimensionless)."""
    return {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi}[dim]


def kernel(r, h: float, dim: int) -> np.ndarray:
    """Cubic-spline W(r, h) (1/m^dim) at distances ``r`` (m), smoothing length ``h`` (m)."""
    q = np.asarray(r, dtype=FLOAT) / h
    w = np.where(q < 1.0, 1.0 - 1.5 * q ** 2 + 0.75 * q ** 3, 0.25 * np.clip(2.0 - q, 0.0, None) ** 3)
    return normalisation(dim) / h ** dim * w


def kernel_derivative(r, h: float, dim: int) -> np.ndarray:
    """dW/dr (1/m^(dim+1)) of the cubic spline at distances ``r`` (m)."""
    q = np.asarray(r, dtype=FLOAT) / h
    d = np.where(q < 1.0, -3.0 * q + 2.25 * q ** 2, -0.75 * np.clip(2.0 - q, 0.0, None) ** 2)
    return normalisation(dim) / h ** (dim + 1) * d


def kernel_gradient(dx, h: float) -> np.ndarray:
    """grad_a W(x_a - x_b) (1/m^(d+1)) for separations ``dx = x_a - x_b`` of shape (..., d) in m."""
    dx = np.asarray(dx, dtype=FLOAT)
    dim = dx.shape[-1]
    r = np.linalg.norm(dx, axis=-1)
    # the gradient of a radial function is dW/dr r_hat; at r = 0 it is 0 by symmetry
    scale = np.where(r > 0.0, kernel_derivative(r, h, dim) / np.where(r > 0.0, r, 1.0), 0.0)
    return scale[..., None] * dx


@particle_kernel
def _invert_in_place(M, a, d):
    # closed-form inverse of the d x d matrix M[a]; returns False (M untouched) when near singular.
    # "Near singular" is relative, det < 1e-3 (tr / d)^d: a corner particle's well-conditioned but small
    # M (~ I / 8 in 3D) is inverted; one with too few or collinear neighbours is not.
    tr = 0.0
    for i in range(d):
        tr += M[a, i, i]
    if not tr > 0.0:
        return False
    floor = 1e-3 * (tr / d) ** d
    if d == 2:
        det = M[a, 0, 0] * M[a, 1, 1] - M[a, 0, 1] * M[a, 1, 0]
        if not det > floor:
            return False
        m00, m01, m10, m11 = M[a, 0, 0], M[a, 0, 1], M[a, 1, 0], M[a, 1, 1]
        M[a, 0, 0], M[a, 0, 1], M[a, 1, 0], M[a, 1, 1] = m11 / det, -m01 / det, -m10 / det, m00 / det
        return True
    c00 = M[a, 1, 1] * M[a, 2, 2] - M[a, 1, 2] * M[a, 2, 1]
    c01 = M[a, 1, 2] * M[a, 2, 0] - M[a, 1, 0] * M[a, 2, 2]
    c02 = M[a, 1, 0] * M[a, 2, 1] - M[a, 1, 1] * M[a, 2, 0]
    det = M[a, 0, 0] * c00 + M[a, 0, 1] * c01 + M[a, 0, 2] * c02
    if not det > floor:
        return False
    i00 = c00 / det
    i01 = (M[a, 0, 2] * M[a, 2, 1] - M[a, 0, 1] * M[a, 2, 2]) / det
    i02 = (M[a, 0, 1] * M[a, 1, 2] - M[a, 0, 2] * M[a, 1, 1]) / det
    i10 = c01 / det
    i11 = (M[a, 0, 0] * M[a, 2, 2] - M[a, 0, 2] * M[a, 2, 0]) / det
    i12 = (M[a, 0, 2] * M[a, 1, 0] - M[a, 0, 0] * M[a, 1, 2]) / det
    i20 = c02 / det
    i21 = (M[a, 0, 1] * M[a, 2, 0] - M[a, 0, 0] * M[a, 2, 1]) / det
    i22 = (M[a, 0, 0] * M[a, 1, 1] - M[a, 0, 1] * M[a, 1, 0]) / det
    M[a, 0, 0], M[a, 0, 1], M[a, 0, 2] = i00, i01, i02
    M[a, 1, 0], M[a, 1, 1], M[a, 1, 2] = i10, i11, i12
    M[a, 2, 0], M[a, 2, 1], M[a, 2, 2] = i20, i21, i22
    return True


@particle_kernel
def _gradient_particle(a, x, v, vol, offsets, nbrs, mask, h, corrected, L, B, work, dims):
    # L[a] = the (corrected) SPH gradient of the vector field v at particle a; B[a] = the correction (I if not).
    # The sums run in 3D scalars (z terms vanish in 2D): register accumulators, no stores per pair.
    # mask (aligned with nbrs; empty: every pair) drops the pairs whose entry is 0 (broken bonds).
    d = len(dims)
    masked = mask.shape[0] > 0
    l00 = l01 = l02 = l10 = l11 = l12 = l20 = l21 = l22 = 0.0
    m00 = m01 = m02 = m10 = m11 = m12 = m20 = m21 = m22 = 0.0
    r_max2 = (SUPPORT * h) ** 2
    for s in range(offsets[a], offsets[a + 1]):
        if masked and mask[s] == 0:
            continue
        b = nbrs[s]
        dx0 = x[b, 0] - x[a, 0]
        dx1 = x[b, 1] - x[a, 1]
        dx2 = x[b, 2] - x[a, 2] if d == 3 else 0.0
        r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2
        if r2 >= r_max2 or r2 == 0.0:
            continue
        r = math.sqrt(r2)
        f = -vol[b] * _dwdr(r, h, d) / r  # V_b grad_a W_ab = f (x_b - x_a)
        g0, g1, g2 = f * dx0, f * dx1, f * dx2
        dv0 = v[b, 0] - v[a, 0]
        dv1 = v[b, 1] - v[a, 1]
        dv2 = v[b, 2] - v[a, 2] if d == 3 else 0.0
        l00 += dv0 * g0
        l01 += dv0 * g1
        l10 += dv1 * g0
        l11 += dv1 * g1
        m00 += dx0 * g0
        m01 += dx0 * g1
        m10 += dx1 * g0
        m11 += dx1 * g1
        if d == 3:
            # in 2D these terms are zero, but without fastmath LLVM may not drop x * 0.0 (x could be inf)
            l02 += dv0 * g2
            l12 += dv1 * g2
            l20 += dv2 * g0
            l21 += dv2 * g1
            l22 += dv2 * g2
            m02 += dx0 * g2
            m12 += dx1 * g2
            m20 += dx2 * g0
            m21 += dx2 * g1
            m22 += dx2 * g2
    lt = ((l00, l01, l02), (l10, l11, l12), (l20, l21, l22))
    mt = ((m00, m01, m02), (m10, m11, m12), (m20, m21, m22))
    for i in range(d):
        for j in range(d):
            L[a, i, j] = lt[i][j]
            B[a, i, j] = mt[i][j]
    if not (corrected and _invert_in_place(B, a, d)):
        for i in range(d):
            for j in range(d):
                B[a, i, j] = 1.0 if i == j else 0.0
        return
    row = work[a, 0, 0]
    for i in range(d):
        for j in range(d):
            acc = 0.0
            for k in range(d):
                acc += L[a, i, k] * B[a, k, j]
            row[j] = acc
        for j in range(d):
            L[a, i, j] = row[j]


@loop_driver
def _gradients(x, v, vol, offsets, nbrs, mask, h, corrected, L, B, work, dims):
    for a in prange(x.shape[0]):
        _gradient_particle(loop_index(a), x, v, vol, offsets, nbrs, mask, h, corrected, L, B, work, dims)


#: The "every pair" mask of the pair loops (an empty uint8 array).
NO_MASK = np.zeros(0, dtype=np.uint8)


def corrected_gradient(positions, field, volumes, neighbours, h: float, corrected: bool = True, mask=None):
    """SPH gradient (N, d, d) of a vector field (N, d) at its particles, d field_i / d x_j, and the correction B.

    ``grad_a = [sum_b V_b (f_b - f_a) (x) grad_a W_ab] B_a`` with
    ``B_a = [sum_b V_b (x_b - x_a) (x) grad_a W_ab]^-1`` (identity where near singular or not
    ``corrected``): exact for linear fields, also where the kernel support is truncated.
    ``neighbours`` is a CSR pair (offsets, indices); ``mask`` (uint8/bool, aligned with the
    indices) keeps only the pairs where it is nonzero (None: all); units: field units per m.
    """
    x = np.ascontiguousarray(positions, dtype=FLOAT)
    n, d = x.shape
    grad = np.empty((n, d, d), dtype=FLOAT)
    correction = np.empty((n, d, d), dtype=FLOAT)
    work = np.empty((n, 3, 3, 3), dtype=FLOAT)
    mask = NO_MASK if mask is None else np.ascontiguousarray(mask, dtype=np.uint8)
    _gradients(x, np.ascontiguousarray(field, dtype=FLOAT), np.ascontiguousarray(volumes, dtype=FLOAT),
               neighbours[0], neighbours[1], mask, float(h), bool(corrected), grad, correction, work, dimension_token(d))
    return grad, correction
