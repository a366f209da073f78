"""Solid materials: isotropic elasticity, J2 plasticity with linear hardening (M11), failure criteria.

A :class:`Material` holds the data (SI: kg/m^3, Pa) and derives the moduli

    K = E / (3 (1 - 2 nu))        G = E / (2 (1 + nu))

and two speeds: the bulk sound speed c0 = sqrt(K / rho) (the EOS and the artificial
viscosity use it, as Gray, Monaghan & Swift 2001 do) and the fastest elastic wave,
c_p = sqrt((K + 4 G / 3) / rho), which limits the stable time step.

Plasticity (M11) is von Mises with linear isotropic hardening, integrated by radial
return: for a trial deviator S*, the equivalent stress q* = sqrt(3/2 S*:S*) is compared
with the current yield stress sigma_y + H eps_p; beyond it the plastic-strain increment is
d eps_p = (q* - sigma_y - H eps_p) / (3 G + H) and S* is scaled back onto the (grown)
yield surface, S = S* (sigma_y + H (eps_p + d eps_p)) / q*. This is the exact
integration of the elastic-plastic matrix D^ep for a radial increment. In 2D (plane
strain) the out-of-plane deviator S_zz = -(S_xx + S_yy) enters q; it is not stored,
because the elastic update and the return both keep the 3D deviator traceless.

Materials register by name in :data:`MATERIALS` (DESIGN.md principle 7).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..backend import FLOAT, loop_driver, loop_index, particle_kernel, prange

#: Failure criteria a material may carry (docs/method.md section 4, fracture).
FAILURE_KINDS = ("max-principal-strain", "plastic-strain")


@dataclass(frozen=True)
class FailureCriterion:
    """Failure when the maximum principal strain or the equivalent plastic strain exceeds ``threshold``.

    With :class:`~hydroelastic.solid.sph_solid.SPHSolid`'s default ``fracture="bonds"`` it is
    applied per pair bond: ``max-principal-strain`` to the bond's stretch, ``plastic-strain`` to
    the pair's mean plastic strain (see :mod:`.sph_solid`).
    """

    kind: str
    threshold: float  # dimensionless strain

    def __post_init__(self):
        if self.kind not in FAILURE_KINDS:
            raise ValueError(f"failure kind must be one of {FAILURE_KINDS}, not {self.kind!r}")
        if not self.threshold > 0.0:
            raise ValueError("failure threshold must be > 0")


@dataclass(frozen=True)
class Material:
    """An isotropic elastic(-plastic) solid: density (kg/m^3), E and yield/hardening moduli (Pa), nu."""

    density: float
    youngs_modulus: float
    poisson_ratio: float
    yield_stress: float | None = None   # Pa; None: perfectly elastic
    hardening_modulus: float = 0.0      # Pa, H = d sigma_y / d eps_p (linear isotropic hardening)
    failure: FailureCriterion | None = None

    def __post_init__(self):
        if not (self.density > 0.0 and self.youngs_modulus > 0.0):
            raise ValueError("density and Young's modulus must be > 0")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError("Poisson's ratio must lie in (-1, 0.5)")
        if self.yield_stress is not None and not self.yield_stress > 0.0:
            raise ValueError("yield stress must be > 0 (or None for an elastic material)")
        if self.hardening_modulus < 0.0:
            raise ValueError("hardening modulus must be >= 0")

    @property
    def bulk_modulus(self) -> float:
        """K = E / (3 (1 - 2 nu)) in Pa."""
        return self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) in Pa."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def sound_speed(self) -> float:
        """Bulk sound speed c0 = sqrt(K / rho) in m/s (EOS, artificial viscosity)."""
        return math.sqrt(self.bulk_modulus / self.density)

    @property
    def wave_speed(self) -> float:
        """Fastest elastic (longitudinal) wave speed sqrt((K + 4 G / 3) / rho) in m/s (time-step limit)."""
        return math.sqrt((self.bulk_modulus + 4.0 * self.shear_modulus / 3.0) / self.density)

    @property
    def plastic(self) -> bool:
        """Whether a yield stress is set."""
        return self.yield_stress is not None

    @property
    def tangent_modulus(self) -> float:
        """Uniaxial elastic-plastic tangent E H / (E + H) in Pa (E when elastic)."""
        if not self.plastic:
            return self.youngs_modulus
        return self.youngs_modulus * self.hardening_modulus / (self.youngs_modulus + self.hardening_modulus)

    def pressure(self, density) -> np.ndarray:
        """EOS P = K (rho / rho0 - 1) in Pa for densities in kg/m^3."""
        return self.bulk_modulus * (np.asarray(density, dtype=FLOAT) / self.density - 1.0)

    def yield_parameters(self) -> tuple[float, float]:
        """(sigma_y, H) in Pa for the compiled kernels; sigma_y = inf when elastic."""
        return (math.inf if self.yield_stress is None else float(self.yield_stress)), float(self.hardening_modulus)


MATERIALS: dict[str, Material] = {}


def register_material(name: str, material: Material) -> Material:
    """Register ``material`` under ``name`` in :data:`MATERIALS` and return it."""
    MATERIALS[name] = material
    return material


# Gray, Monaghan & Swift (2001) oscillating plate; also the Hoppe ring example of the reference notes
register_material("gms-rubber", Material(1000.0, 2.0e6, 0.3975))
# the paper's PVC ring (docs/method.md section 8)
register_material("pvc", Material(1700.0, 3.4e9, 0.38))
# a mild steel with linear hardening, for plastic tests
register_material("mild-steel", Material(7850.0, 200.0e9, 0.3, yield_stress=250.0e6, hardening_modulus=20.0e9))


@particle_kernel
def _deviator_norm2(S, a, dim):
    # S:S of the 3D deviator; in 2D (plane strain) the unstored S_zz = -(S_xx + S_yy) is included
    s2 = 0.0
    for i in range(dim):
        for j in range(dim):
            s2 += S[a, i, j] * S[a, i, j]
    if dim == 2:
        szz = S[a, 0, 0] + S[a, 1, 1]
        s2 += szz * szz
    return s2


@particle_kernel
def _radial_return_particle(S, eps_p, a, dim, G, sigma_y, H):
    # M11: returns the plastic-strain increment and scales S[a] back onto the yield surface
    q = math.sqrt(1.5 * _deviator_norm2(S, a, dim))
    yield_now = sigma_y + H * eps_p[a]
    if q <= yield_now:
        return 0.0
    d_eps = (q - yield_now) / (3.0 * G + H)
    scale = (yield_now + H * d_eps) / q
    for i in range(dim):
        for j in range(dim):
            S[a, i, j] *= scale
    eps_p[a] += d_eps
    return d_eps


@loop_driver
def _radial_return_all(S, eps_p, G, sigma_y, H):
    dim = S.shape[1]
    for a in prange(S.shape[0]):
        _radial_return_particle(S, eps_p, loop_index(a), dim, G, sigma_y, H)


def radial_return(deviatoric_stress: np.ndarray, plastic_strain: np.ndarray, material: Material) -> None:
    """M11 in place: return trial deviators S (N, d, d) in Pa onto the yield surface, growing eps_p (N,)."""
    if not material.plastic:
        return
    sigma_y, H = material.yield_parameters()
    _radial_return_all(deviatoric_stress, plastic_strain, material.shear_modulus, sigma_y, H)


def von_mises(deviatoric_stress: np.ndarray) -> np.ndarray:
    """Equivalent stress sqrt(3/2 S:S) (Pa) of deviators (N, d, d); 2D is plane strain (S_zz implied)."""
    S = np.asarray(deviatoric_stress, dtype=FLOAT)
    s2 = np.einsum("nij,nij->n", S, S)
    if S.shape[1] == 2:
        s2 = s2 + (S[:, 0, 0] + S[:, 1, 1]) ** 2
    return np.sqrt(1.5 * s2)
