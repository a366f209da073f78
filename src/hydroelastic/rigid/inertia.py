"""Mass properties of a body from its particles (docs/method.md section 5, after Baraff).

    r_g = sum m_i r_i / M        I = sum m_i ((r_i - r_g).(r_i - r_g) 1 - (r_i - r_g)(r_i - r_g)^T)

Positions of shape (N, 3) give the full 3 x 3 tensor; (N, 2) give the scalar I_zz of a
planar body (the only component a body turning in its plane needs). The particle loops
are NumPy reductions: a hull has ~1e4 particles and this runs once per sub-step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _check(masses, positions) -> tuple[np.ndarray, np.ndarray]:
    m = np.asarray(masses, dtype=float).reshape(-1)
    r = np.asarray(positions, dtype=float)
    if r.ndim != 2 or r.shape[1] not in (2, 3) or r.shape[0] != m.shape[0]:
        raise ValueError(f"positions must be (N, 2) or (N, 3) with N = {m.shape[0]} masses; got {r.shape}")
    if m.shape[0] == 0 or np.sum(m) <= 0.0:
        raise ValueError("a body needs particles with a positive total mass")
    return m, r


def total_mass(masses) -> float:
    """Total mass M = sum m_i (kg)."""
    return float(np.sum(np.asarray(masses, dtype=float)))


def centre_of_gravity(masses, positions) -> np.ndarray:
    """Centre of gravity r_g = sum m_i r_i / M (m), shape (d,)."""
    m, r = _check(masses, positions)
    return (m @ r) / np.sum(m)


def inertia_tensor(masses, positions, origin=None) -> np.ndarray | float:
    """Inertia about origin (default r_g): 3D the tensor (3, 3), 2D the scalar I_zz (kg m^2)."""
    m, r = _check(masses, positions)
    centre = centre_of_gravity(m, r) if origin is None else np.asarray(origin, dtype=float)
    # subtract first: sum m r r^T - M r_g r_g^T would lose digits for a body far from the origin
    a = r - centre
    if r.shape[1] == 2:
        return float(np.sum(m * np.einsum("ij,ij->i", a, a)))
    second = np.einsum("i,ij,ik->jk", m, a, a)
    return np.trace(second) * np.eye(3) - second


def parallel_axis(inertia_cg, mass: float, offset) -> np.ndarray | float:
    """Inertia (kg m^2) about a point at offset (m) from r_g: I_cg + M (|d|^2 1 - d d^T) (2D: I_cg + M |d|^2)."""
    d = np.asarray(offset, dtype=float)
    if np.ndim(inertia_cg) == 0:
        return float(inertia_cg) + mass * float(d @ d)
    return np.asarray(inertia_cg, dtype=float) + mass * ((d @ d) * np.eye(3) - np.outer(d, d))


def principal_axes(inertia) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (kg m^2, ascending) and axes (columns, a proper rotation) of a 3 x 3 inertia tensor."""
    moments, axes = np.linalg.eigh(0.5 * (np.asarray(inertia, dtype=float) + np.asarray(inertia, dtype=float).T))
    if np.linalg.det(axes) < 0.0:  # a reflection is no orientation: flip one axis
        axes[:, 2] = -axes[:, 2]
    return moments, axes


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of gravity (m, shape (d,)) and inertia about it (kg m^2: (3, 3) in 3D, I_zz in 2D)."""

    mass: float
    centre: np.ndarray
    inertia: np.ndarray | float

    @property
    def dimension(self) -> int:
        """2 or 3, from the centre's length."""
        return int(self.centre.shape[0])


def mass_properties(masses, positions) -> MassProperties:
    """Mass (kg), centre of gravity (m) and inertia about it (kg m^2) of a particle set."""
    m, r = _check(masses, positions)
    centre = centre_of_gravity(m, r)
    return MassProperties(float(np.sum(m)), centre, inertia_tensor(m, r, centre))
