"""Free-surface particles (docs/method.md section 3, step 9, M6): one-sided, on the liquid side of phi = 0.5.

Structure of arrays: ``positions`` (N, 3) m (in 2D ``z`` is the cell-centre plane),
``radius`` (N,) m, ``phi_p`` (N,) the density function each carries (1: liquid; the particles
are one-sided, docs/method.md section 3).

* **Seeding**: every cell that meets the band ``r_min <= d <= band dx`` (``d`` the signed
  distance to phi = 0.5, liquid positive, from :mod:`.levelset`) gets ``per_cell`` particles
  (default 4 in 2D, 8 in 3D) at random positions drawn from the object's seeded
  ``numpy.random.Generator``; a sample is kept only if it lies in the band, so no particle
  is born on the gas side or closer to the surface than ``r_min``. Radius
  ``r = clamp(d, r_min, r_max)`` with ``r_min = 0.1 dx``, ``r_max = 0.5 dx``.
* **Advection** (M6): ``dx_p/dt = u(x_p)`` by classical fourth-order Runge-Kutta, the
  velocity interpolated bilinearly (2D) / trilinearly (3D) from the staggered faces. A frozen
  field (docs/method.md step 9: the updated velocity) or three fields (start, middle, end of the
  step) for a time-dependent one.
* **Redistribution** (Enright et al. 2002, one-sided), every ``K`` steps: delete particles
  that left the band (``d > band dx``), crossed into the gas by more than their radius
  (``d < -r``; ``d < -(r + gas_margin dx)`` with the opt-in ``gas_margin``) or left the
  domain; reset the radius of those still in the liquid; delete the
  deepest ones in cells holding more than ``max_per_cell``; refill the cells holding fewer
  than ``per_cell``, with new particles only within ``refill_depth`` (default r_max = 0.5 dx)
  of the surface, so each is born with its sphere touching it (radius = depth); the deeper
  band keeps the particles the flow brought there and gets no new ones. The work runs over
  the band's cell list and the particles: cost proportional to the interface area.

  Why the shallow refill (a deviation from docs/method.md section 3's "add where band cells hold
  too few"): where CIP smears liquid into the gas (the bulge the single vortex brings back from its
  filament), a refill down to the band's 3 dx covers the smear with particles seeded on the grid's
  own error, and the volume-neutral correction then finds it supported. Refilling only the layer
  under the surface leaves it unsupported below that. Measured by refill depth
  (``verification/interface.py``): docs/notes/zalesak-and-particles.md.

Box cells (sides h_a per axis): every length above "in dx" (the radii, the band, ``gas_margin``,
``refill_depth``) is in units of the smallest side h_min. They are physical distances to the
surface measured with the level set in metres (:mod:`.levelset`), and h_min is the finest
resolution of that surface: a particle of radius 0.5 h_min fits in a cell along every axis,
and the band 3 h_min deep is as deep as on cubes of side h_min. A cell meets the band if its
centre is within half its own diagonal, sqrt(sum h_a^2) / 2. ``per_cell`` and ``max_per_cell``
stay counts per cell. Positions, cells and the RK4 velocities take each axis' own spacing.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..backend import FLOAT, loop_driver, loop_index, particle_kernel, prange
from ..grid.interpolation import inverse_spacing, storage_origin, trilinear
from ..grid.staggered import FACES, StaggeredGrid
from .levelset import InterfaceBand, enclosed_volume, signed_distance_band

#: Target particles per band cell by dimension (docs/method.md section 3).
DEFAULT_PER_CELL = {2: 4, 3: 8}
#: Radius bounds as fractions of dx, of the smallest side on box cells (docs/method.md section 3).
RADIUS_MIN, RADIUS_MAX = 0.1, 0.5


# ----------------------------------------------------------------------------- kernels
@particle_kernel
def _velocity_at(u, v, w, x, y, z, o, inv, sz):
    """Velocity (m/s) at (x, y, z) m, each component trilinear from its own faces.

    o: (3, 3) storage origins of the x-, y- and z-faces; inv: 1 / h_a (1/m) per axis.
    """
    ux = trilinear(u, x, y, z, o[0, 0], o[0, 1], o[0, 2], inv[0], inv[1], inv[2], sz)
    uy = trilinear(v, x, y, z, o[1, 0], o[1, 1], o[1, 2], inv[0], inv[1], inv[2], sz)
    uz = 0.0
    if sz != 0:  # 2D: w = 0 and the particle stays on its plane
        uz = trilinear(w, x, y, z, o[2, 0], o[2, 1], o[2, 2], inv[0], inv[1], inv[2], sz)
    return ux, uy, uz


@particle_kernel
def _rk4_particle(pos, n, u0, v0, w0, um, vm, wm, u1, v1, w1, dt, o, inv, sz):
    """One classical RK4 step dt (s) of particle n: velocity at the start, middle (twice) and end (M6)."""
    x, y, z = pos[n, 0], pos[n, 1], pos[n, 2]
    h = 0.5 * dt
    k1x, k1y, k1z = _velocity_at(u0, v0, w0, x, y, z, o, inv, sz)
    k2x, k2y, k2z = _velocity_at(um, vm, wm, x + h * k1x, y + h * k1y, z + h * k1z, o, inv, sz)
    k3x, k3y, k3z = _velocity_at(um, vm, wm, x + h * k2x, y + h * k2y, z + h * k2z, o, inv, sz)
    k4x, k4y, k4z = _velocity_at(u1, v1, w1, x + dt * k3x, y + dt * k3y, z + dt * k3z, o, inv, sz)
    sixth = dt / 6.0
    pos[n, 0] = x + sixth * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    pos[n, 1] = y + sixth * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
    pos[n, 2] = z + sixth * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)


@loop_driver
def _rk4_kernel(pos, u0, v0, w0, um, vm, wm, u1, v1, w1, dt, o, inv, sz):
    """RK4 step of every particle (rows of pos, m) in place."""
    for n in prange(pos.shape[0]):
        _rk4_particle(pos, loop_index(n), u0, v0, w0, um, vm, wm, u1, v1, w1, dt, o, inv, sz)


@loop_driver
def _velocity_kernel(pos, u, v, w, out, o, inv, sz):
    """Interpolated velocity (m/s) at every particle into out (N, 3)."""
    for n in prange(pos.shape[0]):
        out[n, 0], out[n, 1], out[n, 2] = _velocity_at(u, v, w, pos[n, 0], pos[n, 1], pos[n, 2], o, inv, sz)


# ----------------------------------------------------------------------------- helpers
def _face_origins(grid: StaggeredGrid) -> np.ndarray:
    """(3, 3) coordinates (m) of storage index (0, 0, 0) on the x-, y- and z-faces."""
    return np.ascontiguousarray(np.stack([storage_origin(grid, f) for f in FACES]))


def _check_faces(grid: StaggeredGrid, velocity) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three face arrays, checked against the grid's shapes (float64, C order)."""
    out = []
    for c, f in enumerate(FACES):
        a = velocity[c]
        if a.shape != grid.shape(f) or a.dtype != FLOAT:
            raise ValueError(f"velocity component {c} must be float64 of shape {grid.shape(f)}, got {a.shape}")
        out.append(np.ascontiguousarray(a))
    return tuple(out)


def velocity_at_points(grid: StaggeredGrid, velocity, points: np.ndarray) -> np.ndarray:
    """Velocity (m/s), shape (N, 3), at points (N, 3) m, bi/trilinear from the face arrays (halos filled)."""
    u, v, w = _check_faces(grid, velocity)
    pts = np.ascontiguousarray(points, dtype=FLOAT)
    out = np.zeros((pts.shape[0], 3), dtype=FLOAT)
    if pts.shape[0]:
        _velocity_kernel(pts, u, v, w, out, _face_origins(grid), inverse_spacing(grid), grid.sz)
    return out


def cells_of(grid: StaggeredGrid, points: np.ndarray) -> np.ndarray:
    """Flat storage index (into a centre array) of the cell holding each point (N, 3) m; -1 outside the interior."""
    idx = np.floor((points - np.array(grid.origin)) / np.array(grid.spacing)).astype(np.int64)
    if grid.dimension == 2:
        idx[:, 2] = 0
    inside = np.all((idx >= 0) & (idx < np.array(grid.cells)), axis=1)
    idx += np.array(grid.halo)
    flat = np.full(points.shape[0], -1, dtype=np.int64)
    if inside.any():
        flat[inside] = np.ravel_multi_index(tuple(idx[inside].T), grid.shape())
    return flat


@dataclass
class RedistributionReport:
    """What one redistribution did: particles deleted by rule, added, and the count after it."""

    deleted_deep: int = 0     # left the band into the liquid (d > band dx)
    deleted_gas: int = 0      # in the gas by more than their radius (d < -r), or out of the domain
    deleted_excess: int = 0   # beyond max_per_cell in a cell
    added: int = 0
    count: int = 0


# ----------------------------------------------------------------------------- the particle set
@dataclass
class FreeSurfaceParticles:
    """One-sided free-surface particles (liquid side): positions (N, 3) m, radius (N,) m, phi_p (N,) = 1."""

    grid: StaggeredGrid
    positions: np.ndarray
    radius: np.ndarray
    phi_p: np.ndarray
    band: int = 3
    per_cell: int = 4
    max_per_cell: int = 8
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    #: (dx) a particle is deleted as "in the gas" once d < -(r + gas_margin dx); 0 is docs/method.md's
    #: rule (section 3) and keeps every particle within its radius of the liquid after a
    #: redistribution. Opt-in > 0 keeps escaped particles longer (see verification/interface.py).
    gas_margin: float = 0.0
    #: (m^d) volume inside phi = 0.5 at seeding (levelset.enclosed_volume): the target of the
    #: volume-neutral correction (correction.py, conserve="enclosed").
    enclosed_volume: float = 0.0
    #: (dx) a redistribution adds particles only this close to the surface (seeding fills the whole band)
    refill_depth: float = RADIUS_MAX

    # --- construction ---------------------------------------------------------------------------
    @classmethod
    def seed(cls, grid: StaggeredGrid, phi: np.ndarray, band: int = 3, per_cell: int | None = None,
             max_per_cell: int | None = None, seed: int | np.random.Generator = 0,
             gas_margin: float = 0.0, refill_depth: float = RADIUS_MAX) -> "FreeSurfaceParticles":
        """Seed per_cell particles (default 4 in 2D, 8 in 3D) in every cell of the liquid-side band of phi = 0.5.

        ``phi``: liquid density function at cell centres with halos filled. ``refill_depth`` (dx):
        how close to the surface later redistributions add particles (at least r_min, at most the band).
        """
        if not RADIUS_MIN < float(refill_depth) <= float(band):
            raise ValueError(f"refill_depth must lie in ({RADIUS_MIN}, band = {band}] cells, got {refill_depth}")
        per_cell = DEFAULT_PER_CELL[grid.dimension] if per_cell is None else int(per_cell)
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        empty = np.zeros((0, 3), dtype=FLOAT)
        particles = cls(grid=grid, positions=empty, radius=np.zeros(0), phi_p=np.zeros(0), band=int(band),
                        per_cell=per_cell, max_per_cell=2 * per_cell if max_per_cell is None else int(max_per_cell),
                        rng=rng, gas_margin=float(gas_margin), refill_depth=float(refill_depth))
        particles.refill(particles.distance_band(phi))
        particles.enclosed_volume = enclosed_volume(grid, signed_distance_band(grid, phi, reach=3).distance)
        return particles

    # --- sizes and geometry ------------------------------------------------------------------------
    @property
    def count(self) -> int:
        """Number of particles."""
        return int(self.positions.shape[0])

    @property
    def radius_min(self) -> float:
        """Smallest particle radius (m): 0.1 dx (box cells: 0.1 h_min)."""
        return RADIUS_MIN * self.grid.min_spacing

    @property
    def radius_max(self) -> float:
        """Largest particle radius (m): 0.5 dx (box cells: 0.5 h_min)."""
        return RADIUS_MAX * self.grid.min_spacing

    def distance_band(self, phi: np.ndarray) -> InterfaceBand:
        """Signed distance (m, liquid positive) to phi = 0.5, computed far enough to cover the band."""
        # +3 cells: a band cell's interpolation stencil and the seeding test reach past band dx
        return signed_distance_band(self.grid, phi, reach=self.band + 3)

    def band_cells(self, band: InterfaceBand, depth: float | None = None) -> np.ndarray:
        """Sorted flat storage indices of the interior cells that meet r_min <= d <= depth dx (default: the band)."""
        g = self.grid
        depth = float(self.band) if depth is None else float(depth)
        # a cell meets the band if its centre is within half its diagonal of it
        if g.isotropic:
            half_diagonal = 0.5 * np.sqrt(g.dimension) * g.dx
        else:
            half_diagonal = 0.5 * float(np.sqrt(np.sum(np.square(g.spacing[:g.dimension]))))
        d = band.distance[g.interior()]
        mask = (d > self.radius_min - half_diagonal) & (d < depth * g.min_spacing + half_diagonal)
        idx = np.argwhere(mask) + np.array(g.halo)
        return np.sort(np.ravel_multi_index(tuple(idx.T), g.shape())) if idx.size else np.zeros(0, np.int64)

    def counts_in(self, cells: np.ndarray) -> np.ndarray:
        """Number of particles in each of the cells (flat storage indices, sorted)."""
        flat = cells_of(self.grid, self.positions)
        found, n = np.unique(flat[flat >= 0], return_counts=True)
        out = np.zeros(cells.shape[0], dtype=np.int64)
        if cells.size and found.size:
            at = np.searchsorted(cells, found)
            ok = (at < cells.size) & (cells[np.minimum(at, cells.size - 1)] == found)
            out[at[ok]] = n[ok]
        return out

    # --- the phases -------------------------------------------------------------------------------
    def advect(self, velocity, dt: float, velocity_mid=None, velocity_end=None) -> None:
        """Move every particle by one RK4 step dt (s) in the face velocity (m/s) (M6).

        ``velocity``: (u, v, w) face arrays with halos filled, at the start of the step; with
        ``velocity_mid`` and ``velocity_end`` also given the field is taken as time-dependent
        (RK4 stages at t, t + dt/2, t + dt), otherwise frozen.
        """
        if self.count == 0 or dt == 0.0:
            return
        g = self.grid
        v0 = _check_faces(g, velocity)
        vm = v0 if velocity_mid is None else _check_faces(g, velocity_mid)
        v1 = v0 if velocity_end is None else _check_faces(g, velocity_end)
        self.positions = np.ascontiguousarray(self.positions, dtype=FLOAT)
        _rk4_kernel(self.positions, *v0, *vm, *v1, float(dt), _face_origins(g), inverse_spacing(g), g.sz)

    def redistribute(self, phi: np.ndarray) -> RedistributionReport:
        """Delete particles out of the band, in the gas beyond their radius or in over-full cells; refill the band.

        ``phi``: liquid density function at cell centres with halos filled (after the correction M2).
        """
        g = self.grid
        band = self.distance_band(phi)
        report = RedistributionReport()
        d = band.at(g, self.positions)
        flat = cells_of(g, self.positions)
        deep = d > self.band * g.min_spacing
        gas = (d < -self.radius - self.gas_margin * g.min_spacing) | (flat < 0)
        report.deleted_deep, report.deleted_gas = int(np.sum(deep & ~gas)), int(np.sum(gas))
        keep = ~(deep | gas)
        # radii follow the surface of the particles still in the liquid; an escaped one keeps its
        # radius, so it goes on marking where the grid lost liquid (M2)
        inside = keep & (d >= 0.0)
        self.radius[inside] = np.clip(d[inside], self.radius_min, self.radius_max)
        # over-full cells (particles bunch up where the flow compresses the band): keep the ones
        # nearest the surface, where the correction needs them
        order = np.lexsort((d, flat))  # by cell, then from the surface inwards
        rank = np.zeros(flat.size, dtype=np.int64)
        fs = flat[order]
        rank[order] = np.arange(fs.size) - np.searchsorted(fs, fs, side="left")
        excess = keep & (rank >= self.max_per_cell)
        report.deleted_excess = int(np.sum(excess))
        keep &= ~excess
        self._take(keep)
        report.added = self.refill(band, depth=self.refill_depth)
        report.count = self.count
        return report

    def refill(self, band: InterfaceBand, tries: int = 6, depth: float | None = None) -> int:
        """Add particles to the band cells holding fewer than per_cell; returns how many were added.

        ``depth`` (dx): new particles only within this distance of the surface (default: the band).
        """
        g = self.grid
        depth = float(self.band) if depth is None else min(float(depth), float(self.band))
        cells = self.band_cells(band, depth)
        deficit = np.maximum(self.per_cell - self.counts_in(cells), 0)
        origin, halo = np.array(g.origin), np.array(g.halo)
        new_pos, new_r = [], []
        lo_band, hi_band = self.radius_min, depth * g.min_spacing
        for _ in range(tries):
            need = deficit > 0
            if not need.any():
                break
            cell_ids = np.repeat(np.nonzero(need)[0], deficit[need])
            ijk = np.stack(np.unravel_index(cells[cell_ids], g.shape()), axis=1) - halo
            offset = self.rng.random((cell_ids.size, 3))
            if g.dimension == 2:
                offset[:, 2] = 0.5  # the cell-centre plane
            pos = origin + (ijk + offset) * np.array(g.spacing)
            d = band.at(g, pos)
            ok = (d >= lo_band) & (d <= hi_band)
            ids = cell_ids[ok]
            rank = np.arange(ids.size) - np.searchsorted(ids, ids, side="left")  # cell_ids is sorted
            take = rank < deficit[ids]
            chosen = np.nonzero(ok)[0][take]
            np.subtract.at(deficit, ids[take], 1)
            new_pos.append(pos[chosen])
            new_r.append(np.clip(d[chosen], self.radius_min, self.radius_max))
        added = int(sum(p.shape[0] for p in new_pos))
        if added:
            self.positions = np.ascontiguousarray(np.concatenate([self.positions] + new_pos), dtype=FLOAT)
            self.radius = np.concatenate([self.radius] + new_r)
            self.phi_p = np.concatenate([self.phi_p, np.ones(added)])
        return added

    def _take(self, keep: np.ndarray) -> None:
        """Keep the particles where ``keep`` is true (structure of arrays stays aligned)."""
        self.positions = np.ascontiguousarray(self.positions[keep])
        self.radius = self.radius[keep]
        self.phi_p = self.phi_p[keep]
