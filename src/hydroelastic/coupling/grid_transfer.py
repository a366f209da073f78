"""Grid <-> SPH particle transfers of the coupling (docs/method.md steps 2, 4 and 6).

* **Solid density function** (step 2, M2 for the solid): the SPH particles b of every body
  give each grid point x_g

      phi_3(x_g) = min( 1, sum_b V_b W(|x_g - x_b|, h) )

  with W the cubic spline of the solid (:mod:`hydroelastic.solid.kernels`, support 2h) and
  V_b = m_b / rho_b. The sum is a Shepard partition of unity: 1 inside the body (within the
  lattice's few-per-mille ripple, clipped), falling to 0 over about 2h across its surface.
  The same sum weighted by m_b gives the solid's mass per unit volume, so bodies of
  different densities share one phase: rho_3 = sum m_b W / sum V_b W.
* **No-slip solid velocity** (step 4, M4): at every face of component c,

      u_c <- phi_3 u_s,c + (1 - phi_3) u*_c,   u_s,c = sum_b V_b W u_b,c / sum_b V_b W

  (phi_3 evaluated at the face itself, u_s the kernel-weighted mean particle velocity).
* **Pressure to the particles** (step 6): bilinear (2D) / trilinear (3D) interpolation of
  the cell-centre pressure (``pressure_at_points``, the default), or, for an elastic body with
  ``Numerics.fsi_pressure = "fluid"`` (cylinder-entry sets it), the *fluid's* pressure
  extrapolated to the particles (``fluid_pressure_at_points``): a linear least-squares fit over
  the cells within 2 h dx (h = ``FLUID_FIT["h"]``) weighted by ``W(r, h dx) (1 - phi_3 / cut)^+``,
  so that only cells holding less solid than ``cut`` count; a particle whose cells weigh less
  than ``min_weight`` (the middle of a thick wall) takes the fit over twice that reach, and one
  that no such cell reaches keeps the interpolated value. Why: inside a body's footprint the
  projection makes the grid's copy of the body divergence-free. For a ring in bending that is a
  pressure dipole across the wall (measured: +-430 Pa inside cylinder-entry's PVC ring ringing in
  air, +-20 Pa in the air around it), and M12 of it is an internal force on top of the SPH
  stress: an anti-stiffness of 13 % of the n = 2 restoring force, so that the ring rang 5.6 % low
  in air. The fit cures that in air, but on a thin ring in water it carries only about half the
  added mass, so it is not the default. A rigid body's motion takes only the resultant, which the
  interpolated grid pressure gives exactly (Gauss; verification buoyancy): rigid and prescribed
  bodies keep it.
  Measured studies (the rings in air and water, the fit's h and cut): docs/notes/ring-coupling.md.

Box cells (sides h_a): both kernels on the grid keep their width in cells along every axis. The
scatter's W becomes an ellipsoid stretched by h_a / h_min along each axis and divided by the
product of the stretches (:func:`kernel_stretch`), so phi_3 still integrates to the body's volume
and falls over as many cells across the surface along every axis as on cubes of the smallest
side; the pressure fit takes offsets in cells of each axis (2 h cells along every axis). Sampling
is trilinear with each axis' own spacing.

Particles are scattered serially (each one touches the (4h/dx + 1)^d grid points of its
support): the cost is proportional to the number of solid particles, a few per mille of
a fluid step for the paper's 1,900-particle ring.
"""
from __future__ import annotations

import math

import numpy as np

from ..backend import FLOAT, cell_kernel, loop_driver, prange, serial_kernel
from ..grid.interpolation import inverse_spacing, storage_origin, trilinear
from ..grid.staggered import CENTRE, FACES, StaggeredGrid
from ..operators.staggered_ops import velocity_faces_to_location
from ..solid.kernels import SUPPORT, _w


@serial_kernel
def _scatter_kernel(pos, vol, mass, vel, component, h, dim, origin, inv_h, squeeze, stretch_volume, frac, mass_out,
                    vel_out):
    """Add sum V W, sum m W and sum V W u_component at every storage point of frac's grid (in place).

    ``inv_h``: 1 / h_a (1/m) of the grid per axis; W is the solid's spline of the scaled offset
    s_a = r_a squeeze_a divided by ``stretch_volume`` = prod_a (1 / squeeze_a) (see
    :func:`kernel_stretch`; on cubic cells squeeze = 1 and stretch_volume = 1, the isotropic W).
    """
    n0, n1, n2 = frac.shape
    reach = SUPPORT * h
    rx, ry, rz = reach / squeeze[0], reach / squeeze[1], reach / squeeze[2]
    for b in range(pos.shape[0]):
        x, y = pos[b, 0], pos[b, 1]
        z = pos[b, 2]
        i0 = max(int(math.ceil((x - rx - origin[0]) * inv_h[0])), 0)
        i1 = min(int(math.floor((x + rx - origin[0]) * inv_h[0])), n0 - 1)
        j0 = max(int(math.ceil((y - ry - origin[1]) * inv_h[1])), 0)
        j1 = min(int(math.floor((y + ry - origin[1]) * inv_h[1])), n1 - 1)
        if dim == 3:
            k0 = max(int(math.ceil((z - rz - origin[2]) * inv_h[2])), 0)
            k1 = min(int(math.floor((z + rz - origin[2]) * inv_h[2])), n2 - 1)
        else:
            k0, k1 = 0, 0
        for i in range(i0, i1 + 1):
            dxg = (origin[0] + i / inv_h[0] - x) * squeeze[0]
            for j in range(j0, j1 + 1):
                dyg = (origin[1] + j / inv_h[1] - y) * squeeze[1]
                for k in range(k0, k1 + 1):
                    r2 = dxg * dxg + dyg * dyg
                    if dim == 3:
                        dzg = (origin[2] + k / inv_h[2] - z) * squeeze[2]
                        r2 += dzg * dzg
                    w = _w(math.sqrt(r2), h, dim) / stretch_volume
                    if w > 0.0:
                        frac[i, j, k] += vol[b] * w
                        mass_out[i, j, k] += mass[b] * w
                        if component >= 0:
                            vel_out[i, j, k] += vol[b] * w * vel[b, component]


@loop_driver
def _blend_kernel(u, frac, vel_sum, free_sum, increment, lo0, lo1, lo2, hi0, hi1, hi2):
    """M4 in place: u = phi_3 (u_s + m du) + (1 - phi_3) u.

    phi_3 = min(frac, 1), u_s = vel_sum / frac, m = free_sum / frac (m/s).
    """
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                f = frac[i, j, k]
                if f > 0.0:
                    phi = min(f, 1.0)
                    target = vel_sum[i, j, k] / f + free_sum[i, j, k] / f * increment[i, j, k]
                    u[i, j, k] = phi * target + (1.0 - phi) * u[i, j, k]


@loop_driver
def _blend_slip_kernel(u, c, frac, targets, fluid, grad, lo0, lo1, lo2, hi0, hi1, hi2):
    """M4 with free slip outside the body's phi_3 = 1/2 surface, in place on component ``c``.

    Where phi_3 >= 1/2 (the body) as :func:`_blend_kernel`; outside it only the normal
    component takes the body's: u_c += phi_3 n_c n . (u_s - u), n = grad frac / |grad frac|.
    ``targets`` and ``fluid`` hold the body's (already divided by frac) and the fluid's velocity
    vectors at these faces, ``grad`` the gradient of frac (1/m) there.
    """
    for i in prange(lo0, hi0):
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                f = frac[i, j, k]
                if f > 0.0:
                    phi = min(f, 1.0)
                    gx, gy, gz = grad[0][i, j, k], grad[1][i, j, k], grad[2][i, j, k]
                    norm = math.sqrt(gx * gx + gy * gy + gz * gz)
                    if phi >= 0.5 or norm == 0.0:
                        u[i, j, k] = phi * targets[c][i, j, k] + (1.0 - phi) * u[i, j, k]
                    else:
                        nx, ny, nz = gx / norm, gy / norm, gz / norm
                        dn = (nx * (targets[0][i, j, k] - fluid[0][i, j, k])
                              + ny * (targets[1][i, j, k] - fluid[1][i, j, k])
                              + nz * (targets[2][i, j, k] - fluid[2][i, j, k]))
                        nc = nx if c == 0 else (ny if c == 1 else nz)
                        u[i, j, k] += phi * nc * dn


@loop_driver
def _points_kernel(a, pos, out, o, inv, sz):
    for n in prange(pos.shape[0]):
        out[n] = trilinear(a, pos[n, 0], pos[n, 1], pos[n, 2], o[0], o[1], o[2], inv[0], inv[1], inv[2], sz)


def _as3(grid: StaggeredGrid, points: np.ndarray) -> np.ndarray:
    """(N, 3) float64 copy of (N, d) points (m); 2D points get the z of the cell-centre plane."""
    p = np.asarray(points, dtype=FLOAT)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"points must be (N, 2) or (N, 3), got shape {p.shape}")
    if p.shape[1] == 3:
        return np.ascontiguousarray(p)
    out = np.empty((p.shape[0], 3), dtype=FLOAT)
    out[:, :2] = p
    out[:, 2] = grid.origin[2] + 0.5 * grid.spacing[2]
    return out


def _vectors3(values: np.ndarray) -> np.ndarray:
    v = np.asarray(values, dtype=FLOAT)
    if v.shape[1] == 3:
        return np.ascontiguousarray(v)
    return np.ascontiguousarray(np.column_stack([v, np.zeros(v.shape[0])]))


def kernel_stretch(grid: StaggeredGrid) -> tuple[np.ndarray, float]:
    """The scatter's kernel on the grid's cells: (squeeze_a = h_min / h_a per axis, prod_a h_a / h_min).

    On cubic cells W(|r|, h) is the solid's own spline, its support 2h spanning 2h / dx cells
    along every axis. On box cells the same W in the scaled offset s_a = r_a h_min / h_a,
    divided by prod_a (h_a / h_min) so that it still integrates to 1: an ellipsoid whose
    support spans 2h / h_min cells along every axis, the cubic count on the finest axis. So
    phi_3 falls from 1 to 0 across the body's surface over the same number of cells along
    every axis (as sharp in cells as on cubes), the Shepard sum is still a partition of unity
    (the kernel only widens along the coarse axes) and sum phi_3 V_cell is still the body's
    volume; the isotropic W instead would fall over half as many cells along an axis of twice
    the spacing. On cubic cells squeeze = 1 and the divisor 1, which leave every value as the
    isotropic W gives it, bit for bit.
    """
    if grid.isotropic:
        return np.ones(3, dtype=FLOAT), 1.0
    hmin = grid.min_spacing
    d = grid.dimension
    squeeze = np.array([hmin / h for h in grid.spacing], dtype=FLOAT)
    if d == 2:
        squeeze[2] = 1.0
    return squeeze, float(np.prod([h / hmin for h in grid.spacing[:d]]))


def kernel_sums(grid: StaggeredGrid, location: str, positions, volumes, masses, h: float,
                velocities=None, component: int = -1):
    """sum V W (1), sum m W (kg/m^3) and sum V W u_component (m/s) at every storage point of ``location``.

    Positions (N, d) m, volumes (N,) m^d, masses (N,) kg, h the smoothing length (m). On box
    cells W is stretched along the coarse axes (:func:`kernel_stretch`).
    """
    frac = grid.zeros(location)
    mass_sum = grid.zeros(location)
    vel_sum = grid.zeros(location) if component >= 0 else np.zeros((1, 1, 1), dtype=FLOAT)
    if len(volumes) == 0:
        return frac, mass_sum, vel_sum
    pos = _as3(grid, positions)
    vel = _vectors3(velocities) if velocities is not None else np.zeros((1, 3), dtype=FLOAT)
    origin = storage_origin(grid, location)
    squeeze, stretch_volume = kernel_stretch(grid)
    _scatter_kernel(pos, np.asarray(volumes, dtype=FLOAT), np.asarray(masses, dtype=FLOAT), vel, int(component),
                    float(h), grid.dimension, origin, inverse_spacing(grid), squeeze, stretch_volume, frac, mass_sum,
                    vel_sum)
    return frac, mass_sum, vel_sum


def solid_fraction(grid: StaggeredGrid, bodies, phi_solid: np.ndarray, solid_density: np.ndarray) -> None:
    """Fill phi_3 (M2, clipped to 1) and the solid's own density rho_3 (kg/m^3) at the cell centres of all bodies.

    ``bodies`` yield (positions (N, d) m, volumes (N,) m^d, masses (N,) kg, h m). Where no body
    reaches, rho_3 is left as it was (it multiplies phi_3 = 0 there).
    """
    frac_total = np.zeros_like(phi_solid)
    mass_total = np.zeros_like(phi_solid)
    for positions, volumes, masses, h in bodies:
        frac, mass_sum, _ = kernel_sums(grid, CENTRE, positions, volumes, masses, h)
        frac_total += frac
        mass_total += mass_sum
    covered = frac_total > 0.0
    solid_density[covered] = mass_total[covered] / frac_total[covered]
    np.minimum(frac_total, 1.0, out=phi_solid)


def impose_solid_velocity(grid: StaggeredGrid, velocity, bodies, increment=None, slip: bool = False) -> None:
    """M4 at every face: u = phi_3 (u_s + m du) + (1 - phi_3) u, each body's particles in turn (m/s, in place).

    ``bodies`` yield (positions (N, d) m, velocities (N, d) m/s, volumes (N,) m^d, h m, free (N, d)
    or None). ``increment`` du (per face component, m/s) is what the step has added to the fluid's
    velocity so far (gravity, the old pressure gradient); the particles' ``free`` components
    (1: free to move, 0: held or prescribed; None: all held) take it too, so that a free body
    enters the pressure solve with the same predictor as the fluid and the solve carries its
    added mass implicitly.

    ``slip``: outside the bodies' phi_3 = 1/2 surface only the normal velocity is imposed
    (:func:`_blend_slip_kernel`); the fluid keeps its tangential velocity there.
    """
    if slip:
        _impose_with_slip(grid, velocity, bodies, increment)
        return
    for positions, velocities, volumes, h, free in bodies:
        for c in range(grid.dimension):
            loc = FACES[c]
            frac, _, vel_sum = kernel_sums(grid, loc, positions, volumes, volumes, h, velocities, c)
            if increment is not None and free is not None and np.any(free[:, c]):
                _, _, free_sum = kernel_sums(grid, loc, positions, volumes, volumes, h,
                                             np.asarray(free, dtype=FLOAT), c)
                du = increment[c]
            else:
                free_sum = np.zeros_like(frac)
                du = free_sum
            shape = grid.shape(loc)
            _blend_kernel(velocity[c], frac, vel_sum, free_sum, du, 0, 0, 0, shape[0], shape[1], shape[2])


def _impose_with_slip(grid: StaggeredGrid, velocity, bodies, increment) -> None:
    """M4 with free slip outside phi_3 = 1/2 (see :func:`impose_solid_velocity`), each body in turn (m/s, in place)."""
    d = grid.dimension
    zero = None
    for positions, velocities, volumes, h, free in bodies:
        # the fluid's full velocity vector at every face location, before this body changes any of it
        fluid = {}
        for c in range(d):
            loc = FACES[c]
            shape = grid.shape(loc)
            out = [np.zeros(shape, dtype=FLOAT) for _ in range(3)]
            velocity_faces_to_location(velocity[0], velocity[1], velocity[2], loc, (1, 1, grid.sz),
                                       (shape[0] - 1, shape[1] - 1, shape[2] - grid.sz), grid.sz, out)
            out[c][...] = velocity[c]
            fluid[c] = out
        for c in range(d):
            loc = FACES[c]
            shape = grid.shape(loc)
            frac = None
            targets = []
            for comp in range(3):
                if comp >= d:
                    if zero is None or zero.shape != shape:
                        zero = np.zeros(shape, dtype=FLOAT)
                    targets.append(zero)
                    continue
                frac_c, _, vel_sum = kernel_sums(grid, loc, positions, volumes, volumes, h, velocities, comp)
                frac = frac_c if frac is None else frac
                covered = frac > 0.0
                target = np.zeros(shape, dtype=FLOAT)
                target[covered] = vel_sum[covered] / frac[covered]
                # a free body's predictor (the step's increment) lives on its own component's faces:
                # the cross terms n_c n_d of the normal projection take the particles' velocity alone
                if comp == c and increment is not None and free is not None and np.any(free[:, c]):
                    _, _, free_sum = kernel_sums(grid, loc, positions, volumes, volumes, h,
                                                 np.asarray(free, dtype=FLOAT), c)
                    target[covered] += free_sum[covered] / frac[covered] * increment[c][covered]
                targets.append(target)
            grad = [np.zeros(shape, dtype=FLOAT) for _ in range(3)]
            for a in range(d):
                grad[a][...] = np.gradient(frac, grid.spacing[a], axis=a)
            _blend_slip_kernel(velocity[c], c, frac, tuple(targets), tuple(fluid[c]), tuple(grad),
                               0, 0, 0, shape[0], shape[1], shape[2])


def sample_at_points(grid: StaggeredGrid, array: np.ndarray, points, location: str = CENTRE) -> np.ndarray:
    """Bilinear (2D) / trilinear (3D) values of a storage array at ``location`` at points (N, d) m (halos filled)."""
    pos = _as3(grid, points)
    out = np.empty(pos.shape[0], dtype=FLOAT)
    if pos.shape[0]:
        _points_kernel(np.ascontiguousarray(array), pos, out, storage_origin(grid, location), inverse_spacing(grid),
                      grid.sz)
    return out


def pressure_at_points(grid: StaggeredGrid, pressure: np.ndarray, points) -> np.ndarray:
    """Cell-centre pressure (Pa) interpolated to points (N, d) m (docs/method.md step 6)."""
    return sample_at_points(grid, pressure, points, CENTRE)


#: The fluid-pressure fit (see the module docstring): weights W(r, h dx) (cubic spline, support
#: 2 h dx; on box cells 2 h cells along each axis) times (1 - phi_3 / cut)^+; a point whose weights
#: sum to less than min_weight takes the fit over 4 h dx; a ridge on the gradient terms (a fraction
#: of the weight sum, gradients in units of cells) only keeps a degenerate stencil solvable.
FLUID_FIT = {"h": 2.0, "cut": 0.5, "ridge": 1e-6, "min_weight": 0.5}


@cell_kernel
def _fluid_fit(p, phi3, x, y, z, o, spacing, sz, h_fac, cut, ridge, min_weight):
    """Weighted linear least-squares value at (x, y, z) m of p over the cells within 2 h_fac cells of phi_3 < cut.

    ``spacing``: the cell sizes h_a (m) per axis. Offsets and the fit's gradients are in cells of
    each axis, b_a = r_a / h_a, and W takes |b|: on box cells an ellipsoid 2 h_fac cells wide
    along every axis (so the fit reaches the same cells as on cubes; W is scaled to 1 at the
    point, so no normalisation enters). NaN where no such cell is within reach.
    """
    ihx, ihy, ihz = 1.0 / spacing[0], 1.0 / spacing[1], 1.0 / spacing[2]
    n0, n1, n2 = p.shape
    reach = int(np.ceil(2.0 * h_fac))
    ic = int(np.floor((x - o[0]) * ihx + 0.5))
    jc = int(np.floor((y - o[1]) * ihy + 0.5))
    kc = int(np.floor((z - o[2]) * ihz + 0.5)) if sz else 0
    rz = reach * sz
    a = np.zeros((4, 4))
    b = np.zeros(4)
    basis = np.zeros(4)
    total = 0.0
    peak = _w(0.0, h_fac, 1)  # the solid's cubic spline in units of cells, scaled to 1 at the point
    for i in range(max(ic - reach, 0), min(ic + reach + 1, n0)):
        for j in range(max(jc - reach, 0), min(jc + reach + 1, n1)):
            for k in range(max(kc - rz, 0), min(kc + rz + 1, n2)):
                fluid = 1.0 - phi3[i, j, k] / cut
                if fluid <= 0.0:
                    continue
                bx = (o[0] + i * spacing[0] - x) * ihx
                by = (o[1] + j * spacing[1] - y) * ihy
                bz = (o[2] + k * spacing[2] - z) * ihz * sz
                w = _w(np.sqrt(bx * bx + by * by + bz * bz), h_fac, 1) / peak
                if w <= 0.0:
                    continue
                w *= fluid
                basis[0], basis[1], basis[2], basis[3] = 1.0, bx, by, bz
                for r in range(4):
                    b[r] += w * basis[r] * p[i, j, k]
                    for c in range(4):
                        a[r, c] += w * basis[r] * basis[c]
                total += w
    if total <= min_weight:
        return np.nan
    for r in range(1, 4):
        a[r, r] += ridge * total
    # Gaussian elimination: a is symmetric positive definite with the ridge
    for c in range(4):
        for r in range(c + 1, 4):
            f = a[r, c] / a[c, c]
            for m in range(c, 4):
                a[r, m] -= f * a[c, m]
            b[r] -= f * b[c]
    v = np.zeros(4)
    for r in range(3, -1, -1):
        acc = b[r]
        for m in range(r + 1, 4):
            acc -= a[r, m] * v[m]
        v[r] = acc / a[r, r]
    return v[0]


@loop_driver
def _fluid_points_kernel(p, phi3, pos, out, o, spacing, sz, h_fac, cut, ridge, min_weight):
    for n in prange(pos.shape[0]):
        value = _fluid_fit(p, phi3, pos[n, 0], pos[n, 1], pos[n, 2], o, spacing, sz, h_fac, cut, ridge, min_weight)
        if np.isnan(value):  # deep in a thick wall: the fluid on both sides, twice as far
            value = _fluid_fit(p, phi3, pos[n, 0], pos[n, 1], pos[n, 2], o, spacing, sz, 2.0 * h_fac, cut, ridge,
                               min_weight)
        if not np.isnan(value):
            out[n] = value


def fluid_pressure_at_points(grid: StaggeredGrid, pressure: np.ndarray, phi_solid: np.ndarray, points) -> np.ndarray:
    """The fluid's pressure (Pa) extrapolated to points (N, d) m: a weighted linear fit over cells of little solid.

    ``pressure`` and ``phi_solid``: cell-centre storage arrays, halos filled. A point no such cell
    reaches keeps the interpolated pressure (``pressure_at_points``). See the module docstring.
    """
    out = pressure_at_points(grid, pressure, points)
    if out.shape[0]:
        _fluid_points_kernel(np.ascontiguousarray(pressure), np.ascontiguousarray(phi_solid), _as3(grid, points), out,
                             storage_origin(grid, CENTRE), np.array(grid.spacing, dtype=FLOAT), grid.sz,
                             FLUID_FIT["h"],
                             FLUID_FIT["cut"], FLUID_FIT["ridge"], FLUID_FIT["min_weight"])
    return out
