"""The fluid load on the SPH particles (docs/method.md section 4, M12) and its checks.

M12 samples the fluid pressure gradient with SPH over the body's own particles, with P_b
the grid pressure interpolated to particle b (step 6):

    F_fsi(r_a) = - (1 / rho_a) sum_b m_b (P_b / rho_b) grad_a W(r_a - r_b, h)       ("raw")

so that the force on particle a is m_a F_fsi = - V_a (grad P)_a. Summed over a body this is
sum_b V_b P_b grad Phi(x_b), Phi = sum_a V_a W the Shepard sum, whose gradient lives in the
outer 2h of the body: the surface integral of -P n, weighted by how far Phi falls inside the
particle region. At the body's outermost particles Phi is only about 0.6, so for a linear
pressure the raw sum recovers well under the full buoyancy: measured on a hydrostatic disk
(h = 1.3 spacings), 37 %, 44 % and 47 % of rho g V at 6, 12 and 24 particles across
(tests/test_coupling.py).

The default ("corrected") is M12 with the two first-order fixes SPH uses for gradients at
truncated supports (Bonet and Lok 1999; the same correction B that the solid's velocity
gradient uses, :mod:`hydroelastic.solid.kernels`):

    (grad P)_a = B_a^T sum_b V_b (P_b - P_a) grad_a W_ab,
    B_a = [ sum_b V_b (x_b - x_a) (x) grad_a W_ab ]^-1

It equals the raw M12 in the body's interior (where sum_b V_b grad_a W_ab = 0 and B = I),
is exact for a linear pressure everywhere, and so its sum over the body is the volume
integral of -grad P over the particle region, which is the surface integral of -P n
over that region's boundary (Gauss): buoyancy within round-off in a hydrostatic field.
"""
from __future__ import annotations

import numpy as np

from ..backend import FLOAT
from ..solid.kernels import corrected_gradient, kernel_gradient

FORMS = ("corrected", "raw")


def pressure_forces(positions, volumes, pressures, neighbours, h: float, form: str = "corrected") -> np.ndarray:
    """Force m_a F_fsi (N, d) in N (N/m in 2D) on every particle from the pressures P_b (Pa) at the particles (M12).

    ``positions`` (N, d) m, ``volumes`` (N,) m^d, ``neighbours`` a CSR pair (offsets, indices)
    within the kernel support 2h (m); ``form`` "corrected" (default) or "raw" (see the module).
    """
    if form not in FORMS:
        raise ValueError(f"unknown M12 form {form!r}; known: {FORMS}")
    x = np.ascontiguousarray(positions, dtype=FLOAT)
    n, d = x.shape
    vol = np.ascontiguousarray(volumes, dtype=FLOAT)
    p = np.asarray(pressures, dtype=FLOAT)
    if n == 0:
        return np.zeros((0, d), dtype=FLOAT)
    if form == "corrected":
        field = np.zeros((n, d), dtype=FLOAT)
        field[:, 0] = p
        grad, _ = corrected_gradient(x, field, vol, neighbours, h, corrected=True)
        return -vol[:, None] * grad[:, 0, :]
    offsets, indices = neighbours
    a = np.repeat(np.arange(n), np.diff(offsets))
    b = indices
    gw = kernel_gradient(x[a] - x[b], h)  # grad_a W_ab
    contrib = (vol[b] * p[b])[:, None] * gw
    grad = np.zeros((n, d), dtype=FLOAT)
    np.add.at(grad, a, contrib)
    return -vol[:, None] * grad


def surface_pressure_force(pressure_at, centre, radius: float, dimension: int, samples: int = 720) -> np.ndarray:
    """- integral of P n dS (N, or N/m in 2D) over a circle (2D) or sphere (3D) of ``radius`` (m) about ``centre``.

    ``pressure_at`` maps points (M, d) m to pressures (M,) Pa; midpoint rule in angle
    (2D) or on a latitude-longitude net (3D) with ``samples`` points along the equator.
    """
    centre = np.asarray(centre, dtype=FLOAT)
    if dimension == 2:
        theta = (np.arange(samples) + 0.5) * 2.0 * np.pi / samples
        n = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        p = pressure_at(centre + radius * n)
        return -(p[:, None] * n).sum(axis=0) * radius * 2.0 * np.pi / samples
    rows = max(samples // 2, 4)
    polar = (np.arange(rows) + 0.5) * np.pi / rows
    azim = (np.arange(samples) + 0.5) * 2.0 * np.pi / samples
    tp, ap = np.meshgrid(polar, azim, indexing="ij")
    n = np.stack([np.sin(tp) * np.cos(ap), np.sin(tp) * np.sin(ap), np.cos(tp)], axis=-1).reshape(-1, 3)
    area = (radius ** 2 * np.sin(tp) * (np.pi / rows) * (2.0 * np.pi / samples)).reshape(-1)
    p = pressure_at(centre + radius * n)
    return -(p[:, None] * n * area[:, None]).sum(axis=0)
