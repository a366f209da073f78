"""Free-surface particles (docs/method.md section 3, M6), the correction of phi (M2), and the conservative THINC/WLIC
advection of phi (fluid/thinc.py): properties and verification."""
import numpy as np
import pytest
from conftest import quick_result

from hydroelastic.fluid.cip import central_gradient, cip_advect
from hydroelastic.fluid.thinc import thinc_advect
from hydroelastic.grid.boundary import BoundaryConditions, Periodic, fill_scalar_halos
from hydroelastic.grid.staggered import FACES, StaggeredGrid
from hydroelastic.interface import (FreeSurfaceParticles, correct_liquid_fraction, signed_distance_band,
                                    velocity_at_points)
from hydroelastic.interface.levelset import enclosed_volume
from hydroelastic.interface.particles import cells_of
from hydroelastic.verification import PROBLEMS
from hydroelastic.verification.interface import ZALESAK, face_velocity

BCS = BoundaryConditions.closed()
RADIUS = 0.15


def _grid(n: int, dimension: int = 2) -> StaggeredGrid:
    cells = (n, n, n if dimension == 3 else 1)
    return StaggeredGrid(cells, 1.0 / n, dimension=dimension)


def _ball_phi(grid: StaggeredGrid, radius: float = RADIUS, centre=(0.5, 0.55, 0.5)) -> np.ndarray:
    """phi = clamp(1/2 + d/dx, 0, 1) of the exact distance to a disk / ball, halos filled."""
    x, y, z = grid.mesh()
    r2 = (x - centre[0]) ** 2 + (y - centre[1]) ** 2
    if grid.dimension == 3:
        r2 = r2 + (z - centre[2]) ** 2
    phi = grid.zeros()
    phi[grid.interior()] = np.clip(0.5 + (radius - np.sqrt(r2)) / grid.dx, 0.0, 1.0)
    fill_scalar_halos(grid, BCS, phi)
    return phi


def _full_band_cells(fp: FreeSurfaceParticles, phi: np.ndarray, depth: float | None = None) -> np.ndarray:
    """Band cells every point of which lies in r_min <= d <= depth dx (default the band; centre distance with a
    half diagonal to spare)."""
    g = fp.grid
    band = fp.distance_band(phi)
    cells = fp.band_cells(band)
    d = band.distance.reshape(-1)[cells]
    spare = 0.5 * np.sqrt(g.dimension) * g.dx + 0.05 * g.dx  # 0.05 dx: error of the distance estimate
    depth = fp.band if depth is None else depth
    return cells[(d >= fp.radius_min + spare) & (d <= depth * g.dx - spare)]


@pytest.mark.parametrize("dimension, n", [(2, 64), (3, 20)])
def test_seeding_in_the_band_with_the_target_count(dimension, n):
    grid = _grid(n, dimension)
    phi = _ball_phi(grid, radius=0.3 if dimension == 3 else RADIUS)
    fp = FreeSurfaceParticles.seed(grid, phi, seed=3)
    assert fp.per_cell == (4 if dimension == 2 else 8)
    d = fp.distance_band(phi).at(grid, fp.positions)
    # born on the liquid side, at least r_min from the surface, inside the band
    assert d.min() >= fp.radius_min - 1e-12 and d.max() <= fp.band * grid.dx + 1e-12
    assert np.all((fp.radius >= 0.1 * grid.dx - 1e-15) & (fp.radius <= 0.5 * grid.dx + 1e-15))
    np.testing.assert_allclose(fp.radius, np.clip(d, 0.1 * grid.dx, 0.5 * grid.dx))
    band_cells = fp.band_cells(fp.distance_band(phi))
    counts = fp.counts_in(band_cells)
    assert counts.sum() == fp.count  # nobody outside the band cells
    assert counts.max() <= fp.per_cell
    full = _full_band_cells(fp, phi)
    assert full.size > 0 and np.all(fp.counts_in(full) == fp.per_cell)
    if dimension == 2:
        assert np.all(fp.positions[:, 2] == 0.5 * grid.dx)  # the cell-centre plane
    else:
        assert np.ptp(fp.positions[:, 2]) > 0.3


def test_seeding_is_reproducible_from_the_seed():
    grid = _grid(48)
    phi = _ball_phi(grid)
    a, b = FreeSurfaceParticles.seed(grid, phi, seed=7), FreeSurfaceParticles.seed(grid, phi, seed=7)
    c = FreeSurfaceParticles.seed(grid, phi, seed=8)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.count != c.count or not np.array_equal(a.positions, c.positions)


@pytest.mark.parametrize("dimension, n, refill_depth", [(2, 64, 3.0), (3, 20, 3.0), (2, 64, 0.5), (3, 20, 0.5)])
def test_redistribution_deletes_gas_side_and_refills(dimension, n, refill_depth):
    """After the surface moves in by 1.3 dx (particles stay), redistribution must delete those beyond their radius
    in the gas, keep no particle deeper in the gas than its radius, and refill the new band down to refill_depth
    (docs/method.md's whole band at 3; the default 0.5 dx: new particles only as close to the surface as r_max)."""
    grid = _grid(n, dimension)
    big = 0.3 if dimension == 3 else RADIUS
    fp = FreeSurfaceParticles.seed(grid, _ball_phi(grid, big), seed=1, refill_depth=refill_depth)
    shrunk = _ball_phi(grid, big - 1.3 * grid.dx)
    d_before = fp.distance_band(shrunk).at(grid, fp.positions)
    in_gas = int(np.sum(d_before < -fp.radius))
    assert in_gas > 0  # the set-up puts particles in the gas
    report = fp.redistribute(shrunk)
    assert report.deleted_gas == in_gas
    d = fp.distance_band(shrunk).at(grid, fp.positions)
    assert np.all(d >= -fp.radius)  # none on the gas side by more than its radius (docs/method.md section 3)
    assert np.all(d <= fp.band * grid.dx + 1e-12)
    new = slice(fp.count - report.added, fp.count)
    assert report.added > 0 and np.all(d[new] >= fp.radius_min - 1e-12)  # new ones never on the gas side
    assert np.all(d[new] <= refill_depth * grid.dx + 1e-12)  # nor deeper than the refill layer
    # born touching the surface when the layer is r_max deep: radius = depth
    if refill_depth <= 0.5:
        np.testing.assert_allclose(fp.radius[new], d[new], rtol=0, atol=1e-12)
    counts = fp.counts_in(fp.band_cells(fp.distance_band(shrunk)))
    assert counts.max() <= fp.max_per_cell
    assert np.all(fp.counts_in(_full_band_cells(fp, shrunk, refill_depth)) >= fp.per_cell)
    # below the refill layer the band keeps what it held: the seeding reached band dx under the old surface,
    # (band - 1.3) dx under the new one (0.15 dx: the two surfaces' distance estimates differ by up to 0.08 dx
    # here, measured); the whole-band refill goes deeper
    old_reach = (fp.band - 1.3 + 0.15) * grid.dx
    assert np.all(d <= old_reach) if refill_depth <= 0.5 else np.any(d > old_reach + 0.5 * grid.dx)


def test_redistribution_caps_crowded_cells():
    grid = _grid(48)
    phi = _ball_phi(grid)
    fp = FreeSurfaceParticles.seed(grid, phi, seed=2)
    # pile 30 copies of one particle's neighbourhood into its cell
    extra = fp.positions[:1] + 0.01 * grid.dx * np.random.default_rng(0).random((30, 3)) * np.array([1, 1, 0])
    fp.positions = np.concatenate([fp.positions, extra])
    fp.radius = np.concatenate([fp.radius, np.full(30, fp.radius[0])])
    fp.phi_p = np.concatenate([fp.phi_p, np.ones(30)])
    report = fp.redistribute(phi)
    assert report.deleted_excess >= 30 + 1 - fp.max_per_cell
    flat = cells_of(grid, fp.positions)
    assert np.bincount(flat).max() <= fp.max_per_cell


def test_zero_velocity_changes_nothing():
    """Zero velocity: CIP, the RK4 step and the correction leave positions and phi exactly as they were."""
    grid = _grid(64)
    phi = _ball_phi(grid)
    lo, hi = grid.bounds()
    grad = central_gradient(phi, grid.dx, lo, hi, grid.sz)
    fill_scalar_halos(grid, BCS, phi, grad)
    fp = FreeSurfaceParticles.seed(grid, phi, seed=4)
    pos0, phi0, grad0 = fp.positions.copy(), phi.copy(), grad.copy()
    zero = [grid.zeros(f) for f in FACES]
    centre = [grid.zeros() for _ in range(3)]
    for step in range(5):
        cip_advect(phi, grad, *centre, 0.01, grid.dx, lo, hi, grid.sz, clip_range=(0.0, 1.0), reverse=bool(step % 2))
        fill_scalar_halos(grid, BCS, phi, grad)
        fp.advect(zero, 0.01)
        assert correct_liquid_fraction(grid, fp, phi, grad) == 0.0
    np.testing.assert_array_equal(fp.positions, pos0)
    np.testing.assert_allclose(phi, phi0, rtol=0, atol=1e-14)  # CIP at rest: identity to rounding (test_cip)
    np.testing.assert_allclose(grad, grad0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("dimension", [2, 3])
def test_interpolation_of_a_linear_velocity_is_exact(dimension):
    n = 12
    grid = _grid(n, dimension)
    coeff = np.array([[0.3, 1.1, -0.7, 0.4], [-0.2, 0.5, 0.9, -1.3], [0.6, -0.8, 0.2, 0.7]])
    if dimension == 2:
        coeff[:, 3] = 0.0
    velocity = []
    for c, f in enumerate(FACES):
        x, y, z = grid.mesh(f, interior=False)
        a = coeff[c, 0] + coeff[c, 1] * x + coeff[c, 2] * y + coeff[c, 3] * z
        velocity.append(np.ascontiguousarray(a if (dimension == 3 or c < 2) else 0.0 * a))
    rng = np.random.default_rng(5)
    pts = rng.random((500, 3))  # includes points within half a cell of the walls (halo stencils)
    if dimension == 2:
        pts[:, 2] = 0.5 * grid.dx
    got = velocity_at_points(grid, velocity, pts)
    exact = coeff[:, :1].T + pts @ coeff[:, 1:].T
    if dimension == 2:
        exact[:, 2] = 0.0
    np.testing.assert_allclose(got, exact, rtol=0, atol=1e-13)


def test_rk4_solid_rotation_returns_with_fourth_order():
    """One revolution of solid-body rotation (Zalesak's field, linear: interpolation is exact) in N steps."""
    grid = _grid(50)
    velocity = face_velocity(grid, ZALESAK, 0.0)
    angle = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    start = np.stack([0.5 + 0.3 * np.cos(angle), 0.5 + 0.3 * np.sin(angle), np.full(40, 0.5 * grid.dx)], axis=1)
    errors = []
    steps_list = (12, 24, 48)
    for steps in steps_list:
        fp = FreeSurfaceParticles(grid=grid, positions=start.copy(), radius=np.full(40, 0.1 * grid.dx),
                                  phi_p=np.ones(40))
        for _ in range(steps):
            fp.advect(velocity, ZALESAK.period / steps)
        errors.append(np.max(np.linalg.norm(fp.positions - start, axis=1)))
    slopes = np.diff(np.log(errors)) / np.diff(np.log(1.0 / np.array(steps_list)))
    # RK4 on a rotation: error per revolution ~ (omega dt)^4 / 120 * 2 pi r; fitted 4.0 within 0.15
    assert np.all(np.abs(slopes - 4.0) < 0.15), slopes
    # and its size: RK4's phase error is (omega dt)^5 / 120 per step (the amplitude error is O(dt^6))
    leading = 0.3 * steps_list[-1] * (2 * np.pi / steps_list[-1]) ** 5 / 120
    assert abs(errors[-1] / leading - 1.0) < 0.05
    assert np.all(fp.positions[:, 2] == 0.5 * grid.dx)


def test_time_dependent_rk4_uses_three_fields():
    """Rotation at a rate omega(t) = 2 pi cos(pi t) (s^-1) over t in [0, 1/2]: turned by exactly 2 rad.

    With the fields at t, t + dt/2 and t + dt the error falls at 4th order; the field frozen at the
    start of each step makes it 1st order in time.
    """
    grid = _grid(40)
    unit = face_velocity(grid, ZALESAK, 0.0)
    omega_z = 2 * np.pi / ZALESAK.period
    rate = lambda t: [a * (2 * np.pi * np.cos(np.pi * t) / omega_z) for a in unit]  # noqa: E731
    start = np.array([[0.8, 0.5, 0.5 * grid.dx], [0.5, 0.25, 0.5 * grid.dx]])
    rel = start[:, :2] - 0.5
    c, s_ = np.cos(2.0), np.sin(2.0)
    exact = np.column_stack([0.5 + c * rel[:, 0] - s_ * rel[:, 1], 0.5 + s_ * rel[:, 0] + c * rel[:, 1]])
    errors = {True: [], False: []}
    steps_list = (10, 20, 40)
    for unsteady in (True, False):
        for steps in steps_list:
            dt = 0.5 / steps
            fp = FreeSurfaceParticles(grid=grid, positions=start.copy(), radius=np.full(2, 0.01), phi_p=np.ones(2))
            for m in range(steps):
                t = m * dt
                if unsteady:
                    fp.advect(rate(t), dt, rate(t + 0.5 * dt), rate(t + dt))
                else:
                    fp.advect(rate(t), dt)
            errors[unsteady].append(np.max(np.abs(fp.positions[:, :2] - exact)))
    h = np.log(1.0 / np.array(steps_list))
    order4 = np.polyfit(h, np.log(errors[True]), 1)[0]
    order1 = np.polyfit(h, np.log(errors[False]), 1)[0]
    assert abs(order4 - 4.0) < 0.3 and abs(order1 - 1.0) < 0.3, (order4, order1)


@pytest.mark.parametrize("dimension, n", [(2, 64), (3, 24)])
def test_correction_leaves_phi_unchanged_when_particles_agree(dimension, n):
    grid = _grid(n, dimension)
    phi = _ball_phi(grid, radius=0.3 if dimension == 3 else RADIUS)
    fp = FreeSurfaceParticles.seed(grid, phi, seed=6)
    before = phi.copy()
    assert correct_liquid_fraction(grid, fp, phi) == 0.0
    np.testing.assert_array_equal(phi, before)


@pytest.mark.parametrize("dimension, n", [(2, 64), (3, 24)])
def test_correction_restores_an_eroded_surface(dimension, n):
    """Particles from the true disk / ball, grid eroded by 0.8 dx: M2 only raises phi, moves the surface back out,
    and grad gets exactly the central gradient of the change."""
    grid = _grid(n, dimension)
    big = 0.3 if dimension == 3 else RADIUS
    fp = FreeSurfaceParticles.seed(grid, _ball_phi(grid, big), seed=6)
    phi = _ball_phi(grid, big - 0.8 * grid.dx)
    lo, hi = grid.bounds()
    grad = central_gradient(phi, grid.dx, lo, hi, grid.sz)
    phi0, grad0 = phi.copy(), grad.copy()

    def mean_surface_radius(p):
        pts = signed_distance_band(grid, p).points - np.array([0.5, 0.55, 0.5])
        return np.mean(np.linalg.norm(pts[:, :dimension], axis=1))

    r0 = mean_surface_radius(phi)
    for _ in range(3):  # a particle lifts its cells a little each step while it stays escaped
        added = correct_liquid_fraction(grid, fp, phi, grad)
        fill_scalar_halos(grid, BCS, phi)
        assert added > 0.0
    assert np.all(phi >= phi0) and phi.max() <= 1.0
    r1 = mean_surface_radius(phi)
    assert r0 < big - 0.7 * grid.dx and r1 - r0 > 0.3 * grid.dx and r1 < big + 0.05 * grid.dx
    # Yabe's update: grad changed by the central gradient of the phi change, on interior cells
    change = central_gradient(np.ascontiguousarray(phi - phi0), grid.dx, lo, hi, grid.sz)
    np.testing.assert_allclose(grad - grad0, change, rtol=0, atol=1e-9)


@pytest.mark.parametrize("conserve", ["added", "enclosed"])
def test_volume_neutral_correction_at_rest_changes_nothing(conserve):
    """Particles agree with the grid: neither variant moves phi (zero velocity leaves the run unchanged)."""
    grid = _grid(64)
    phi = _ball_phi(grid)
    fp = FreeSurfaceParticles.seed(grid, phi, seed=6)
    before = phi.copy()
    for _ in range(3):
        assert correct_liquid_fraction(grid, fp, phi, conserve=conserve) == 0.0
    np.testing.assert_array_equal(phi, before)


def test_enclosed_correction_takes_back_unsupported_liquid():
    """Grid grown by 0.6 dx beyond the particles' disk: "enclosed" lowers phi (only) until the volume inside
    phi = 1/2 is the seeded one again; the removal lands on the cells beyond the particles."""
    grid = _grid(64)
    fp = FreeSurfaceParticles.seed(grid, _ball_phi(grid), seed=6)
    phi = _ball_phi(grid, RADIUS + 0.6 * grid.dx)
    phi0 = phi.copy()
    lo, hi = grid.bounds()
    grad = central_gradient(phi, grid.dx, lo, hi, grid.sz)
    grad0 = grad.copy()
    change = correct_liquid_fraction(grid, fp, phi, grad, conserve="enclosed")
    assert change < 0.0 and np.all(phi <= phi0)
    np.testing.assert_allclose(np.sum(phi0 - phi) * grid.cell_volume, -change, rtol=1e-12)
    enclosed = enclosed_volume(grid, signed_distance_band(grid, phi, reach=3).distance)
    assert abs(enclosed - fp.enclosed_volume) < 0.02 * fp.enclosed_volume
    assert enclosed < enclosed_volume(grid, signed_distance_band(grid, phi0, reach=3).distance)
    x, y, _ = grid.mesh()
    r = np.sqrt((x - 0.5) ** 2 + (y - 0.55) ** 2)
    taken = (phi0 - phi)[grid.interior()]
    # nothing from inside the particles' disk beyond the envelope's resolution (particles sit >= 0.1 dx
    # inside it, with radii <= 0.5 dx), most of it from beyond the disk
    assert np.all(r[taken > 0.0] > RADIUS - 0.25 * grid.dx)
    assert np.sum(taken[r > RADIUS]) > 0.9 * np.sum(taken)
    np.testing.assert_allclose(grad - grad0, central_gradient(np.ascontiguousarray(phi - phi0), grid.dx, lo, hi,
                                                              grid.sz), rtol=0, atol=1e-9)


def test_gas_margin_keeps_escaped_particles_longer():
    """Opt-in gas_margin: particles up to r + margin dx in the gas survive a redistribution; 0 is METHOD's rule."""
    grid = _grid(64)
    fp = FreeSurfaceParticles.seed(grid, _ball_phi(grid), seed=1, gas_margin=1.5)
    shrunk = _ball_phi(grid, RADIUS - 1.3 * grid.dx)
    d = fp.distance_band(shrunk).at(grid, fp.positions)
    assert np.sum(d < -fp.radius) > 0
    beyond = int(np.sum(d < -fp.radius - 1.5 * grid.dx))
    report = fp.redistribute(shrunk)
    assert report.deleted_gas == beyond
    d = fp.distance_band(shrunk).at(grid, fp.positions)
    assert np.all(d >= -fp.radius - 1.5 * grid.dx)


@pytest.mark.parametrize("name", ["zalesak", "single-vortex"])
def test_quick_verification_holds_its_regression_floors(name):
    """The quick runs stay at least as good as measured when the particles landed.

    The issue's targets (area error <= 2 %, shape error >= 2x smaller with particles) are the
    metrics of `hydroelastic verify`: the single vortex meets them, Zalesak's ratio (1.5) not yet;
    the floors in verification/interface.py CRITERIA sit just outside the measured values.
    """
    result = quick_result(name)
    assert len(result.metrics) == 5  # CIP: area, ratio, shape with particles; THINC: area, shape
    floors = result.data["floors"]
    assert floors
    for tag, checks in floors.items():
        area, area_floor = checks["area_error_particles"]
        ratio, ratio_floor = checks["shape_error_ratio"]
        assert area <= area_floor, (tag, area, area_floor)
        assert ratio >= ratio_floor, (tag, ratio, ratio_floor)
        assert ratio > 1.2  # particles must improve the shape, whatever the floors say
    shape = next(m for k, m in result.metrics.items() if k.endswith("shape_error_particles"))
    assert shape.passed, (shape.value, shape.tolerance)
    # THINC/WLIC without particles: the area target (2 %) and the shape-error floors of
    # verification/interface.py CRITERIA_THINC (measured 3.86 % Zalesak 100, 15.8 % single vortex 64)
    for key in ("thinc_area_error", "thinc_shape_error"):
        metric = next(m for k, m in result.metrics.items() if k.endswith(key))
        assert metric.passed, (key, metric.value, metric.tolerance)


# ----------------------------------------------------------------------------- THINC/WLIC (fluid/thinc.py)

PERIODIC = BoundaryConditions(((Periodic(), Periodic()),) * 3)


def _rotating_faces(grid: StaggeredGrid, periodic: bool) -> list[np.ndarray]:
    """Discretely divergence-free face velocities (m/s): corner differences of a stream function in (x, y),
    plus a uniform w in 3D. Periodic: psi = sin(2 pi x) sin(2 pi y) / (2 pi) (cells, not the unit square, periodic);
    walls: the single-vortex stream function, zero normal velocity on the walls."""
    dx = grid.dx
    xc, yc, _ = grid.coordinates()
    xn = np.append(xc - 0.5 * dx, xc[-1] + 0.5 * dx)
    yn = np.append(yc - 0.5 * dx, yc[-1] + 0.5 * dx)
    X, Y = np.meshgrid(xn, yn, indexing="ij")
    psi = (np.sin(2 * np.pi * X) * np.sin(2 * np.pi * Y) / (2 * np.pi) if periodic
           else np.sin(np.pi * X) ** 2 * np.sin(np.pi * Y) ** 2 / np.pi)
    nz = grid.shape()[2]
    u = np.repeat(((psi[:, 1:] - psi[:, :-1]) / dx)[:, :, None], nz, axis=2)
    v = np.repeat((-(psi[1:, :] - psi[:-1, :]) / dx)[:, :, None], nz, axis=2)
    w = grid.zeros("z-face") + (0.7 if grid.dimension == 3 else 0.0)
    return [np.ascontiguousarray(a) for a in (u, v, w)]


def _sharp_ball(grid: StaggeredGrid, bcs, radius=0.2, centre=(0.4, 0.6, 0.5)) -> np.ndarray:
    """A 0/1 (step) ball: the hardest profile for boundedness."""
    x, y, z = grid.mesh()
    r2 = (x - centre[0]) ** 2 + (y - centre[1]) ** 2 + ((z - centre[2]) ** 2 if grid.dimension == 3 else 0.0)
    phi = grid.zeros()
    phi[grid.interior()] = (r2 <= radius ** 2).astype(float)
    fill_scalar_halos(grid, bcs, phi)
    return phi


@pytest.mark.parametrize("dimension, n, periodic", [(2, 48, True), (2, 48, False), (3, 16, True), (3, 16, False)])
def test_thinc_conserves_and_stays_bounded(dimension, n, periodic):
    """Closed or periodic box, divergence-free velocity, CFL 0.45 per axis: sum(phi) conserved to 1e-12 relative
    (flux form, Weymouth-Yue term sums to c dt div U = 0), and 0 <= phi <= 1 in every step."""
    grid = _grid(n, dimension)
    bcs = PERIODIC if periodic else BCS
    phi = _sharp_ball(grid, bcs)
    faces = _rotating_faces(grid, periodic)
    if not periodic and dimension == 3:
        faces[2][...] = 0.0  # a wall has no normal flow
    speed = max(float(np.max(np.abs(f))) for f in faces)
    dt = 0.45 * grid.dx / speed
    lo, hi = grid.bounds()
    total = float(np.sum(phi[grid.interior()]))
    for step in range(40):
        thinc_advect(phi, *faces, dt, grid.dx, lo, hi, grid.sz, reverse=bool(step % 2))
        fill_scalar_halos(grid, bcs, phi)
        inner = phi[grid.interior()]
        assert inner.min() >= 0.0 and inner.max() <= 1.0
    assert abs(float(np.sum(phi[grid.interior()])) / total - 1.0) < 1e-12
    assert np.any((inner > 0.01) & (inner < 0.99))  # it moved: the step became an interface profile


@pytest.mark.parametrize("dimension", [2, 3])
def test_thinc_identity_at_zero_dt_and_zero_velocity(dimension):
    """dt = 0 or U = 0: every flux and the divergence term vanish exactly, phi is unchanged bit for bit."""
    grid = _grid(24 if dimension == 2 else 12, dimension)
    phi = _ball_phi(grid, radius=0.3)
    before = phi.copy()
    lo, hi = grid.bounds()
    faces = _rotating_faces(grid, periodic=False)
    thinc_advect(phi, *faces, 0.0, grid.dx, lo, hi, grid.sz)
    np.testing.assert_array_equal(phi, before)
    zero = [grid.zeros(f) for f in FACES]
    for step in range(3):
        thinc_advect(phi, *zero, 0.01, grid.dx, lo, hi, grid.sz, reverse=bool(step % 2))
    np.testing.assert_array_equal(phi, before)


def test_thinc_translation_keeps_the_step_sharp():
    """A 1D step translated one period (periodic, CFL 0.25): conserved, and the jump stays within 3 cells
    (first-order upwind would smear it over ~sqrt(N) = 8 cells); the sharpening is THINC's point."""
    n = 64
    grid = StaggeredGrid((n, 4, 1), 1.0 / n, dimension=2)
    x, _, _ = grid.mesh()
    phi = grid.zeros()
    phi[grid.interior()] = ((x > 0.25) & (x < 0.625)).astype(float)
    fill_scalar_halos(grid, PERIODIC, phi)
    u = grid.zeros("x-face") + 1.0
    v, w = grid.zeros("y-face"), grid.zeros("z-face")
    lo, hi = grid.bounds()
    steps = 4 * n
    total = float(np.sum(phi[grid.interior()]))
    for step in range(steps):
        thinc_advect(phi, u, v, w, 1.0 / steps, grid.dx, lo, hi, grid.sz, reverse=bool(step % 2))
        fill_scalar_halos(grid, PERIODIC, phi)
    row = phi[grid.interior()][:, 0, 0]
    assert abs(row.sum() * 4 / total - 1.0) < 1e-12
    assert np.sum((row > 0.01) & (row < 0.99)) <= 6  # two jumps, at most 3 cells each
    exact = ((x[:, 0, 0] > 0.25) & (x[:, 0, 0] < 0.625)).astype(float)
    assert np.mean(np.abs(row - exact)) < 0.02


def _dam_break_drift(overrides: list[str], steps: int, cfl: float):
    """The coarse dam-break case (a / 10) through Model.step: relative change of the liquid volume, and the model.

    Asserts that phi ends in [0, 1]."""
    from hydroelastic.cases.builder import build_model
    from hydroelastic.config.loader import load_case

    model = build_model(load_case("dam-break", ["grid.dx=0.005715", *overrides]))
    v0 = model.liquid_volume()
    for _ in range(steps):
        model.step(model.stable_dt(cfl, 1e-3))
    phi = model.phi_liquid[model.grid.interior()]
    assert phi.min() >= 0.0 and phi.max() <= 1.0
    return model.liquid_volume() / v0 - 1.0, model


def test_model_thinc_conserves_the_liquid_in_a_closed_tank():
    """The dam-break case through Model.step with numerics.phi_scheme = "thinc": sum(phi) moves only by the
    Weymouth-Yue term in mixed cells of the compressible gas (c dt div U, div U != 0 there); CIP loses ~0.4 %."""
    drift, model = _dam_break_drift(["numerics.phi_scheme='thinc'", "time.gas_cfl=0.5"], 30, 0.25)
    assert abs(drift) < 1e-4
    np.testing.assert_allclose(model.phi_liquid_gradient[(slice(None),) + model.grid.interior()],
                               central_gradient(model.phi_liquid, model.grid.dx, *model.grid.bounds(),
                                                model.grid.sz)[(slice(None),) + model.grid.interior()], atol=1e-9)


def test_volume_correction_restores_the_sum_on_interface_cells_only():
    """restore_liquid_volume: sum(phi) reaches the target exactly, pure cells (0 or 1) keep their value,
    phi stays in [0, 1]; a change beyond |delta| = 1 is applied only in part."""
    from hydroelastic.fluid.volume_correction import restore_liquid_volume

    rng = np.random.default_rng(5)
    phi = np.zeros((12, 10, 1))
    phi[:6] = 1.0
    phi[5:8] = rng.uniform(0.0, 1.0, (3, 10, 1))
    interior = (slice(1, 11), slice(1, 9), slice(0, 1))
    pure = (phi[interior] == 0.0) | (phi[interior] == 1.0)
    before = phi.copy()
    target = float(np.sum(phi[interior])) + 0.37
    applied = restore_liquid_volume(phi, interior, target)
    assert applied == pytest.approx(0.37, rel=1e-12)
    assert np.sum(phi[interior]) == pytest.approx(target, rel=1e-14)
    assert np.array_equal(phi[interior][pure], before[interior][pure])
    assert np.array_equal(phi[0], before[0])  # outside the interior
    assert phi.min() >= 0.0 and phi.max() <= 1.0
    huge = float(np.sum(phi[interior])) - 100.0  # more than the interface can give: delta = -1
    restore_liquid_volume(phi, interior, huge)
    assert phi.min() >= 0.0 and np.sum(phi[interior]) > huge


def test_model_cip_with_the_volume_correction_conserves_the_liquid_in_a_closed_tank():
    """The dam-break case through Model.step with CIP: numerics.phi_volume_correction holds sum(phi) to
    round-off, where the clipped CIP alone changes it by more than 1e-4 over the same 30 steps."""
    drift = {on: abs(_dam_break_drift([f"numerics.phi_volume_correction={str(on).lower()}"], 30, 0.5)[0])
             for on in (False, True)}
    assert drift[True] < 1e-12
    assert drift[False] > 1e-4


def test_dam_break_with_particles_holds_its_liquid_with_the_added_variant():
    """The dam-break case's particle_conservation = "added" takes back what M2 adds (from the cells no particle
    supports, the rest off the interface cells): with the volume correction, sum(phi) stays at its start to
    round-off over 60 steps with particles on; with "none" M2 adds 0.24 % (measured). To T = 6 at a / 40 the drift is
    0.000 % (verify dam-break, full; the issue's target 0.5 %)."""
    from hydroelastic.config.loader import load_case

    assert load_case("dam-break").numerics.particle_conservation == "added"
    drift = {conserve: _dam_break_drift(["numerics.free_surface_particles=true",
                                         f"numerics.particle_conservation={conserve!r}"], 60, 0.5)[0]
             for conserve in ("none", "added")}
    assert drift["none"] > 1e-3  # M2 only adds liquid
    assert abs(drift["added"]) < 1e-12
