"""The SPH solid's rates and forces per particle: M7-M11, artificial viscosity and stress, hourglass
control, bond failure (docs/method.md section 4); :class:`.sph_solid.SPHSolid` steps them.

Updated-Lagrangian SPH after Gray, Monaghan & Swift (2001), cubic spline with h = 1.3
spacings by default (support 2h). Per particle a, sums over neighbours b with
V_b = m_b / rho_b and grad_a W_ab:

- velocity gradient, kernel-corrected so that a linear velocity field is differentiated
  exactly also at free surfaces (where the uncorrected sum loses up to half its support):

      L_a = [sum_b V_b (v_b - v_a) (x) grad_a W_ab] B_a,  B_a = [sum_b V_b (x_b - x_a) (x) grad_a W_ab]^-1

  (B_a = I where that matrix is near singular, e.g. a particle with one neighbour);
- continuity (M7), D rho / Dt = - rho tr L;
- EOS, P = K (rho / rho_0 - 1); total stress sigma = -P I + S (M9);
- deviatoric stress by the Jaumann rate (M10),
  dS/dt = 2 G (eps_dot - tr(eps_dot) I / 3) + S Omega^T + Omega S,
  eps_dot = (L + L^T) / 2, Omega = (L - L^T) / 2; then radial return (M11);
- momentum (M8), in the form dual to the corrected L (so that the stress power of the
  discrete L is exactly the work of the forces; with B = I it is GMS's symmetric form):

      dv_a/dt = sum_b m_b [sigma_a B_a^T / rho_a^2 + sigma_b B_b^T / rho_b^2] grad_a W_ab
              + sum_b m_b [f_ab^n (R_a + R_b) - Pi_ab I] grad_a W_ab  + f_hg,a + g + F_ext,a / m_a

  Every pair term is equal and opposite, so linear momentum is conserved to round-off.
  Pi_ab = (-alpha c0 mu_ab + beta mu_ab^2) / rho_ab is Monaghan's artificial viscosity for
  approaching pairs, mu_ab = h v_ab . x_ab / (r^2 + 0.01 h^2); R_a is Monaghan's (2000)
  artificial stress, -eps sigma_i / rho_a^2 along each tensile principal direction of
  sigma_a (zero for compressive ones), f_ab = W(r_ab) / W(spacing), n = 4.
- hourglass control f_hg (Ganzenmueller 2015, CMAME 286): a central pair force
  -alpha_hg E V_a V_b W(X_ab) / |X_ab|^2 (delta_a + delta_b) / 2 along x_ab, where
  delta = ((F X_ab) - x_ab) . x_ab / |x_ab| is how far the pair's separation departs from
  what each particle's deformation gradient F (against the initial configuration)
  predicts. It vanishes for any affine motion. Without it the collocated SPH gradient
  leaves near-zero-energy (zig-zag) modes that make thin bodies in bending too soft:
  measured on the Gray-Monaghan-Swift plate, period +22 % at 5 particles across the
  thickness and +6.7 % at 10 with alpha_hg = 0, +2.8 % and +1.8 % with the default 10.
  The coefficient matters at coarse resolution (5 across: +14 % at 3, -15 % at 30).

In 2D the solid is in plane strain (the tr/3 of M10 is the 3D one; S_zz = -(S_xx + S_yy)).

Fracture (``fracture="bonds"``, the default; docs/method.md section 4) is by pair bonds: the
neighbour pairs of the initial configuration (:func:`.strain.reference_neighbours`) are the
bonds, and a bond breaks for good when its material's failure criterion is exceeded on it:

- ``max-principal-strain``: the bond's stretch |x_ab| / |X_ab| - 1 exceeds the threshold. For a
  uniform deformation that is the Biot strain n . (U - I) . n along the bond, so the first bonds
  to go are those along the maximum principal direction, when the maximum principal strain
  reaches the threshold: the crack opens normal to the largest tension (mode I).
- ``plastic-strain``: the pair's mean equivalent plastic strain (eps_p,a + eps_p,b) / 2 exceeds it.

A broken pair no longer enters the velocity gradient (nor its correction B, which so treats the
crack faces as free surfaces), the stress and artificial-stress forces, the hourglass penalty, the
deformation gradient (strain output, hourglass) or the bond count of connectivity
(:meth:`SPHSolid.fragments`). It still feels the artificial viscosity when approaching, the only
thing that keeps crack faces from passing through each other. Bonds break by a decision that is
symmetric in a and b, so every remaining pair term is still equal and opposite and linear
momentum is conserved to round-off. ``ParticleSet.failed`` marks the particles that lost any bond;
a particle that lost all of them keeps no deviatoric stress and no tension. With
``fracture="particles"`` the older per-particle model is used instead: a particle past the
criterion (its maximum principal strain, or its plastic strain) keeps no deviatoric stress and no
tension, and its pairs stay.
"""
from __future__ import annotations

import math

from ..backend import cell_kernel, loop_driver, loop_index, particle_kernel, prange
from .kernels import SUPPORT, _dwdr, _w
from .materials import _radial_return_particle


@cell_kernel
def _principal_tension(A, V, d):
    # cyclic Jacobi: A (d x d, symmetric) -> its eigenvalues on the diagonal, eigenvectors in V's columns
    for i in range(d):
        for j in range(d):
            V[i, j] = 1.0 if i == j else 0.0
    for sweep in range(12):
        off = 0.0
        scale = 0.0
        for i in range(d):
            scale += A[i, i] * A[i, i]
            for j in range(i + 1, d):
                off += A[i, j] * A[i, j]
        if off <= 1e-28 * scale or off == 0.0:
            return
        for p in range(d - 1):
            for q in range(p + 1, d):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                tau = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = (1.0 if tau >= 0.0 else -1.0) / (abs(tau) + math.sqrt(1.0 + tau * tau))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = t * c
                for k in range(d):
                    akp, akq = A[k, p], A[k, q]
                    A[k, p], A[k, q] = c * akp - s * akq, s * akp + c * akq
                for k in range(d):
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k], A[q, k] = c * apk - s * aqk, s * apk + c * aqk
                for k in range(d):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p], V[k, q] = c * vkp - s * vkq, s * vkp + c * vkq


@particle_kernel
def _stress_particle(a, L, S, rho, eps_p, failed, dt, G, K, rho0, sigma_y, H, eps_as, T, R, P, work, dims):
    # M7, M10, M11 for particle a over dt; then sigma / rho^2 (T) and the artificial stress (R)
    d = len(dims)
    tr = 0.0
    for i in range(d):
        tr += L[a, i, i]
    rho[a] -= dt * rho[a] * tr
    rate = work[a, 0]
    for i in range(d):
        for j in range(d):
            dev = 0.5 * (L[a, i, j] + L[a, j, i]) - (tr / 3.0 if i == j else 0.0)
            spin = 0.0
            for k in range(d):
                # S Omega^T + Omega S with Omega_ij = (L_ij - L_ji) / 2
                spin += S[a, i, k] * 0.5 * (L[a, j, k] - L[a, k, j]) + 0.5 * (L[a, i, k] - L[a, k, i]) * S[a, k, j]
            rate[i, j] = 2.0 * G * dev + spin
    for i in range(d):
        for j in range(d):
            S[a, i, j] += dt * rate[i, j]
    _radial_return_particle(S, eps_p, a, d, G, sigma_y, H)
    p = K * (rho[a] / rho0 - 1.0)
    if failed[a]:
        # a failed particle carries pressure in compression only
        p = max(p, 0.0)
        for i in range(d):
            for j in range(d):
                S[a, i, j] = 0.0
    P[a] = p
    inv_rho2 = 1.0 / (rho[a] * rho[a])
    sig = work[a, 1]
    vec = work[a, 2]
    for i in range(d):
        for j in range(d):
            sig[i, j] = S[a, i, j] - (p if i == j else 0.0)
            T[a, i, j] = sig[i, j] * inv_rho2
            R[a, i, j] = 0.0
    if eps_as > 0.0:
        _principal_tension(sig, vec, d)
        for k in range(d):
            if sig[k, k] > 0.0:
                rk = -eps_as * sig[k, k] * inv_rho2
                for i in range(d):
                    for j in range(d):
                        R[a, i, j] += rk * vec[i, k] * vec[j, k]


@loop_driver
def update_stresses(L, S, rho, eps_p, failed, dt, G, K, rho0, sigma_y, H, eps_as, T, R, P, work, dims):
    """Every particle over dt: M7, M10 and M11 from its velocity gradient L; then T = sigma / rho^2 and R."""
    for a in prange(L.shape[0]):
        _stress_particle(loop_index(a), L, S, rho, eps_p, failed, dt, G, K, rho0, sigma_y, H, eps_as, T, R, P, work,
                         dims)


@particle_kernel
def _bt_vec(B, a, g, d):
    # B[a]^T g, three components (0 beyond the dimension). One call for the vector, not one per
    # literal component index: those were six compiles of each helper (measured)
    c0 = c1 = c2 = 0.0
    for k in range(d):
        c0 += B[a, k, 0] * g[k]
    if d > 1:
        for k in range(d):
            c1 += B[a, k, 1] * g[k]
    if d > 2:
        for k in range(d):
            c2 += B[a, k, 2] * g[k]
    return c0, c1, c2


@particle_kernel
def _mat_vec(M, a, g, d):
    # M[a] g, three components (0 beyond the dimension)
    c0 = c1 = c2 = 0.0
    for j in range(d):
        c0 += M[a, 0, j] * g[j]
    if d > 1:
        for j in range(d):
            c1 += M[a, 1, j] * g[j]
    if d > 2:
        for j in range(d):
            c2 += M[a, 2, j] * g[j]
    return c0, c1, c2


@particle_kernel
def _acceleration_particle(a, x, v, m, rho, T, R, B, offsets, nbrs, mask, h, c0, alpha, beta, w_spacing, n_as,
                           acc, dims):
    # M8 pair sum for particle a: stress, artificial viscosity and artificial stress. Particle a's own
    # tensors factor out of the sum (T_a B_a^T sum m_b grad W), so the pair loop reads only b's.
    # Pairs with mask 0 (broken bonds) keep only the artificial viscosity.
    d = len(dims)
    masked = mask.shape[0] > 0
    r_max2 = (SUPPORT * h) ** 2
    a0 = a1 = a2 = 0.0     # b's stress terms, viscosity
    s0 = s1 = s2 = 0.0     # sum m_b grad_a W_ab
    q0 = q1 = q2 = 0.0     # sum m_b f^n grad_a W_ab
    for s in range(offsets[a], offsets[a + 1]):
        b = nbrs[s]
        dx0 = x[a, 0] - x[b, 0]
        dx1 = x[a, 1] - x[b, 1]
        dx2 = x[a, 2] - x[b, 2] if d == 3 else 0.0
        r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2
        if r2 >= r_max2 or r2 == 0.0:
            continue
        vr = (v[a, 0] - v[b, 0]) * dx0 + (v[a, 1] - v[b, 1]) * dx1
        if d == 3:
            vr += (v[a, 2] - v[b, 2]) * dx2
        r = math.sqrt(r2)
        mb = m[b]
        f = mb * _dwdr(r, h, d) / r
        g = (f * dx0, f * dx1, f * dx2)  # m_b grad_a W_ab
        visc = 0.0
        if vr < 0.0:
            mu = h * vr / (r2 + 0.01 * h * h)
            visc = (-alpha * c0 * mu + beta * mu * mu) / (0.5 * (rho[a] + rho[b]))
        if masked and mask[s] == 0:
            a0 -= visc * g[0]
            a1 -= visc * g[1]
            a2 -= visc * g[2]
            continue
        s0 += g[0]
        s1 += g[1]
        s2 += g[2]
        # corrected gradient B_b^T grad W of b: the dual of the corrected velocity gradient
        gb = _bt_vec(B, b, g, d)
        r0 = r1 = r2 = 0.0  # artificial stress; off, R is zero and its loads are skipped
        if w_spacing > 0.0:
            fn = (_w(r, h, d) / w_spacing) ** n_as
            q0 += fn * g[0]
            q1 += fn * g[1]
            q2 += fn * g[2]
            rb = _mat_vec(R, b, g, d)
            r0, r1, r2 = fn * rb[0], fn * rb[1], fn * rb[2]
        tb = _mat_vec(T, b, gb, d)
        a0 += tb[0] + r0 - visc * g[0]
        a1 += tb[1] + r1 - visc * g[1]
        a2 += tb[2] + r2 - visc * g[2]
    sv = (s0, s1, s2)
    qv = (q0, q1, q2)
    ta = _mat_vec(T, a, _bt_vec(B, a, sv, d), d)
    ra = _mat_vec(R, a, qv, d)
    acc[a, 0] = a0 + ta[0] + ra[0]
    acc[a, 1] = a1 + ta[1] + ra[1]
    if d == 3:
        acc[a, 2] = a2 + ta[2] + ra[2]


@loop_driver
def accelerations(x, v, m, rho, T, R, B, offsets, nbrs, mask, h, c0, alpha, beta, w_spacing, n_as, acc, dims):
    """M8 for every particle into acc (m/s^2): stress, artificial viscosity and stress over its neighbours."""
    for a in prange(x.shape[0]):
        _acceleration_particle(loop_index(a), x, v, m, rho, T, R, B, offsets, nbrs, mask, h, c0, alpha, beta, w_spacing,
                               n_as, acc, dims)


@particle_kernel
def _hourglass_particle(a, x, F, vector, penalty, m, offsets, nbrs, mask, acc, dims):
    # Ganzenmueller (2015) penalty on the non-affine part of each pair's motion: a central pair force.
    # vector (X_ab) and penalty come from the reference configuration (strain.BondGeometry).
    d = len(dims)
    masked = mask.shape[0] > 0
    f0 = f1 = f2 = 0.0
    for s in range(offsets[a], offsets[a + 1]):
        if masked and mask[s] == 0:
            continue
        b = nbrs[s]
        R = (vector[s, 0], vector[s, 1], vector[s, 2])
        r0 = x[b, 0] - x[a, 0]
        r1 = x[b, 1] - x[a, 1]
        r2 = x[b, 2] - x[a, 2] if d == 3 else 0.0
        r = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        if penalty[s] == 0.0 or r == 0.0:
            continue
        # ((F_a + F_b) X_ab - 2 x_ab) . x_ab / r: the two particles' affine predictions against the pair
        fa, fb = _mat_vec(F, a, R, d), _mat_vec(F, b, R, d)
        p0 = fa[0] + fb[0] - 2.0 * r0
        p1 = fa[1] + fb[1] - 2.0 * r1
        p2 = fa[2] + fb[2] - 2.0 * r2
        err = (p0 * r0 + p1 * r1 + p2 * r2) / r
        # err > 0: the pair is closer than its neighbourhood's affine motion predicts; push a away from b
        scale = penalty[s] * err / r
        f0 += scale * r0
        f1 += scale * r1
        f2 += scale * r2
    acc[a, 0] += f0 / m[a]
    acc[a, 1] += f1 / m[a]
    if d == 3:
        acc[a, 2] += f2 / m[a]


@loop_driver
def add_hourglass_forces(x, F, vector, penalty, m, offsets, nbrs, mask, acc, dims):
    """Add the hourglass penalty (Ganzenmueller 2015) of every particle to acc (m/s^2)."""
    for a in prange(x.shape[0]):
        _hourglass_particle(loop_index(a), x, F, vector, penalty, m, offsets, nbrs, mask, acc, dims)


@loop_driver
def break_bonds(X, x, eps_p, offsets, nbrs, intact, kind, threshold, broke):
    # kind 0: bond stretch |x_ab| / |X_ab| - 1 > threshold; kind 1: mean plastic strain > threshold.
    # The test reads a and b symmetrically, so both directed entries of a pair break together.
    d = X.shape[1]
    for a in prange(X.shape[0]):
        count = 0
        for s in range(offsets[a], offsets[a + 1]):
            if intact[s] == 0:
                continue
            b = nbrs[s]
            if kind == 0:
                r2 = 0.0
                ref2 = 0.0
                for k in range(d):
                    r2 += (x[a, k] - x[b, k]) ** 2
                    ref2 += (X[a, k] - X[b, k]) ** 2
                exceeded = ref2 > 0.0 and math.sqrt(r2 / ref2) - 1.0 > threshold
            else:
                exceeded = 0.5 * (eps_p[a] + eps_p[b]) > threshold
            if exceeded:
                intact[s] = 0
                count += 1
        broke[a] = count


@loop_driver
def pair_mask(offsets, nbrs, ref_offsets, ref_nbrs, intact, mask):
    # mask[s] = 0 where the current pair s (a, b) is a broken bond; 1 otherwise (intact bond, or no bond)
    for a in prange(offsets.shape[0] - 1):
        for s in range(offsets[a], offsets[a + 1]):
            b = nbrs[s]
            keep = 1
            for t in range(ref_offsets[a], ref_offsets[a + 1]):
                if ref_nbrs[t] == b:
                    keep = intact[t]
                    break
            mask[s] = keep
