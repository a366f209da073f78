"""The SPH elastic-plastic solid: one sub-step of M7-M11 (docs/method.md section 4).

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

Time integration is kick-drift-kick: v += dt/2 a; x += dt v; the rates from the
mid-step velocity at the new positions update rho and S over dt; the new stress gives
a; v += dt/2 a. Fixed velocity components follow the prescribed velocity throughout.
The stable step is dt = cfl h / (c_p + max |v|) with c_p the longitudinal wave speed;
:meth:`SPHSolid.advance` covers any dt in equal sub-steps no larger than that.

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
from typing import Callable

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, loop_index, particle_kernel, prange
from .kernels import NO_MASK, SUPPORT, _dwdr, _gradients, _w, dimension_token, kernel
from .materials import Material, _radial_return_particle
from .neighbours import NeighbourList
from .particles import ParticleSet
from .strain import BondGeometry, principal_strains, reference_neighbours, small_strain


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
def _stresses(L, S, rho, eps_p, failed, dt, G, K, rho0, sigma_y, H, eps_as, T, R, P, work, dims):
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
def _accelerations(x, v, m, rho, T, R, B, offsets, nbrs, mask, h, c0, alpha, beta, w_spacing, n_as, acc, dims):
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
def _hourglass(x, F, vector, penalty, m, offsets, nbrs, mask, acc, dims):
    for a in prange(x.shape[0]):
        _hourglass_particle(loop_index(a), x, F, vector, penalty, m, offsets, nbrs, mask, acc, dims)


@loop_driver
def _break_bonds(X, x, eps_p, offsets, nbrs, intact, kind, threshold, broke):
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
def _pair_mask(offsets, nbrs, ref_offsets, ref_nbrs, intact, mask):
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


class SPHSolid:
    """An SPH elastic-plastic solid (M7-M11): particles, one material, and its own sub-stepping.

    Parameters: ``smoothing_ratio`` h / spacing; ``alpha``, ``beta`` Monaghan's viscosity
    coefficients; ``artificial_stress`` Monaghan's eps (0: off; 0.3 is his value, but it
    lowers the tensile stiffness at every resolution: +3.4 % on the plate's period at
    H/5) with ``exponent`` n; ``gravity`` (d,) m/s^2; ``cfl`` the sub-step factor on
    h / (c_p + |v|max); ``corrected`` the kernel correction B; ``prescribed_velocity``
    t (s) -> (N, d) m/s for the particles' fixed components; ``skin`` the neighbour-list
    margin in units of h; ``hourglass`` Ganzenmueller's alpha_hg (0: off); ``fracture`` how a
    material's failure criterion acts: ``"bonds"`` (pair bonds break) or ``"particles"`` (a
    failed particle drops its deviatoric stress and tension).
    """

    def __init__(self, particles: ParticleSet, material: Material, smoothing_ratio: float = 1.3,
                 alpha: float = 1.0, beta: float = 1.0, artificial_stress: float = 0.0, exponent: int = 4,
                 gravity=None, cfl: float = 0.5, corrected: bool = True,
                 prescribed_velocity: Callable[[float], np.ndarray] | None = None, skin: float = 0.3,
                 hourglass: float = 10.0, fracture: str = "bonds"):
        """Set up the solid; h = ``smoothing_ratio`` spacings (m), ``gravity`` (d,) in m/s^2."""
        self.particles = particles
        self.material = material
        self.h = smoothing_ratio * particles.spacing
        self.alpha, self.beta = float(alpha), float(beta)
        self.artificial_stress, self.exponent = float(artificial_stress), int(exponent)
        d = particles.dimension
        self.gravity = np.zeros(d, dtype=FLOAT) if gravity is None else np.asarray(gravity, dtype=FLOAT)
        self.cfl = float(cfl)
        self.hourglass = float(hourglass)
        self.corrected = bool(corrected)
        self.prescribed_velocity = prescribed_velocity
        self.time = 0.0
        self.step_count = 0
        self.neighbours = NeighbourList(SUPPORT * self.h, skin * self.h)
        self._dims = dimension_token(d)
        n = particles.n
        self.velocity_gradient = np.zeros((n, d, d), dtype=FLOAT)
        self.correction = np.zeros((n, d, d), dtype=FLOAT)
        self.pressure = material.pressure(particles.density)
        self.acceleration = np.zeros((n, d), dtype=FLOAT)
        self._t_over_rho2 = np.zeros((n, d, d), dtype=FLOAT)
        self._artificial = np.zeros((n, d, d), dtype=FLOAT)
        self._work = np.zeros((n, 3, 3, 3), dtype=FLOAT)  # per-particle scratch, so kernels never allocate
        self._forces_current = False
        self._reference_neighbours = None
        self._geometry: BondGeometry | None = None    # the bonds' reference terms (hourglass, F)
        if fracture not in ("bonds", "particles"):
            raise ValueError(f"fracture must be 'bonds' or 'particles', not {fracture!r}")
        self.fracture = fracture
        self.bond_intact: np.ndarray | None = None  # uint8 per reference (bond) CSR entry, once bonds exist
        self.broken_bonds = 0                       # pairs (each counted once)
        self._released = np.zeros(n, dtype=bool)    # particles with no stress and no tension
        self._mask = NO_MASK                        # per current-neighbour entry; empty: no broken bond
        self._mask_key = None
        self._apply_constraints(0.0)

    # --- state -------------------------------------------------------------------------------
    def stress(self) -> np.ndarray:
        """Cauchy stress sigma = -P I + S (M9), (N, d, d) in Pa (in-plane part in 2D)."""
        d = self.particles.dimension
        return self.particles.deviatoric_stress - self.pressure[:, None, None] * np.eye(d)

    def strain_energy(self) -> float:
        """Elastic energy sum V (P^2 / (2 K) + S:S / (4 G)) in J (J/m in 2D, S_zz included)."""
        S = self.particles.deviatoric_stress
        s2 = np.einsum("nij,nij->n", S, S)
        if S.shape[1] == 2:
            s2 = s2 + (S[:, 0, 0] + S[:, 1, 1]) ** 2
        m = self.material
        return float(np.sum(self.particles.volumes()
                            * (self.pressure ** 2 / (2.0 * m.bulk_modulus) + s2 / (4.0 * m.shear_modulus))))

    def strain(self) -> np.ndarray:
        """Body-frame small strain U - I (N, d, d) against the initial configuration (see :mod:`.strain`).

        Over intact bonds only, once any has broken: each fragment's own strain.
        """
        return small_strain(self.particles, self.h, self.bonds(), self._bond_mask())

    # --- bonds (fracture) ----------------------------------------------------------------------
    def bonds(self) -> tuple[np.ndarray, np.ndarray]:
        """The bonds: reference neighbour pairs within 2h as CSR (offsets, indices), both directions."""
        if self._reference_neighbours is None:
            self._reference_neighbours = reference_neighbours(self.particles, self.h)
        return self._reference_neighbours

    def _bond_mask(self) -> np.ndarray:
        return NO_MASK if self.broken_bonds == 0 else self.bond_intact

    def intact_bonds(self) -> np.ndarray:
        """(B, 2) int: the unbroken bonds (a, b), a < b."""
        offsets, indices = self.bonds()
        a = np.repeat(np.arange(self.particles.n), np.diff(offsets))
        keep = a < indices
        if self.broken_bonds:
            keep &= self.bond_intact.astype(bool)
        return np.stack([a[keep], indices[keep]], axis=1)

    def damage(self) -> np.ndarray:
        """(N,) fraction of each particle's bonds that are broken (0: intact, 1: detached)."""
        offsets, _ = self.bonds()
        total = np.diff(offsets)
        if not self.broken_bonds:
            return np.zeros(self.particles.n)
        running = np.concatenate([[0], np.cumsum(self.bond_intact, dtype=np.int64)])
        intact = running[offsets[1:]] - running[offsets[:-1]]
        return np.where(total > 0, 1.0 - intact / np.maximum(total, 1), 0.0)

    def fragments(self, min_size: int = 1) -> tuple[int, np.ndarray]:
        """Connected pieces of the body over intact bonds: (count of pieces with >= min_size particles, labels (N,))."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        pairs = self.intact_bonds()
        n = self.particles.n
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, labels = connected_components(graph, directed=False)
        sizes = np.bincount(labels)
        return int(np.sum(sizes >= min_size)), labels

    def _current_mask(self) -> np.ndarray:
        # the broken-bond mask of the current neighbour list, rebuilt when the list or the bonds change
        if self.broken_bonds == 0:
            return NO_MASK
        key = (self.neighbours.builds, self.broken_bonds)
        if self._mask_key != key:
            offsets, indices = self.bonds()
            mask = np.ones(len(self.neighbours.indices), dtype=np.uint8)
            _pair_mask(self.neighbours.offsets, self.neighbours.indices, offsets, indices, self.bond_intact, mask)
            self._mask, self._mask_key = mask, key
        return self._mask

    def stable_dt(self) -> float:
        """Largest stable sub-step cfl h / (c_p + max |v|) in s (c_p the longitudinal wave speed)."""
        v = self.particles.velocities
        vmax = float(np.sqrt(np.max(np.sum(v * v, axis=1)))) if self.particles.n else 0.0
        return self.cfl * self.h / (self.material.wave_speed + vmax)

    # --- one sub-step --------------------------------------------------------------------------
    def _prescribed(self, t: float) -> np.ndarray:
        if self.prescribed_velocity is None:
            return np.zeros_like(self.particles.velocities)
        return np.broadcast_to(np.asarray(self.prescribed_velocity(t), dtype=FLOAT), self.particles.velocities.shape)

    def _apply_constraints(self, t: float) -> None:
        fixed = self.particles.fixed
        if fixed.any():
            self.particles.velocities[fixed] = self._prescribed(t)[fixed]

    def _rates(self) -> None:
        p = self.particles
        self.neighbours.update(p.positions)
        _gradients(p.positions, p.velocities, p.volumes(), self.neighbours.offsets, self.neighbours.indices,
                   self._current_mask(), self.h, self.corrected, self.velocity_gradient, self.correction, self._work,
                   self._dims)

    def _update_stress(self, dt: float) -> None:
        p, m = self.particles, self.material
        sigma_y, hardening = m.yield_parameters()
        released = p.failed if self.fracture == "particles" else self._released
        _stresses(self.velocity_gradient, p.deviatoric_stress, p.density, p.plastic_strain, released, dt,
                  m.shear_modulus, m.bulk_modulus, m.density, sigma_y, hardening, self.artificial_stress,
                  self._t_over_rho2, self._artificial, self.pressure, self._work, self._dims)
        if m.failure is not None:
            self._check_failure()

    def _check_failure(self) -> None:
        p, crit = self.particles, self.material.failure
        if self.fracture == "bonds":
            self._break_bonds(crit)
            return
        if crit.kind == "plastic-strain":
            p.failed |= p.plastic_strain > crit.threshold
        else:
            p.failed |= principal_strains(self.strain())[:, -1] > crit.threshold

    def _break_bonds(self, crit) -> None:
        p = self.particles
        offsets, indices = self.bonds()
        if self.bond_intact is None:
            self.bond_intact = np.ones(len(indices), dtype=np.uint8)
        broke = np.zeros(p.n, dtype=np.int64)
        _break_bonds(p.reference_positions, p.positions, p.plastic_strain, offsets, indices, self.bond_intact,
                     0 if crit.kind == "max-principal-strain" else 1, float(crit.threshold), broke)
        if broke.any():
            self.broken_bonds += int(broke.sum()) // 2
            p.failed |= broke > 0
            self._released = self.damage() >= 1.0

    def _forces(self) -> None:
        # always called right after _rates at the same positions: its neighbour list is current
        p = self.particles
        w_spacing = float(kernel(p.spacing, self.h, p.dimension)) if self.artificial_stress > 0.0 else 0.0
        _accelerations(p.positions, p.velocities, p.mass, p.density, self._t_over_rho2, self._artificial,
                       self.correction, self.neighbours.offsets, self.neighbours.indices, self._current_mask(), self.h,
                       self.material.sound_speed, self.alpha, self.beta, w_spacing, self.exponent, self.acceleration,
                       self._dims)
        if self.hourglass > 0.0:
            self._add_hourglass(self.acceleration)
        self.acceleration += self.gravity + p.external_force / p.mass[:, None]
        self._forces_current = True

    def _bond_geometry(self) -> BondGeometry:
        # the bonds' reference terms, once per bond list (a restored checkpoint brings its own list)
        bonds, coefficient = self.bonds(), self.hourglass * self.material.youngs_modulus
        g = self._geometry
        if g is None or g.bonds is not bonds or g.coefficient != coefficient or g.h != self.h:
            self._geometry = BondGeometry(self.particles, self.h, bonds, coefficient)
        return self._geometry

    def _add_hourglass(self, acc: np.ndarray) -> None:
        # Ganzenmueller's penalty (m/s^2) added to acc, with F over the intact bonds
        geometry = self._bond_geometry()
        offsets, indices = geometry.bonds
        mask = self._bond_mask()
        F = geometry.deformation_gradient(mask, key=self.broken_bonds)
        _hourglass(self.particles.positions, F, geometry.vector, geometry.penalty, self.particles.mass, offsets,
                   indices, mask, acc, self._dims)

    def initialise(self) -> None:
        """Stress state and accelerations of the current configuration (done by the first step if not called)."""
        self._rates()
        self._update_stress(0.0)
        self._forces()

    def step(self, dt: float) -> None:
        """Advance one sub-step of ``dt`` seconds (kick-drift-kick; dt should not exceed :meth:`stable_dt`)."""
        p = self.particles
        if not self._forces_current:
            self.initialise()
        p.velocities += 0.5 * dt * self.acceleration
        self._apply_constraints(self.time + 0.5 * dt)
        p.positions += dt * p.velocities
        self.time += dt
        self._rates()
        self._update_stress(dt)
        self._forces()
        p.velocities += 0.5 * dt * self.acceleration
        self._apply_constraints(self.time)
        self.step_count += 1

    def advance(self, dt: float) -> int:
        """Advance ``dt`` seconds in equal stable sub-steps (the solid's M of docs/method.md section 2); return M."""
        if dt <= 0.0:
            return 0
        substeps = max(1, math.ceil(dt / self.stable_dt() * (1.0 - 1e-12)))
        t_end = self.time + dt
        for _ in range(substeps - 1):
            self.step(dt / substeps)
        self.step(t_end - self.time)
        self.time = t_end
        return substeps

    def power_split(self) -> dict[str, float]:
        """Power (W, W/m in 2D) of the artificial viscosity and of the hourglass penalty, sum m_a v_a . a_a.

        Each is the pair sum of that term alone at the current state (one extra pair loop each),
        for energy budgets: the viscosity's power is never positive; the hourglass force is not
        derived from a potential, so its power has no fixed sign.
        """
        p = self.particles
        self.neighbours.update(p.positions)
        n, d = p.n, p.dimension
        zeros = np.zeros((n, d, d), dtype=FLOAT)
        acc = np.zeros((n, d), dtype=FLOAT)
        _accelerations(p.positions, p.velocities, p.mass, p.density, zeros, zeros, self.correction,
                       self.neighbours.offsets, self.neighbours.indices, self._current_mask(), self.h,
                       self.material.sound_speed, self.alpha, self.beta, 0.0, self.exponent, acc, self._dims)
        viscous = float(np.sum(p.mass[:, None] * p.velocities * acc))
        hourglass = 0.0
        if self.hourglass > 0.0:
            acc[:] = 0.0
            self._add_hourglass(acc)
            hourglass = float(np.sum(p.mass[:, None] * p.velocities * acc))
        return {"viscosity": viscous, "hourglass": hourglass}

    def pair_force_sum(self) -> np.ndarray:
        """Sum of m_a a_a (N) over all particles from the internal (pair) forces alone; zero by symmetry."""
        p = self.particles
        internal = self.acceleration - self.gravity - p.external_force / p.mass[:, None]
        return p.mass @ internal
