"""Correction of the liquid density function by the free-surface particles (docs/method.md step 2, M2).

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

    The alternatives measured (every particle with a 1-cell ramp, other ESCAPE values):
    docs/notes/zalesak-and-particles.md.

``"kernel"``: M2 as docs/method.md writes it
    ``P = sum_p phi_p V_p W(|x_g - x_p|, h)``, ``W`` the cubic spline (support ``2h``),
    ``h = dx`` and ``V_p = dx^d / per_cell`` (a band filled at the target density sums to 1),
    every particle. Kept for comparison: the smoothed sum reaches past the surface into the gas,
    so every step lifts gas cells and the liquid grows without bound (Zalesak's disk, one
    revolution).

Volume-neutral variants (``conserve``; a documented deviation from docs/method.md's M2)
    The one-sided M2 only adds liquid: where CIP/THINC put liquid in the gas nothing takes it
    away, and the liquid grows (on the single vortex with CIP, and more with THINC).
    Both variants take volume back out of the cells the particles do not *support*: with
    ``d_P^all`` the envelope ``max_p (r_p - |x - x_p|)`` of every particle's sphere (not only the
    escaped ones, stamped on the cells within ``SUPPORT_REACH`` cells of each particle), a band
    cell's weight is ``w = clip((min(d_G, r_max) - d_P^all) / dx - SUPPORT_GAP, 0, SUPPORT_SATURATE)``
    (the grid puts its surface further out than any particle says; deeper cells are compared at
    the depth r_max that the envelope can reach at most) and it gives ``min(phi, lambda w)``, with
    ``lambda`` set by bisection so that the total is the volume to remove. Cells M2 raised in the
    same call and cells the distance band did not reach are left alone.

    * ``"added"``: remove what M2 added in this call, so M2 is exactly volume-neutral (with the
      conservative THINC, sum(phi) is then conserved to rounding); what the unsupported cells
      cannot hold comes off the interface cells in proportion to phi (1 - phi)
      (:func:`remove_on_interface`): needed where the particles support nearly every surface cell,
      as on a dam-break column early on;
    * ``"enclosed"`` (the verification driver's default): after M2, bring the volume inside
      phi = 0.5 (``levelset.enclosed_volume``, sum of clamp(1/2 + d_G/dx, 0, 1) dx^d) back down
      to the value at seeding (``FreeSurfaceParticles.enclosed_volume``) whenever it exceeds it.
      The volume the incompressible flow keeps is the one bounded by the surface, not sum(phi):
      CIP's smeared tails (phi < 1/2) hold volume that no surface encloses, so holding sum(phi)
      removes real liquid. A closed domain is assumed; with inflow or outflow the target must
      follow the boundary fluxes.

    Measured studies (every variant on Zalesak's disk and the single vortex, with CIP and THINC,
    and what was tried and dropped): docs/notes/zalesak-and-particles.md.

Box cells (sides h_a per axis): distances stay in metres and every length "in dx" that compares
with the particles' radii (SLOPE_FLOOR, SUPPORT_GAP, SUPPORT_SATURATE) is in units of the smallest
side h_min, as the radii are (:mod:`.particles`); SUPPORT_BAND, which picks the grid cells the
surface passes through, is in units of the largest side h_max (such a cell's centre lies up to
h_max from the surface along the coarse axis). Windows (``reach``) count cells per axis, so they
cover at least as many metres as on cubes of side h_min. The kernel form's W takes the offset in
cells of each axis (h = 1 cell along every axis) and divides by prod h_a, so that a band filled at
the target density still sums to 1. Gradients take each axis' own spacing.

After the change, the CIP gradient gets Yabe's non-advection update
``grad += grad(phi' - phi)`` (central differences, interior cells), scattered from the changed
cells only. The caller refills the halos of phi and grad.

Cost: the distance band around the surface (:mod:`.levelset`), a fixed window of cells per
particle, and a sort of the (cell, value) pairs; ``conserve="enclosed"`` adds a second band
(after M2), a 5 x 5 (x 5) support stamp per particle and a bisection over the band cells.
"""
from __future__ import annotations

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, loop_index, prange, serial_kernel
from ..fluid.volume_correction import interface_shift
from ..grid.interpolation import storage_origin
from ..grid.staggered import StaggeredGrid
from .levelset import enclosed_volume, signed_distance_band
from .particles import FreeSurfaceParticles

METHODS = ("distance", "kernel")
#: Volume-neutral variants of M2 (``conserve``): none, remove what M2 added, hold the enclosed volume.
CONSERVE = (None, "added", "enclosed")
#: (cell volumes) an enclosed-volume excess below this is rounding, not removed.
ENCLOSED_TOLERANCE = 1e-9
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
def _particle_pairs(pos, radius, phi_p, phi, dgrid, floor_slope, n, cells, values, ox, oy, oz, hx, hy, hz, sz,
                    reach, kernel, scaled, h, sigma, volume, lo0, lo1, lo2, hi0, hi1, hi2, n1, n2):
    """(cell, P) pairs of particle n for the (2 reach + 1)^d cells around it; cell = -1 outside the interior.

    P: phi_p V_p W (kernel form), or (distance form) the cell's profile moved out to the sphere
    where the sphere reaches past the grid surface (d_P > d_G), 0 elsewhere (no change).
    ``hx, hy, hz``: cell sizes (m). ``scaled`` (box cells): W takes the offset in cells of each
    axis, |(r_a / h_a)|, with h = 1 and sigma already divided by prod h_a.
    """
    ix, iy, iz = 1.0 / hx, 1.0 / hy, 1.0 / hz
    halfx, halfy, halfz = 0.5 * ix, 0.5 * iy, 0.5 * iz
    x, y, z = pos[n, 0], pos[n, 1], pos[n, 2]
    # nearest cell centre: every centre within reach cells of the particle is in the window
    ic = int(np.floor((x - ox) * ix + 0.5))
    jc = int(np.floor((y - oy) * iy + 0.5))
    kc = int(np.floor((z - oz) * iz + 0.5)) if sz else lo2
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
                    rx, ry, rzz = ox + i * hx - x, oy + j * hy - y, (oz + k * hz - z) * sz
                    dist = np.sqrt(rx * rx + ry * ry + rzz * rzz)
                    if kernel:
                        if scaled:
                            sx, sy, szz = rx * ix, ry * iy, rzz * iz
                            dist = np.sqrt(sx * sx + sy * sy + szz * szz)
                        value = phi_p[n] * volume * _cubic_spline(dist, h, sigma)
                    else:
                        dp = radius[n] - dist  # the sphere's liquid distance at the cell (m)
                        dg = dgrid[i, j, k]
                        if dp > dg:
                            gx = (phi[i + 1, j, k] - phi[i - 1, j, k]) * halfx
                            gy = (phi[i, j + 1, k] - phi[i, j - 1, k]) * halfy
                            gz = (phi[i, j, k + sz] - phi[i, j, k - sz]) * halfz
                            slope = max(np.sqrt(gx * gx + gy * gy + gz * gz), floor_slope)
                            value = min(phi[i, j, k] + slope * (dp - dg), 0.5 + slope * dp)
                            value = phi_p[n] * min(max(value, 0.0), 1.0)
                values[slot] = value
                slot += 1


@loop_driver
def _pairs_kernel(pos, radius, phi_p, phi, dgrid, floor_slope, cells, values, ox, oy, oz, hx, hy, hz, sz, reach,
                  kernel, scaled, h, sigma, volume, lo0, lo1, lo2, hi0, hi1, hi2, n1, n2):
    """(cell, P) pairs of every particle (each particle writes its own slots: no race)."""
    for n in prange(pos.shape[0]):
        _particle_pairs(pos, radius, phi_p, phi, dgrid, floor_slope, loop_index(n), cells, values, ox, oy, oz, hx,
                        hy, hz, sz, reach, kernel, scaled, h, sigma, volume, lo0, lo1, lo2, hi0, hi1, hi2, n1, n2)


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
    cells, values, _ = _estimate(grid, particles, phi, method)
    return cells, values


def _estimate(grid, particles, phi, method):
    """particle_estimate's (cells, P) and the grid's signed distance at the cells (None for the kernel form)."""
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
        return cells, values, (None if kernel else dgrid)
    o = storage_origin(g)
    lo, hi = g.bounds()
    shape = g.shape()
    scaled = not g.isotropic
    if scaled:  # the spline in cells of each axis (h = 1 cell), normalised by the cell's sides
        hs = g.spacing
        h = 1.0
        sigma = (10.0 / (7.0 * np.pi)) / (hs[0] * hs[1]) if g.dimension == 2 else 1.0 / (np.pi * hs[0] * hs[1] * hs[2])
    else:
        h = g.dx
        sigma = (10.0 / (7.0 * np.pi * h * h)) if g.dimension == 2 else 1.0 / (np.pi * h ** 3)
    volume = g.cell_volume / particles.per_cell
    sp = g.spacing
    _pairs_kernel(np.ascontiguousarray(positions, dtype=FLOAT), np.ascontiguousarray(radius, dtype=FLOAT),
                  np.ascontiguousarray(phi_p, dtype=FLOAT), phi, dgrid, SLOPE_FLOOR / g.min_spacing,
                  cells, values, o[0], o[1], o[2], sp[0], sp[1], sp[2], g.sz, reach, kernel, scaled, h, sigma, volume,
                  *lo, *hi, shape[1], shape[2])
    use = cells >= 0
    cells, values = cells[use], values[use]
    if kernel:  # M2's sum over the particles
        unique, inverse = np.unique(cells, return_inverse=True)
        return unique, np.minimum(np.bincount(inverse, weights=values), 1.0), None
    # several particles reach a cell: the largest estimate (the union of what they say is liquid)
    order = np.lexsort((values, cells))
    cells, values = cells[order], values[order]
    last = np.append(cells[1:] != cells[:-1], True)
    return cells[last], values[last], dgrid


def correct_liquid_fraction(grid: StaggeredGrid, particles: FreeSurfaceParticles, phi: np.ndarray,
                            grad: np.ndarray | None = None, method: str = "distance",
                            conserve: str | None = None) -> float:
    """Apply M2, phi = max(phi, P), in place (and Yabe's update of grad, 1/m); returns the net volume change (m^d).

    ``conserve`` (see the module docstring, "Volume-neutral variants"): None, M2 alone (only adds);
    ``"added"``, the volume M2 added this call is taken out again from the cells no particle
    supports; ``"enclosed"``, after M2 the volume inside phi = 0.5 (:func:`.levelset.enclosed_volume`)
    is brought back down to ``particles.enclosed_volume`` (set at seeding) from those cells,
    whenever it exceeds it.
    """
    if conserve not in CONSERVE:
        raise ValueError(f"unknown conserve option {conserve!r}; choose from {CONSERVE}")
    if not phi.flags.c_contiguous or (grad is not None and not grad.flags.c_contiguous):
        raise ValueError("phi and grad must be C-contiguous")
    cells, estimate, dgrid = _estimate(grid, particles, phi, method)
    flat = phi.reshape(-1)  # a view: the update lands in phi
    delta = np.maximum(estimate - flat[cells], 0.0)
    changed = delta > 0.0
    cells, delta = cells[changed], delta[changed]
    flat[cells] += delta
    if grad is not None and cells.size:
        _gradient_source(grid, grad, cells, delta)
    change = float(np.sum(delta)) * grid.cell_volume
    if conserve == "added" and change > 0.0:
        if dgrid is None:
            dgrid = signed_distance_band(grid, phi, reach=3).distance
        change -= remove_unsupported(grid, particles, phi, dgrid, change, grad, exclude=cells)
        if change > ENCLOSED_TOLERANCE * grid.cell_volume:
            # where the particles support nearly every surface cell (a dam-break column early on)
            # the unsupported cells cannot hold it all: the rest comes off the interface cells
            change -= remove_on_interface(grid, phi, change, grad, exclude=cells)
    elif conserve == "enclosed":
        dgrid = signed_distance_band(grid, phi, reach=3).distance
        excess = enclosed_volume(grid, dgrid) - particles.enclosed_volume
        if excess > ENCLOSED_TOLERANCE * grid.cell_volume:
            change -= remove_unsupported(grid, particles, phi, dgrid, excess, grad, exclude=cells)
    return change


def remove_on_interface(grid: StaggeredGrid, phi: np.ndarray, amount: float, grad: np.ndarray | None = None,
                        exclude: np.ndarray | None = None) -> float:
    """Lower phi by ``amount`` (m^d) on the interior cells in proportion to phi (1 - phi); returns the volume removed.

    The weight of a global mass correction (``fluid.volume_correction.interface_shift``): pure cells
    keep their value and phi stays in [0, 1] (a shift of at most the weight itself). ``exclude``: flat storage
    indices left alone (the cells M2 raised in the same call).
    """
    g = grid
    flat = phi.reshape(-1)
    interior = np.zeros(g.shape(), dtype=bool)
    interior[g.interior()] = True
    if exclude is not None and exclude.size:
        interior.reshape(-1)[exclude] = False
    cells = np.flatnonzero(interior & (phi > 0.0) & (phi < 1.0))
    if cells.size == 0:
        return 0.0
    take = -interface_shift(flat[cells], -amount / g.cell_volume)
    flat[cells] -= take
    if grad is not None:
        _gradient_source(g, grad, cells, -take)
    return float(np.sum(take)) * g.cell_volume


def _gradient_source(grid: StaggeredGrid, grad: np.ndarray, cells: np.ndarray, delta: np.ndarray) -> None:
    """grad += central gradient (1/m) of the change delta at cells, written on interior cells only."""
    shape = grid.shape()
    ijk = np.stack(np.unravel_index(cells, shape), axis=1)
    lo, hi = (np.array(b) for b in grid.bounds())
    strides = np.array([shape[1] * shape[2], shape[2], 1])
    for a in range(grid.dimension):
        half = delta * (0.5 / grid.spacing[a])
        target = grad[a].reshape(-1)
        for sign in (-1, 1):
            nb = ijk.copy()
            nb[:, a] += sign
            ok = np.all((nb >= lo) & (nb < hi), axis=1)
            # cell c lies at +1 of c - e_a (adds +delta / 2dx there) and at -1 of c + e_a (adds -delta / 2dx)
            np.add.at(target, cells[ok] + sign * strides[a], -sign * half[ok])


# ----------------------------------------------------------------------------- volume-neutral variant
#: Support reach (cells) of a particle when the particles' envelope d_P is stamped on the cells.
SUPPORT_REACH = 2
#: A cell is unsupported once the grid's distance exceeds the particles' envelope by this much (dx).
SUPPORT_GAP = 0.5
#: Cells within this distance (dx) of the grid's surface may give volume.
SUPPORT_BAND = 1.5
#: Weights saturate at this excess (dx) beyond SUPPORT_GAP.
SUPPORT_SATURATE = 1.0


@serial_kernel
def _stamp_support(pos, radius, support, ox, oy, oz, hx, hy, hz, sz, reach, lo0, lo1, lo2, hi0, hi1, hi2):
    """support[cell] = max(support[cell], r_p - |x_cell - x_p|) for the cells within reach (cells per axis) of each particle."""
    ix, iy, iz = 1.0 / hx, 1.0 / hy, 1.0 / hz
    rz = reach * sz
    for n in range(pos.shape[0]):
        x, y, z = pos[n, 0], pos[n, 1], pos[n, 2]
        ic = int(np.floor((x - ox) * ix + 0.5))
        jc = int(np.floor((y - oy) * iy + 0.5))
        kc = int(np.floor((z - oz) * iz + 0.5)) if sz else lo2
        for i in range(max(ic - reach, lo0), min(ic + reach + 1, hi0)):
            rx = ox + i * hx - x
            for j in range(max(jc - reach, lo1), min(jc + reach + 1, hi1)):
                ry = oy + j * hy - y
                for k in range(max(kc - rz, lo2), min(kc + rz + 1, hi2)):
                    rzz = (oz + k * hz - z) * sz
                    value = radius[n] - np.sqrt(rx * rx + ry * ry + rzz * rzz)
                    if value > support[i, j, k]:
                        support[i, j, k] = value


def particle_support(grid: StaggeredGrid, particles: FreeSurfaceParticles, reach: int = SUPPORT_REACH):
    """Envelope max_p (r_p - |x - x_p|) (m) of every particle's sphere at the cells within reach; -inf elsewhere."""
    support = np.full(grid.shape(), -np.inf, dtype=FLOAT)
    if particles.count:
        o = storage_origin(grid)
        lo, hi = grid.bounds()
        _stamp_support(np.ascontiguousarray(particles.positions, dtype=FLOAT),
                       np.ascontiguousarray(particles.radius, dtype=FLOAT), support, o[0], o[1], o[2],
                       *grid.spacing, grid.sz, int(reach), *lo, *hi)
    return support


def remove_unsupported(grid: StaggeredGrid, particles: FreeSurfaceParticles, phi: np.ndarray, dgrid: np.ndarray,
                       amount: float, grad: np.ndarray | None = None, exclude: np.ndarray | None = None) -> float:
    """Lower phi by up to ``amount`` (m^d) in the cells the particles do not support; returns the volume removed.

    Weight of a cell: ``clip((d_G - d_P) / dx - SUPPORT_GAP, 0, SUPPORT_SATURATE)``, d_G the grid's
    signed distance, d_P the envelope of every particle's sphere; each cell gives
    ``min(phi, lambda w)``, lambda set by bisection so that the total is ``amount``.
    """
    g = grid
    support = particle_support(g, particles)
    flat = phi.reshape(-1)
    interior = np.zeros(g.shape(), dtype=bool)
    interior[g.interior()] = True
    # the envelope never exceeds r_max: deeper cells are compared at that depth
    gap = (np.minimum(dgrid, particles.radius_max) - support) / g.min_spacing - SUPPORT_GAP
    # the surface's own cells only (|d_G| < SUPPORT_BAND dx; h_max on box cells, where a cell the
    # surface passes through along the coarse axis has its centre up to h_max from it): deeper
    # liquid with no particle in reach is not evidence of a surface error, and beyond the band d_G
    # is not known
    cand = interior & (phi > 0.0) & (gap > 0.0) & (np.abs(dgrid) < SUPPORT_BAND * g.max_spacing)
    if exclude is not None and exclude.size:
        cand.reshape(-1)[exclude] = False
    cells = np.flatnonzero(cand)
    if cells.size == 0:
        return 0.0
    w = np.minimum(gap.reshape(-1)[cells], SUPPORT_SATURATE)
    cap = flat[cells]
    target = amount / g.cell_volume
    if np.sum(cap) <= target:
        take = cap
    else:
        lo, hi = 0.0, float(np.max(cap / w))
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if np.sum(np.minimum(cap, mid * w)) > target:
                hi = mid
            else:
                lo = mid
        take = np.minimum(cap, lo * w)
    flat[cells] -= take
    if grad is not None:
        _gradient_source(g, grad, cells, -take)
    return float(np.sum(take)) * g.cell_volume
