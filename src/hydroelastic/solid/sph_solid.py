"""The SPH elastic-plastic solid: one sub-step of M7-M11 (docs/method.md section 4).

Time integration is kick-drift-kick: v += dt/2 a; x += dt v; the rates from the
mid-step velocity at the new positions update rho and S over dt; the new stress gives
a; v += dt/2 a. Fixed velocity components follow the prescribed velocity throughout.
The stable step is dt = cfl h / (c_p + max |v|) with c_p the longitudinal wave speed;
:meth:`SPHSolid.advance` covers any dt in equal sub-steps no larger than that.

The rates and forces of each particle, and the fracture by bonds, are in :mod:`.sph_forces`.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..backend import FLOAT
from .kernels import NO_MASK, SUPPORT, _gradients, dimension_token, kernel
from .materials import Material
from .neighbours import NeighbourList
from .contact import WallContact, contact_dt, reach
from .particles import ParticleSet
from .sph_forces import accelerations, add_hourglass_forces, break_bonds, pair_mask, update_stresses
from .strain import BondGeometry, principal_strains, reference_neighbours, small_strain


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
        #: contact (:mod:`.contact`): the walls the particles touch, and the force (N, d) N other bodies'
        #: particles exert (set by the coupling before each sub-step's second half); both act in every sub-step
        self.walls: WallContact | None = None
        self.pair_force: np.ndarray | None = None
        self.contact_force = np.zeros((n, d), dtype=FLOAT)  # N: the contact forces of the last evaluation
        self._substep = 0.0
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
            pair_mask(self.neighbours.offsets, self.neighbours.indices, offsets, indices, self.bond_intact, mask)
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
        update_stresses(self.velocity_gradient, p.deviatoric_stress, p.density, p.plastic_strain, released, dt,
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
        break_bonds(p.reference_positions, p.positions, p.plastic_strain, offsets, indices, self.bond_intact,
                    0 if crit.kind == "max-principal-strain" else 1, float(crit.threshold), broke)
        if broke.any():
            self.broken_bonds += int(broke.sum()) // 2
            p.failed |= broke > 0
            self._released = self.damage() >= 1.0

    def _forces(self) -> None:
        # always called right after _rates at the same positions: its neighbour list is current
        p = self.particles
        w_spacing = float(kernel(p.spacing, self.h, p.dimension)) if self.artificial_stress > 0.0 else 0.0
        accelerations(p.positions, p.velocities, p.mass, p.density, self._t_over_rho2, self._artificial,
                      self.correction, self.neighbours.offsets, self.neighbours.indices, self._current_mask(), self.h,
                      self.material.sound_speed, self.alpha, self.beta, w_spacing, self.exponent, self.acceleration,
                      self._dims)
        if self.hourglass > 0.0:
            self._add_hourglass(self.acceleration)
        self.acceleration += self.gravity + p.external_force / p.mass[:, None]
        self._add_contact()
        self._forces_current = True

    def _add_contact(self) -> None:
        # the walls' and the other bodies' contact forces at the current state, into the accelerations
        p, f = self.particles, self.contact_force
        f[:] = 0.0
        touching = False
        if self.walls is not None:
            self.walls.add_forces(p.positions, p.velocities, self._substep or self.stable_dt(), f)
            touching = bool(self.walls.overlap.any())
        if self.pair_force is not None:
            f += self.pair_force
            touching = True
        if touching:
            self.acceleration += f / p.mass[:, None]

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
        add_hourglass_forces(self.particles.positions, F, geometry.vector, geometry.penalty, self.particles.mass,
                             offsets, indices, mask, acc, self._dims)

    def initialise(self) -> None:
        """Stress state and accelerations of the current configuration (done by the first step if not called)."""
        self._rates()
        self._update_stress(0.0)
        self._forces()

    def step(self, dt: float) -> None:
        """Advance one sub-step of ``dt`` seconds (kick-drift-kick; dt should not exceed :meth:`stable_dt`)."""
        self.begin_step(dt)
        self.end_step(dt)

    def begin_step(self, dt: float) -> None:
        """First half of :meth:`step`: half kick and drift to t + dt (then other bodies' contact may be set)."""
        p = self.particles
        if not self._forces_current:
            self.initialise()
        self._substep = float(dt)
        p.velocities += 0.5 * dt * self.acceleration
        self._apply_constraints(self.time + 0.5 * dt)
        p.positions += dt * p.velocities
        self.time += dt

    def end_step(self, dt: float) -> None:
        """Second half of :meth:`step`: rates, stress and forces at the new positions, the second half kick."""
        p = self.particles
        self._rates()
        self._update_stress(dt)
        self._forces()
        p.velocities += 0.5 * dt * self.acceleration
        self._apply_constraints(self.time)
        self.step_count += 1

    def contact_stable_dt(self, dt: float, touching_others: bool = False) -> float:
        """The sub-step (s) over dt (s) that resolves the contact (:data:`.contact.CONTACT_STEPS` a period), inf if none.

        Only while a particle may touch a wall within dt (its surface within :func:`.contact.reach`) or, with
        ``touching_others``, another body.
        """
        if self.walls is None:
            return math.inf
        p = self.particles
        if touching_others or self.walls.near(p.positions, reach(p.velocities, dt, p.spacing)):
            return contact_dt(self.walls.omega())
        return math.inf

    def advance(self, dt: float, touching_others: bool = False) -> int:
        """Advance ``dt`` seconds in equal stable sub-steps (the solid's M of docs/method.md section 2); return M.

        The sub-step is the smaller of :meth:`stable_dt` and :meth:`contact_stable_dt`.
        """
        if dt <= 0.0:
            return 0
        limit = min(self.stable_dt(), self.contact_stable_dt(dt, touching_others))
        substeps = max(1, math.ceil(dt / limit * (1.0 - 1e-12)))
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
        accelerations(p.positions, p.velocities, p.mass, p.density, zeros, zeros, self.correction,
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
        internal = self.acceleration - self.gravity - (p.external_force + self.contact_force) / p.mass[:, None]
        return p.mass @ internal
