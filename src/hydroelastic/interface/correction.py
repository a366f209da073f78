"""Correction of the liquid density function by the free-surface particles (METHOD.md step 2, M2).

M2 raises the grid value where the particles say there is liquid, never lowers it::

    phi'(x_g) = max( phi(x_g), P(x_g) )

The particles' estimate ``P`` comes in two forms (``method``):

``"distance"`` (default): the particle level set of Enright et al. (2002), one-sided
    The distance functions (m, liquid positive):

    * ``d_G``, the grid's: signed distance to phi = 0.5 (:mod:`.levelset`), at cell centres;
    * ``d_P(x) = max_p (r_p - |x - x_p|)``, the particles': positive inside the union of the
      spheres of the *escaped* particles, those whose centre the grid surface has passed,
      ``d_G(x_p) < -ESCAPE r_p`` (ESCAPE = 0: the centre is on the gas side);
    * corrected: ``d = max(d_G, d_P)`` (Enright's ``phi+`` update with positive particles).

    phi is not a distance, so the corrected distance goes back to phi through each cell's own
    profile, linearised: with ``s = max(|grad phi|, SLOPE_FLOOR / dx)`` (central differences)
    the cell's phi would read ``phi + s (d - d_G)`` had its surface been ``d - d_G`` further
    out; that is capped by the same profile centred on the spheres' surface, ``0.5 + s d_P``,
    which only binds where ``d_G`` is far off (the grid lost the liquid: ``d_G = -far``)::

        P = clamp( min(phi + s (d_P - d_G), 0.5 + s d_P), 0, 1 )   where d_P > d_G,  else phi

    So particles the grid surface has not passed change nothing (phi is left exactly as it
    is when the particles agree with it), and an escaped particle moves the surface out by
    at most its own protrusion, without sharpening or widening the profile. Only the 3 x 3
    (x 3) cells around an escaped particle can change (``r_p + 1.5 dx`` reach).

    Measured alternatives (``verification/interface.py``, Zalesak 100 x 100, shape error /
    area error at t = T; without particles 2.09 % / -0.75 %):

    * every particle, ``P = clamp(0.5 + d_P / dx, 0, 1)`` (a 1-cell ramp): the ramp is sharper
      than the CIP profile, so the liquid side is re-steepened every step and the surface
      creeps outwards: area +5.4 %;
    * escaped particles "by more than their radius" (Enright's ESCAPE = 1): the CIP surface
      rarely moves that far in one revolution, 1.91 % / -0.59 %; ESCAPE = 0: 1.52 % / -0.14 %;
      a protrusion of half the radius (ESCAPE = -0.5) already creeps outwards (+5 % area).

``"kernel"``: M2 as METHOD.md writes it
    ``P = sum_p phi_p V_p W(|x_g - x_p|, h)``, ``W`` the cubic spline (support ``2h``),
    ``h = dx`` and ``V_p = dx^d / per_cell`` (a band filled at the target density sums to 1),
    every particle. Kept for comparison: the smoothed sum reaches past the surface into the gas,
    so every step lifts gas cells and the liquid grows without bound (measured on Zalesak 100:
    area +1044 % after one revolution).

After the change, the CIP gradient gets Yabe's non-advection update
``grad += grad(phi' - phi)`` (central differences, interior cells), scattered from the changed
cells only. The caller refills the halos of phi and grad.

Cost: the distance band around the surface (:mod:`.levelset`), a fixed window of cells per
particle, and a sort of the (cell, value) pairs.
"""
from __future__ import annotations

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, prange
from ..grid.staggered import StaggeredGrid
from .levelset import signed_distance_band, storage_origin
from .particles import FreeSurfaceParticles

METHODS = ("distance", "kernel")
#: A particle corrects phi once d_G(x_p) < -ESCAPE r_p: 0, its centre is on the gas side.
ESCAPE = 0.0
#: Smallest profile slope |grad phi| dx used: where the grid lost the liquid (flat phi) a
#: particle still lifts the cells its sphere covers above 0.5.
SLOPE_FLOOR = 0.25


@cell_kernel
def _cubic_spline(r, h, sigma):
    """Cubic-spline kernel W(r, h) (1/m^d): sigma / h^d normalisation folded into sigma, support 2h."""
    q = r / h
    if q < 1.0:
        return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return sigma * 0.25 * t * t * t
    return 0.0


@cell_kernel
def _particle_pairs(pos, radius, phi_p, phi, dgrid, floor_slope, n, cells, values, ox, oy, oz, dx, sz, reach,
                    kernel, h, sigma, volume, lo0, lo1, lo2, hi0, hi1, hi2, n1, n2):
    """(cell, P) pairs of particle n for the (2 reach + 1)^d cells around it; cell = -1 outside the interior.

    P: phi_p V_p W (kernel form), or (distance form) the cell's profile moved out to the sphere
    where the sphere reaches past the grid surface (d_P > d_G), 0 elsewhere (no change).
    """
    inv_dx = 1.0 / dx
    half = 0.5 * inv_dx
    x, y, z = pos[n, 0], pos[n, 1], pos[n, 2]
    # nearest cell centre: every centre within reach dx of the particle is in the window
    ic = int(np.floor((x - ox) * inv_dx + 0.5))
    jc = int(np.floor((y - oy) * inv_dx + 0.5))
    kc = int(np.floor((z - oz) * inv_dx + 0.5)) if sz else lo2
    width = 2 * reach + 1
    rz = reach * sz
    slot = n * width * width * (width if sz else 1)
    for i in range(ic - reach, ic + reach + 1):
        for j in range(jc - reach, jc + reach + 1):
            for k in range(kc - rz, kc + rz + 1):
                inside = lo0 <= i < hi0 and lo1 <= j < hi1 and lo2 <= k < hi2
                cells[slot] = (i * n1 + j) * n2 + k if inside else -1
                value = 0.0
                if inside:
                    rx, ry, rzz = ox + i * dx - x, oy + j * dx - y, (oz + k * dx - z) * sz
                    dist = np.sqrt(rx * rx + ry * ry + rzz * rzz)
                    if kernel:
                        value = phi_p[n] * volume * _cubic_spline(dist, h, sigma)
                    else:
                        dp = radius[n] - dist  # the sphere's liquid distance at the cell (m)
                        dg = dgrid[i, j, k]
                        if dp > dg:
                            gx = (phi[i + 1, j, k] - phi[i - 1, j, k]) * half
                            gy = (phi[i, j + 1, k] - phi[i, j - 1, k]) * half
                            gz = (phi[i, j, k + sz] - phi[i, j, k - sz]) * half
                            slope = max(np.sqrt(gx * gx + gy * gy + gz * gz), floor_slope)
                            value = min(phi[i, j, k] + slope * (dp - dg), 0.5 + slope * dp)
                            value = phi_p[n] * min(max(value, 0.0), 1.0)
                values[slot] = value
                slot += 1


@loop_driver
def _pairs_kernel(pos, radius, phi_p, phi, dgrid, floor_slope, cells, values, ox, oy, oz, dx, sz, reach, kernel,
                  h, sigma, volume, lo0, lo1, lo2, hi0, hi1, hi2, n1, n2):
    """(cell, P) pairs of every particle (each particle writes its own slots: no race)."""
    for n in prange(pos.shape[0]):
        _particle_pairs(pos, radius, phi_p, phi, dgrid, floor_slope, n, cells, values, ox, oy, oz, dx, sz, reach,
                        kernel, h, sigma, volume, lo0, lo1, lo2, hi0, hi1, hi2, n1, n2)


def escaped(grid: StaggeredGrid, particles: FreeSurfaceParticles, phi: np.ndarray):
    """Mask of the escaped particles (d_G(x_p) < -ESCAPE r_p) and the grid's signed distance (m) at the cells.

    ``phi`` with halos filled. The band reaches 3 cells: an escaped particle's cells lie within
    1.5 dx of its centre, itself on the gas side; cells beyond hold -far (treated as far gas).
    """
    band = signed_distance_band(grid, phi, reach=3)
    mask = band.at(grid, particles.positions) < -ESCAPE * particles.radius
    return mask, band.distance


def particle_estimate(grid: StaggeredGrid, particles: FreeSurfaceParticles, phi: np.ndarray,
                      method: str = "distance") -> tuple[np.ndarray, np.ndarray]:
    """The particles' liquid fraction P (M2) at the cells they reach: (sorted flat storage indices, P in [0, 1]).

    ``phi``: the grid's liquid density function, halos filled. Distance form: escaped particles
    only; kernel form: every particle, P = min(1, sum_p phi_p V_p W).
    """
    if method not in METHODS:
        raise ValueError(f"unknown correction method {method!r}; choose from {METHODS}")
    g = grid
    kernel = method == "kernel"
    positions, radius, phi_p = particles.positions, particles.radius, particles.phi_p
    dgrid = phi  # unused by the kernel form
    if not kernel:
        active, dgrid = escaped(g, particles, phi)
        positions, radius, phi_p = positions[active], radius[active], phi_p[active]
    reach = 2 if kernel else 1  # cubic spline support 2h = 2 dx; a sphere (r_p <= dx/2) acts on its 3^d cells
    width = (2 * reach + 1) ** g.dimension
    n = positions.shape[0]
    cells = np.empty(n * width, dtype=np.int64)
    values = np.empty(n * width, dtype=FLOAT)
    if n == 0:
        return cells, values
    o = storage_origin(g)
    lo, hi = g.bounds()
    shape = g.shape()
    h = g.dx
    sigma = (10.0 / (7.0 * np.pi * h * h)) if g.dimension == 2 else 1.0 / (np.pi * h ** 3)
    volume = g.cell_volume / particles.per_cell
    _pairs_kernel(np.ascontiguousarray(positions, dtype=FLOAT), np.ascontiguousarray(radius, dtype=FLOAT),
                  np.ascontiguousarray(phi_p, dtype=FLOAT), phi, dgrid, SLOPE_FLOOR / g.dx,
                  cells, values, o[0], o[1], o[2], float(g.dx), g.sz, reach, kernel, h, sigma, volume,
                  *lo, *hi, shape[1], shape[2])
    use = cells >= 0
    cells, values = cells[use], values[use]
    if kernel:  # M2's sum over the particles
        unique, inverse = np.unique(cells, return_inverse=True)
        return unique, np.minimum(np.bincount(inverse, weights=values), 1.0)
    # several particles reach a cell: the largest estimate (the union of what they say is liquid)
    order = np.lexsort((values, cells))
    cells, values = cells[order], values[order]
    last = np.append(cells[1:] != cells[:-1], True)
    return cells[last], values[last]


def correct_liquid_fraction(grid: StaggeredGrid, particles: FreeSurfaceParticles, phi: np.ndarray,
                            grad: np.ndarray | None = None, method: str = "distance") -> float:
    """Apply M2, phi = max(phi, P), in place (and Yabe's update of grad, 1/m); returns the volume added (m^d)."""
    if not phi.flags.c_contiguous or (grad is not None and not grad.flags.c_contiguous):
        raise ValueError("phi and grad must be C-contiguous")
    cells, estimate = particle_estimate(grid, particles, phi, method)
    flat = phi.reshape(-1)  # a view: the update lands in phi
    delta = np.maximum(estimate - flat[cells], 0.0)
    changed = delta > 0.0
    cells, delta = cells[changed], delta[changed]
    flat[cells] += delta
    if grad is not None and cells.size:
        _gradient_source(grid, grad, cells, delta)
    return float(np.sum(delta)) * grid.cell_volume


def _gradient_source(grid: StaggeredGrid, grad: np.ndarray, cells: np.ndarray, delta: np.ndarray) -> None:
    """grad += central gradient (1/m) of the change delta at cells, written on interior cells only."""
    shape = grid.shape()
    ijk = np.stack(np.unravel_index(cells, shape), axis=1)
    lo, hi = (np.array(b) for b in grid.bounds())
    strides = np.array([shape[1] * shape[2], shape[2], 1])
    half = delta * (0.5 / grid.dx)
    for a in range(grid.dimension):
        target = grad[a].reshape(-1)
        for sign in (-1, 1):
            nb = ijk.copy()
            nb[:, a] += sign
            ok = np.all((nb >= lo) & (nb < hi), axis=1)
            # cell c lies at +1 of c - e_a (adds +delta / 2dx there) and at -1 of c + e_a (adds -delta / 2dx)
            np.add.at(target, cells[ok] + sign * strides[a], -sign * half[ok])
