"""Cells longer than they are tall (issue 24): the grid, the case file's per-axis grid.dx, CIP, THINC,
the time step, the bodies' grid coupling and the free-surface particles on box cells.

Each operator is checked against what it must give on any cell shape: an exact translation, a
convergence order, an exact weight, each limit's own formula. The viscous stress and the eddy
viscosity on box cells are in tests/test_viscosity.py, the pressure solve in tests/test_poisson.py.
"""
from __future__ import annotations

import numpy as np
import pytest

from hydroelastic.config.loader import CaseError, load_case
from hydroelastic.fluid import thinc
from hydroelastic.fluid.cip import central_gradient, cip_advect
from hydroelastic.fluid.time_step import step_limits
from hydroelastic.grid.staggered import CENTRE, FACES, AnisotropicGridError, StaggeredGrid


# --------------------------------------------------------------------------------------- the grid
def test_a_grid_of_box_cells_knows_its_sides():
    g = StaggeredGrid((10, 20), (0.04, 0.01), origin=(1.0, -0.5))
    assert g.spacing == (0.04, 0.01, 0.04) and not g.isotropic
    assert g.min_spacing == 0.01 and g.max_spacing == 0.04
    assert g.lengths[:2] == pytest.approx((0.4, 0.2))
    assert g.cell_volume == pytest.approx(4e-4)
    x, y, _ = g.coordinates(CENTRE)
    assert x[g.halo[0]] == pytest.approx(1.02) and y[g.halo[1]] == pytest.approx(-0.495)
    xf, yf, _ = g.coordinates(FACES[1])
    assert yf[g.halo[1] + 20] == pytest.approx(-0.3)  # the top face
    assert g.cell_index((1.39, -0.305)) == (g.halo[0] + 9, g.halo[1] + 19, 0)
    with pytest.raises(AnisotropicGridError, match="cubic cells"):
        g.dx  # a path that takes one cell size must not run on these cells silently


def test_a_grid_of_cubes_is_the_grid_it_always_was():
    for h in (0.1, (0.1, 0.1, 0.1), [0.1, 0.1, 0.1]):
        g = StaggeredGrid((4, 3, 2), h, dimension=3)
        assert g.isotropic and g.dx == 0.1 and g.spacing == (0.1, 0.1, 0.1)
        assert g.cell_volume == 0.1 ** 3  # as before, bit for bit
    with pytest.raises(ValueError, match="one per axis"):
        StaggeredGrid((4, 3, 2), (0.1, 0.1), dimension=3)


# --------------------------------------------------------------------------------------- the case file
FLUME = ["domain.upper=[2.0, 0.5]", "grid.dx=[0.04, 0.01]", "time.end=0.01", "output.figures=false",
         "regions.0.upper=[0.5, 0.25]", "references=[]"]


def _problems(overrides) -> str:
    with pytest.raises(CaseError) as err:
        load_case("dam-break", overrides)
    return str(err.value)


def test_grid_dx_per_axis_gives_box_cells():
    case = load_case("dam-break", FLUME)
    assert case.cells == (50, 50, 1) and case.spacing == [0.04, 0.01]


def test_bad_per_axis_cell_sizes_are_refused_in_one_line_naming_the_key():
    text = _problems(FLUME + ["grid.dx=[0.04, 0.01, 0.01]"])
    assert "grid.dx" in text and "one per axis" in text and len(text.splitlines()) == 1
    text = _problems(FLUME + ["grid.dx=[0.1, 0.01]"])
    assert "aspect ratio" in text and "10:1" in text
    text = _problems(FLUME + ["grid.dx=[0.03, 0.01]"])
    assert "x length 2 m is not a whole number" in text and "try x size" in text


def test_bodies_and_free_surface_particles_take_box_cells():
    """The case file takes both on box cells; a body's spacing is bounded by twice the smallest side."""
    case = load_case("cylinder-entry", ["grid.dx=[0.005, 0.0025]"])
    assert case.spacing == [0.005, 0.0025] and case.bodies
    assert load_case("dam-break", FLUME + ["numerics.free_surface_particles=true"]).numerics.free_surface_particles
    with pytest.raises(CaseError, match=r"coarser than 2 grid.dx \(its smallest\) = 0.005 m"):
        load_case("cylinder-entry", ["grid.dx=[0.005, 0.0025]", "bodies.0.spacing=0.006"])


# --------------------------------------------------------------------------------------- CIP
def _blob_error(n: int, aspect: int) -> float:
    """Max error of a Gaussian blob (radius 0.08 m) carried by CIP at (1, 0.5) m/s for 0.3 s on cells
    ``aspect``:1, n along x over the unit square; exact gradients to start, zeros in the halos."""
    g = StaggeredGrid((n, aspect * n), (1.0 / n, 1.0 / (aspect * n)))
    x, y, _ = np.meshgrid(*g.coordinates(CENTRE), indexing="ij")

    def blob(x, y):
        return np.exp(-((x - 0.3) ** 2 + (y - 0.3) ** 2) / 0.08 ** 2)

    f = np.ascontiguousarray(blob(x, y))
    grad = np.zeros((3, *f.shape))
    grad[0], grad[1] = -2 * (x - 0.3) / 0.08 ** 2 * f, -2 * (y - 0.3) / 0.08 ** 2 * f
    u, v, w = np.full(f.shape, 1.0), np.full(f.shape, 0.5), np.zeros(f.shape)
    end = 0.3
    steps = int(np.ceil(end / (0.25 * g.min_spacing)))
    lo, hi = g.bounds()
    for s in range(steps):
        cip_advect(f, grad, u, v, w, end / steps, g.spacing, lo, hi, g.sz, reverse=bool(s % 2))
    sl = g.interior()
    return float(np.max(np.abs(f[sl] - blob(x - end, y - 0.5 * end)[sl])))


@pytest.mark.parametrize("aspect", [2, 4])
def test_cip_on_box_cells_converges_as_on_cubes(aspect):
    """CIP is third order in space for a smooth profile: from 50 to 100 cells along x the error falls by
    2^2.8 or more (measured 2^2.9 on cubes and at 2:1 and 4:1); at 100 cells it is within 1.25 times the
    cubic grid's (measured 0.83 and 0.89 times). Exchanging an axis' spacing for another's breaks both."""
    coarse, fine = _blob_error(50, aspect), _blob_error(100, aspect)
    assert np.log2(coarse / fine) > 2.8
    assert fine < 1.25 * _blob_error(100, 1)


def test_cip_on_box_cells_translates_along_one_axis_as_on_that_axis_cubes():
    """A profile in x alone carried along x sees only the x spacing: 0.02 x 0.01 m cells give the
    cubic 0.02 m grid's values to round-off."""
    out = []
    for h, ny in (((0.02, 0.01), 20), (0.02, 10)):
        g = StaggeredGrid((50, ny), h)
        x = np.meshgrid(*g.coordinates(CENTRE), indexing="ij")[0]
        f = np.ascontiguousarray(np.exp(-((x - 0.3) / 0.05) ** 2))
        grad = central_gradient(f, g.spacing, *g.bounds(), g.sz)
        u, v, w = np.full(f.shape, 0.7), np.zeros(f.shape), np.zeros(f.shape)
        for _ in range(40):
            cip_advect(f, grad, u, v, w, 0.005, g.spacing, *g.bounds(), g.sz)
        out.append(f[g.interior()][:, 0, 0])
    np.testing.assert_allclose(out[0], out[1], rtol=0, atol=1e-14)


# --------------------------------------------------------------------------------------- THINC
def test_thinc_weights_follow_the_physical_normal_on_box_cells():
    """WLIC weights |n_a| / sum |n| from the gradient in metres: for phi = a x + b y the weights are
    a / (a + b) and b / (a + b) on 4:1 cells as on cubes (the raw differences would give 4a : b)."""
    a, b = 0.7, 1.3
    for h in ((0.04, 0.01), 0.01):
        g = StaggeredGrid((8, 8), h)
        x, y, _ = np.meshgrid(*g.coordinates(CENTRE), indexing="ij")
        f = np.ascontiguousarray(a * x + b * y)
        wgt, cfull = np.zeros((3, *f.shape)), np.zeros(f.shape)
        box = [1, f.shape[0] - 1, 1, f.shape[1] - 1, 0, 1]
        r = (1.0, 1.0, 1.0) if g.isotropic else tuple(g.min_spacing / s for s in g.spacing)
        thinc._weight_kernel(f, wgt, cfull, *box, 0, False, *r)
        sl = g.interior()
        np.testing.assert_allclose(wgt[0][sl], a / (a + b), rtol=1e-12)
        np.testing.assert_allclose(wgt[1][sl], b / (a + b), rtol=1e-12)


def test_thinc_on_box_cells_keeps_the_liquid_volume_and_bounds():
    """A disc carried diagonally by THINC on 4:1 cells: the sum of phi kept (the fluxes are conservative
    and the disc stays away from the boundaries; what each sweep's clip to [0, 1] takes is 1.5e-10 of
    it here, 2e-16 on cubes: a bound of 1e-8), phi within [0, 1] (CFL 0.25 <= 1/2)."""
    g = StaggeredGrid((32, 128), (1.0 / 32, 1.0 / 128))
    x, y, _ = np.meshgrid(*g.coordinates(CENTRE), indexing="ij")
    phi = np.ascontiguousarray(np.clip(0.5 + (0.15 - np.hypot(x - 0.35, y - 0.35)) / g.min_spacing, 0, 1))
    faces = [np.full(g.shape(FACES[0]), 1.0), np.full(g.shape(FACES[1]), 0.5), np.zeros(g.shape(FACES[2]))]
    before = phi[g.interior()].sum()
    dt = 0.25 * g.min_spacing / 0.5  # the y Courant number 0.25, x 0.0625
    for s in range(40):
        thinc.thinc_advect(phi, *faces, dt, g.spacing, *g.bounds(), g.sz, reverse=bool(s % 2))
    assert phi[g.interior()].sum() == pytest.approx(before, rel=1e-8)
    assert phi.min() >= 0.0 and phi.max() <= 1.0


# --------------------------------------------------------------------------------------- the time step
def test_the_cfl_limit_takes_each_component_on_its_own_axis():
    """cfl h_a / |u_a| for the component that binds; the viscous limit 0.8 / (2 nu sum 1 / h_a^2)."""
    g = StaggeredGrid((10, 10), (0.04, 0.01))
    vel = [g.zeros(f) for f in FACES]
    phi_gas = np.zeros(g.shape(CENTRE))  # all liquid
    nu, rho = 1e-6, np.full(g.shape(CENTRE), 1000.0)
    mu = rho * nu
    vel[0][:] = 2.0
    limits = step_limits(g, vel, phi_gas, mu, rho, (0.0, 0.0), 0.5, 1.0)
    assert limits["liquid_cfl"] == pytest.approx(0.5 * 0.04 / 2.0)
    vel[1][:] = 1.0  # 1 m/s across 0.01 m cells binds now
    limits = step_limits(g, vel, phi_gas, mu, rho, (0.0, 0.0), 0.5, 1.0)
    assert limits["liquid_cfl"] == pytest.approx(0.5 * 0.01 / 1.0)
    assert limits["viscous"] == pytest.approx(0.8 / (2 * nu * (1 / 0.04 ** 2 + 1 / 0.01 ** 2)))


def test_the_gravity_wave_limit_takes_the_cell_across_gravity():
    """cfl sqrt(h / g) with h the shortest surface wave the grid carries: on a flume's 0.04 m x 0.01 m cells
    under vertical gravity the horizontal 0.04 m; with gravity along x the 0.01 m side; on cubes dx."""
    g = StaggeredGrid((10, 10), (0.04, 0.01))
    vel = [g.zeros(f) for f in FACES]
    still = np.zeros(g.shape(CENTRE)), np.zeros(g.shape(CENTRE)), np.ones(g.shape(CENTRE))
    for gravity, h in (((0.0, -9.81), 0.04), ((9.81, 0.0), 0.01), ((-9.81 * 0.6, -9.81 * 0.8), 0.01 / 0.6)):  # y is 0.6 (sine) across g
        limits = step_limits(g, vel, *still, gravity, 0.25, 1.0)
        assert limits["gravity_wave"] == pytest.approx(0.25 * np.sqrt(h / 9.81))
    cube = StaggeredGrid((10, 10), 0.02)
    limits = step_limits(cube, [cube.zeros(f) for f in FACES], *still, (0.0, -9.81), 0.25, 1.0)
    assert limits["gravity_wave"] == 0.25 * np.sqrt(0.02 / 9.81)


# --------------------------------------------------------------------------------------- verification problems on 2:1 cells
def test_the_lid_driven_cavity_on_box_cells_meets_ghia_as_on_cubes():
    """Re 100, 32 cells along x and 64 along y (2:1), to steady state: the centreline profiles within the
    verification problem's 0.02 U of Ghia, Ghia & Shin (1982), and within 0.01 U of the cubic 32^2 run's
    deviation (measured 0.0057 U against 0.0075 U on cubes)."""
    from hydroelastic.verification.fluid import _cavity_profiles, cavity_model, run_to_steady
    deviations = []
    for aspect in (1, 2):
        model = cavity_model(32, 100.0, 2, aspect)
        run_to_steady(model, 0.4, 15.0)
        u_ref, v_ref, u, v = _cavity_profiles(model)
        deviations.append(max(np.max(np.abs(u - u_ref[:, 1])), np.max(np.abs(v - v_ref[:, 1]))))
    assert deviations[1] < 0.02
    assert abs(deviations[1] - deviations[0]) < 0.01


def test_the_taylor_green_vortex_on_box_cells_lies_between_its_two_cubic_grids():
    """2:1 cells, 16 along x and 32 along y: as fine as the 16^2 grid in x and the 32^2 grid in y, so its
    error after 1 s (nu = 0.1, steps 0.25 h_min) must lie between theirs (within 10 %: measured 0.0107
    between 0.0207 and 0.0105)."""
    from hydroelastic.verification.fluid import _max_error, taylor_green_run
    err = {}
    for n, aspect in ((16, 1), (32, 1), (16, 2)):
        h_min = 2 * np.pi / (n * aspect)
        err[n, aspect] = _max_error(*taylor_green_run(n, 0.1, 1.0, 0.25 * h_min, aspect))
    assert 0.9 * err[32, 1] < err[16, 2] < 1.1 * err[16, 1]


@pytest.mark.parametrize("dim, n, end", [(2, 40, 0.2), (3, 16, 0.1)])
def test_still_water_under_air_on_box_cells_stays_still(dim, n, end):
    """The hydrostatic problem's bounds on cells twice as wide as tall: spurious speed at most
    poisson_rtol g t, bottom pressure rho g h to 4 n eps (tests/test_verification.py states why)."""
    from hydroelastic.verification.fluid import hydrostatic_model
    model, depth, height = hydrostatic_model(n, dim, aspect=2)
    g = model.grid
    assert not g.isotropic
    umax = 0.0
    while model.time < end - 1e-12:
        model.step(min(model.stable_dt(0.25, 1e-2), end - model.time))
        umax = max(umax, model.max_speed())
    vert = dim - 1
    sl = list(g.interior())
    sl[vert] = g.halo[vert]
    floor = float(np.mean(model.pressure[tuple(sl)])) + 1000.0 * 9.81 * 0.5 * g.spacing[vert]
    exact = 1000.0 * 9.81 * depth + 1.2 * 9.81 * (height - depth)
    assert umax <= model.numerics.poisson_rtol * 9.81 * end
    assert abs(floor - exact) / exact <= 4 * g.cells[vert] * np.finfo(float).eps


def test_a_tank_on_box_cells_runs_through_the_cli_and_writes_its_cells(tmp_path):
    """The built-in wave tank on 4:1 cells of 0.1 m x 0.025 m for 0.1 s: the run finishes, its log names the
    cells, and its ParaView file carries one spacing per axis (the z spacing of 2D is the x one)."""
    from hydroelastic.cli import EXIT_OK, main
    from hydroelastic.io.vtk import read_vti
    out = tmp_path / "run"
    assert main(["run", "wave-tank", "--out", str(out), "--quiet", "--set", "grid.dx=[0.1, 0.025]",
                 "--set", "time.end=0.1", "--set", "output.fields_interval=0.05", "--set", "output.figures=false"]) \
        == EXIT_OK
    assert "cells 0.1 x 0.025 m" in (out / "log.txt").read_text()
    origin, spacing, cells, data = read_vti(sorted((out / "fields").glob("*.vti"))[-1])
    assert spacing == (0.1, 0.025, 0.1) and cells == (140, 52, 1)
    assert np.isfinite(data["pressure"]).all()
# ------------------------------------------------------------- the coupling and the free-surface particles
@pytest.mark.parametrize("dim, cells, spacing", [(2, (12, 20), (0.02, 0.01)), (3, (6, 10, 8), (0.02, 0.01, 0.04))])
def test_trilinear_on_box_cells_reproduces_a_linear_field(dim, cells, spacing):
    """Centre, face and particle-velocity sampling on box cells give a linear field to round-off (a wrong
    axis' spacing would be off by the field's whole slope times a cell)."""
    from hydroelastic.coupling.grid_transfer import sample_at_points
    from hydroelastic.grid.interpolation import interpolate_centres
    from hydroelastic.interface.particles import velocity_at_points
    grid = StaggeredGrid(cells, spacing[:dim], dimension=dim)
    slope = np.array([3.0, -2.0, 5.0])

    def linear(x, y, z):
        return 1.0 + slope[0] * x + slope[1] * y + (slope[2] * z if dim == 3 else 0.0)

    rng = np.random.default_rng(1)
    lengths = np.array(grid.lengths)
    points = rng.random((200, 3)) * lengths
    if dim == 2:
        points[:, 2] = 0.5 * grid.spacing[2]
    exact = linear(*points.T)
    centre = linear(*grid.mesh(CENTRE, interior=False))
    assert np.max(np.abs(interpolate_centres(grid, centre, points) - exact)) < 1e-13
    faces = [linear(*grid.mesh(f, interior=False)) for f in FACES]
    for c, f in enumerate(FACES[:dim]):
        assert np.max(np.abs(sample_at_points(grid, faces[c], points[:, :dim], f) - exact)) < 1e-13
    got = velocity_at_points(grid, faces, points)
    assert np.max(np.abs(got[:, :dim] - exact[:, None])) < 1e-13


def _transition_cells(profile: np.ndarray) -> int:
    """Cells of a 1D phi_3 profile strictly between 0.02 and 0.98 (its rise across the surface, both sides)."""
    return int(np.sum((profile > 0.02) & (profile < 0.98)))


def test_the_solid_fraction_on_box_cells_integrates_to_the_body_and_is_as_sharp_in_cells_on_every_axis():
    """A disk (R = 0.1 m, spacing 6 mm, h = 1.3 spacings) on 2:1 cells (10 mm x 5 mm): phi_3 is 1 inside
    and integrates to the particles' volume within the cubic test's 1 % (tests/test_coupling.py), and its
    rise across the surface spans about as many cells along x as along y (measured 8 and 8, as on cubes of
    5 mm; the isotropic kernel spans 4 along x, ratio 0.5; volume measured 0.05 % low)."""
    from hydroelastic.coupling.grid_transfer import solid_fraction
    from hydroelastic.solid import shapes
    grid = StaggeredGrid((60, 120), (0.01, 0.005))
    spacing = 0.006
    pos, vol = shapes.circle((0.3, 0.3), 0.1, spacing)
    h = 1.3 * spacing
    phi, rho3 = grid.zeros(), grid.zeros()
    solid_fraction(grid, [(pos, vol, 800.0 * vol, h)], phi, rho3)
    inner = phi[grid.interior()][:, :, 0]
    x, y, _ = grid.mesh()
    r = np.hypot(x - 0.3, y - 0.3)[:, :, 0]
    assert np.all(inner[r < 0.1 - 4 * h] >= 0.995) and np.max(inner) == 1.0
    assert np.sum(inner) * grid.cell_volume == pytest.approx(np.sum(vol), rel=0.01)
    i0 = int(np.argmin(np.abs(x[:, 0, 0] - 0.3)))
    j0 = int(np.argmin(np.abs(y[0, :, 0] - 0.3)))
    along_x, along_y = _transition_cells(inner[:, j0]), _transition_cells(inner[i0, :])
    assert along_y >= 6
    assert 0.8 <= along_x / along_y <= 1.25


@pytest.mark.parametrize("dim, cells, steps, off_cubic", [(2, 80, 20, 0.001), (3, 24, 15, 0.005)])
def test_a_held_body_on_box_cells_feels_archimedes_as_on_cubes(dim, cells, steps, off_cubic):
    """The buoyancy problem's quick held disk (R / h_min = 10) and sphere (6.4) on cells twice as wide as
    tall: the M12 force within the problem's 1 % of rho g V and of the pressure's surface integral
    (verification/coupling.py), and within ``off_cubic`` rho g V of the cubic run at the same smallest side
    (measured: 2D 1.0061 against 1.0062 on cubes, where cubes of the coarse side give 1.0124; 3D 1.0067
    against 1.0089)."""
    from hydroelastic.verification.coupling import held_body_forces
    box, cube = (held_body_forces(dim, cells, steps, aspect=a) for a in (2, 1))
    up = box["force"][-1]
    assert up / box["buoyancy"] == pytest.approx(1.0, abs=0.01)
    assert up / box["surface"][-1] == pytest.approx(1.0, abs=0.01)
    assert abs(up / box["buoyancy"] - cube["force"][-1] / cube["buoyancy"]) < off_cubic


def test_zalesaks_disk_with_particles_on_box_cells_lies_between_its_cubic_grids():
    """One revolution of Zalesak's disk on 50 x 100 cells (2:1) with the free-surface particles (M2 with
    conserve="enclosed", the verification driver's default): the area within the issue's 2 % (measured
    0.93 %), a shape error below that of the cubic grid of the coarse side, 50^2 with particles (measured
    0.0453 against 0.0614; cubes of the fine side, 100^2, give 0.0143), and no larger than without
    particles on the same cells (measured 0.0481): particles sized in h_min do not spoil the surface."""
    from hydroelastic.verification.interface import ZALESAK, run_case
    box = run_case(ZALESAK, 100, True, aspect=2)
    plain = run_case(ZALESAK, 100, False, aspect=2)
    coarse = run_case(ZALESAK, 50, True)
    assert not box["grid"].isotropic and box["particles"].count > 0
    assert abs(box["area"] / ZALESAK.area - 1.0) <= 0.02
    assert box["shape_error"] < coarse["shape_error"]
    assert box["shape_error"] <= plain["shape_error"]


def _dam_break_fronts(dx: str) -> list[float]:
    """Surge front x / a of the case file's dam break with free-surface particles at T = 1.5, 2, 2.5, 3."""
    from hydroelastic.cases.builder import build_model
    from hydroelastic.io.probes import Probe
    a = 0.05715
    scale = np.sqrt(2 * 9.81 / a)
    case = load_case("dam-break", [f"grid.dx={dx}", "numerics.free_surface_particles=true"])
    model = build_model(case)
    probe = Probe("front", "liquid_front", (0.0, 0.001))
    fronts = []
    for target in (1.5, 2.0, 2.5, 3.0):
        while model.time * scale < target - 1e-9:
            dt = model.stable_dt(case.time.cfl, case.time.max_dt, case.time.gas_cfl)
            model.step(min(dt, target / scale - model.time))
        fronts.append(probe.measure(model) / a)
    assert model.particles.count > 0
    return fronts


def test_the_dam_break_with_particles_on_box_cells_runs_between_its_cubic_grids():
    """The case file's dam break with free-surface particles on a / 10 x a / 20 cells and on a / 20 x a / 10:
    the surge front at T = 1.5 ... 3 lies between the fronts of the cubic a / 10 and a / 20 runs (measured
    1.979, 2.567, 3.226, 3.948 and 1.956, 2.541, 3.196, 3.908 between 1.935, 2.515, 3.167, 3.868 and 1.998,
    2.589, 3.256, 3.987)."""
    a = 0.05715
    coarse, fine = _dam_break_fronts(f"{a / 10!r}"), _dam_break_fronts(f"{a / 20!r}")
    for dx in (f"[{a / 10!r}, {a / 20!r}]", f"[{a / 20!r}, {a / 10!r}]"):
        for low, got, high in zip(coarse, _dam_break_fronts(dx), fine):
            assert low <= got <= high
