"""Mixture properties of the three phases (docs/method.md M1): rho = sum rho_I phi_I, mu = sum mu_I phi_I."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..backend import loop_driver, prange


@dataclass(frozen=True)
class PhaseProperties:
    """Density (kg/m^3), dynamic viscosity (Pa s) and sound speed (m/s, None = incompressible) of one phase."""

    density: float
    viscosity: float
    sound_speed: float | None = None


@loop_driver
def _mixture(phi_liquid, phi_solid, phi_gas, rho, mu, r1, r2, r3, rho_solid, per_cell, m1, m2, m3):
    # the solid's density is r3 everywhere, or rho_solid[i, j, k] where per_cell (bodies of several densities)
    n0, n1, n2 = rho.shape
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
                f2 = min(max(phi_liquid[i, j, k], 0.0), 1.0)
                f3 = min(max(phi_solid[i, j, k], 0.0), 1.0)
                total = f2 + f3
                if total > 1.0:  # renormalise so the three fractions still sum to one
                    f2 /= total
                    f3 /= total
                f1 = 1.0 - f2 - f3
                phi_gas[i, j, k] = f1
                rho3 = rho_solid[i, j, k] if per_cell else r3
                rho[i, j, k] = r1 * f1 + r2 * f2 + rho3 * f3
                mu[i, j, k] = m1 * f1 + m2 * f2 + m3 * f3


def mixture_properties(phi_liquid, phi_solid, gas, liquid, solid, phi_gas, rho, mu, solid_density=None):
    """Fill phi_gas = 1 - phi_liquid - phi_solid, density (kg/m^3) and viscosity (Pa s) by M1, all cells.

    ``solid_density`` (kg/m^3, a cell array) replaces the uniform density of ``solid`` where given.
    """
    per_cell = solid_density is not None
    field = solid_density if per_cell else np.zeros((1, 1, 1))
    _mixture(phi_liquid, phi_solid, phi_gas, rho, mu, gas.density, liquid.density, solid.density, field, per_cell,
             gas.viscosity, liquid.viscosity, solid.viscosity)


def compressibility(phi_gas, gas: PhaseProperties, dt: float) -> np.ndarray | None:
    """The C-CUP diagonal term of M5, phi_gas / (rho_gas c^2 dt^2) (1/(Pa s^2)), or None when incompressible.

    Wood's mixture rule with an incompressible liquid and solid: only the gas
    fraction of a cell is compressible.
    """
    if gas.sound_speed is None:
        return None
    return phi_gas / (gas.density * gas.sound_speed ** 2 * dt * dt)


#: phi_3 from which a cell counts as covered by a body's footprint (the kernel's far tail is below it)
FOOTPRINT_THRESHOLD = 0.01


def near_bodies(phi_solid: np.ndarray, three_d: bool, reach: int = 1) -> np.ndarray:
    """Mask of the cells with phi_3 >= FOOTPRINT_THRESHOLD or within ``reach`` cells of one (all storage cells).

    The gas M1 leaves there (phi_1 = 1 - phi_2 - phi_3) is mostly a film between the footprint's
    kernel-smoothed edge and the liquid's own profile, which ends about half a cell further out.
    """
    from scipy.ndimage import maximum_filter
    size = (2 * reach + 1, 2 * reach + 1, 2 * reach + 1 if three_d else 1)
    return maximum_filter(phi_solid, size=size, mode="nearest") >= FOOTPRINT_THRESHOLD
