"""The SPH solid's particles as a structure of arrays (DESIGN.md principle 5).

Every per-particle quantity is one array whose first axis is the particle: vectors
(N, d), tensors (N, d, d). Units are SI: m, m/s, kg, kg/m^3, Pa, N.

``reference_positions`` and ``reference_volumes`` are the initial configuration that the
deformation gradient (and so the strain output, :mod:`.strain`) is measured against.
``fixed`` marks constrained velocity components (N, d): a clamped particle has all of
its components fixed, a frictionless grip only the normal one. Fixed components follow
the solid's prescribed velocity (zero unless set) instead of the forces.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..backend import FLOAT


@dataclass
class ParticleSet:
    """Positions, velocities, mass, density, deviatoric stress and history of N solid particles."""

    positions: np.ndarray            # (N, d) m
    velocities: np.ndarray           # (N, d) m/s
    mass: np.ndarray                 # (N,) kg
    density: np.ndarray              # (N,) kg/m^3
    deviatoric_stress: np.ndarray    # (N, d, d) Pa
    plastic_strain: np.ndarray       # (N,) equivalent plastic strain
    reference_positions: np.ndarray  # (N, d) m, initial configuration
    reference_volumes: np.ndarray    # (N,) m^d (m^2 per metre of depth in 2D)
    spacing: float                   # m, initial inter-particle spacing
    fixed: np.ndarray = field(default=None)           # (N, d) bool, constrained velocity components
    failed: np.ndarray = field(default=None)          # (N,) bool, particles past the failure criterion
    external_force: np.ndarray = field(default=None)  # (N, d) N, applied loads (FSI, point loads)

    def __post_init__(self):
        n, d = self.positions.shape
        if d not in (2, 3):
            raise ValueError("particles must be 2D or 3D")
        if self.fixed is None:
            self.fixed = np.zeros((n, d), dtype=bool)
        if self.failed is None:
            self.failed = np.zeros(n, dtype=bool)
        if self.external_force is None:
            self.external_force = np.zeros((n, d), dtype=FLOAT)

    @classmethod
    def from_positions(cls, positions, volumes, density: float, spacing: float, velocities=None) -> "ParticleSet":
        """Particles at rest at ``positions`` (N, d) m with ``volumes`` (N,) m^d and uniform density kg/m^3."""
        x = np.array(positions, dtype=FLOAT)
        n, d = x.shape
        vol = np.broadcast_to(np.asarray(volumes, dtype=FLOAT), (n,)).copy()
        v = np.zeros((n, d), dtype=FLOAT) if velocities is None else np.array(velocities, dtype=FLOAT)
        return cls(positions=x, velocities=v, mass=density * vol, density=np.full(n, density, dtype=FLOAT),
                   deviatoric_stress=np.zeros((n, d, d), dtype=FLOAT), plastic_strain=np.zeros(n, dtype=FLOAT),
                   reference_positions=x.copy(), reference_volumes=vol, spacing=float(spacing))

    @property
    def n(self) -> int:
        """Number of particles."""
        return self.positions.shape[0]

    @property
    def dimension(self) -> int:
        """Spatial dimension d (2 or 3)."""
        return self.positions.shape[1]

    @property
    def clamped(self) -> np.ndarray:
        """(N,) bool: particles with every velocity component fixed."""
        return np.all(self.fixed, axis=1)

    def clamp(self, mask, axes=None) -> None:
        """Fix the velocity components ``axes`` (default all) of the particles selected by ``mask``."""
        mask = np.asarray(mask)
        cols = range(self.dimension) if axes is None else np.atleast_1d(axes)
        for c in cols:
            self.fixed[mask, c] = True

    def volumes(self) -> np.ndarray:
        """Current volumes m / rho (m^d)."""
        return self.mass / self.density

    def momentum(self) -> np.ndarray:
        """Total linear momentum sum m v (kg m/s), shape (d,)."""
        return self.mass @ self.velocities

    def kinetic_energy(self) -> float:
        """Total kinetic energy sum m |v|^2 / 2 (J, or J/m in 2D)."""
        return 0.5 * float(np.sum(self.mass * np.sum(self.velocities ** 2, axis=1)))

    def centre_of_mass(self) -> np.ndarray:
        """Centre of mass (m), shape (d,)."""
        return self.mass @ self.positions / np.sum(self.mass)

    def displacements(self) -> np.ndarray:
        """Displacements x - X from the reference configuration (m), shape (N, d)."""
        return self.positions - self.reference_positions
