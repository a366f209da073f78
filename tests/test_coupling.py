"""Fluid-structure coupling: phi_3 from particles (M2), no-slip M4, pressure to particles, M12, bodies in a tank."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydroelastic.coupling.fsi import pressure_forces, surface_pressure_force
from hydroelastic.coupling.grid_transfer import (FLUID_FIT, fluid_pressure_at_points, impose_solid_velocity,
                                                 kernel_sums, pressure_at_points, solid_fraction)
from hydroelastic.grid.staggered import CENTRE, FACES, StaggeredGrid
from hydroelastic.solid import shapes
from hydroelastic.solid.neighbours import neighbour_list
from hydroelastic.verification.coupling_setup import (G, added_mass_of_series, campbell_weynberg,
                                                      campbell_weynberg_added_mass, mlm_added_mass, mlm_pressure,
                                                      mlm_slamming_coefficient, rigid_body, segment_area, tank,
                                                      wagner_circle_contact)


def _disk(dx=0.01, radius=0.1, spacing=None):
    spacing = spacing or 0.6 * dx
    grid = StaggeredGrid((60, 60), dx)
    pos, vol = shapes.circle((0.3, 0.3), radius, spacing)
    return grid, pos, vol, 1.3 * spacing


def test_solid_fraction_is_one_inside_zero_outside_and_integrates_to_the_body():
    grid, pos, vol, h = _disk()
    phi = grid.zeros()
    rho3 = grid.zeros()
    solid_fraction(grid, [(pos, vol, 800.0 * vol, h)], phi, rho3)
    x, y, _ = grid.mesh()
    r = np.hypot(x - 0.3, y - 0.3)[:, :, 0]
    inner = phi[grid.interior()][:, :, 0]
    # inside: 1 within the layered lattice's ripple (measured >= 0.998; M2 clips the excess to 1)
    assert np.all(inner[r < 0.1 - 2 * h] >= 0.995)
    assert np.max(inner) == 1.0
    assert np.all(inner[r > 0.1 + 2 * h] == 0.0)          # nothing beyond the 2h support
    # the Shepard sum integrates to the particles' volume; clipping the interior ripple costs < 1 %
    assert np.sum(inner) * grid.cell_volume == pytest.approx(np.sum(vol), rel=0.01)
    assert np.allclose(rho3[grid.interior()][:, :, 0][r < 0.1], 800.0)  # the body's own density


def test_no_slip_blend_gives_the_body_velocity_inside_and_leaves_the_fluid_far_away():
    grid, pos, vol, h = _disk()
    vel = [np.full(grid.shape(f), 5.0) for f in FACES]
    body_velocity = np.tile([1.0, -2.0], (len(pos), 1))
    impose_solid_velocity(grid, vel, [(pos, body_velocity, vol, h, None)])
    for c, expected in ((0, 1.0), (1, -2.0)):
        xf, yf, _ = grid.mesh(FACES[c], interior=False)
        r = np.hypot(xf - 0.3, yf - 0.3)
        # M4 with phi_3 = 1 up to the lattice's Shepard ripple (>= 0.998, see above): < 0.5 % of u* - u_s
        assert np.max(np.abs(vel[c][r < 0.1 - 2 * h] - expected)) <= 0.005 * abs(5.0 - expected)
        assert np.all(vel[c][r > 0.1 + 2 * h] == 5.0)                             # phi_3 = 0: untouched


@pytest.mark.parametrize("dimension", [2, 3])
def test_slip_blend_imposes_only_the_normal_velocity_outside_the_body_surface(dimension):
    # fluid at 1 m/s along x past a body at rest: where the surface normal is along y (z), the slip
    # blend keeps u outside phi_3 = 1/2; where it is along x both blends remove u alike; inside
    # phi_3 >= 1/2 they agree
    dx, radius = 0.01, 0.08
    cells = (40,) * dimension
    grid = StaggeredGrid(cells, dx, dimension=dimension)
    centre = (0.2,) * dimension
    spacing = 0.6 * dx
    pos, vol = (shapes.circle(centre, radius, spacing) if dimension == 2 else shapes.sphere(centre, radius, spacing))
    h = 1.3 * spacing
    rest = np.zeros((len(pos), dimension))
    fields = {}
    for slip in (False, True):
        vel = [np.zeros(grid.shape(f)) for f in FACES]
        vel[0][...] = 1.0
        impose_solid_velocity(grid, vel, [(pos, rest, vol, h, None)], slip=slip)
        fields[slip] = vel[0]
    frac, _, _ = kernel_sums(grid, FACES[0], pos, vol, vol, h)
    mesh = grid.mesh(FACES[0], interior=False)
    rel = [m - c for m, c in zip(mesh[:dimension], centre)]
    r = np.sqrt(sum(a * a for a in rel))
    nx = np.abs(rel[0]) / np.maximum(r, 1e-12)
    outside = (frac > 0.0) & (frac < 0.5)
    inside = frac >= 0.5
    assert np.array_equal(fields[True][inside], fields[False][inside])
    tangential = outside & (nx < 0.2)      # the body's top and bottom (and poles)
    normal = outside & (nx > 0.98)         # its upstream and downstream sides
    assert tangential.sum() > 4 and normal.sum() > 4
    removed_slip = 1.0 - fields[True][tangential]
    removed_noslip = 1.0 - fields[False][tangential]
    assert np.max(removed_slip) < 0.15 * np.max(removed_noslip)   # n_x^2 <= 0.04 there, plus the normal's error
    # the normal there is that of the lumpy particle lattice (measured: 87 % of the no-slip removal in 3D)
    assert np.all(1.0 - fields[True][normal] >= 0.8 * (1.0 - fields[False][normal]))
    assert np.all(fields[True][frac == 0.0] == 1.0)


@pytest.mark.parametrize("slip, low, high", [(True, -0.15, 0.15), (False, 0.4, 1.0)])
def test_a_submerged_cylinder_at_constant_speed_feels_no_force_only_with_slip(slip, low, high):
    # d'Alembert: in potential flow a body moving at constant speed feels no force (the viscous
    # drag of an impulsively started cylinder is far smaller this early). R = 0.05 m at 2.8 m/s,
    # R/dx = 10, no gravity, 0.4 m tank, mean F / (rho R V^2) over 0.15 R to 0.45 R of travel.
    # Measured: -0.052 with slip; the no-slip blend over the smeared footprint gives 0.71 (in a
    # 0.6 m tank to 0.6 R: -0.085 and 0.59, and 0.30 at R/dx = 20), a drag of the numerical
    # boundary layer, about a cell thick, that it sheds behind the body.
    from hydroelastic.model import Numerics
    from hydroelastic.verification.coupling_setup import prescribed_body
    radius, dx, speed = 0.05, 0.005, 2.8
    model = tank([0.4, 0.4], dx, water_level=None, gravity=False, numerics=Numerics(les=False, body_slip=slip))
    pos, vol = shapes.circle((0.2, 0.25), radius, 0.6 * dx)
    body = prescribed_body("cylinder", pos, vol, 1000.0, 0.6 * dx, [0.0, -speed])
    model.add_body(body)
    model.initialise()
    travel, cs = [], []
    while model.time < 0.45 * radius / speed:
        model.step(model.stable_dt(0.25, 1e-4))
        travel.append(model.time * speed / radius)
        cs.append(body.fluid_force()[0][1] / (1000.0 * radius * speed ** 2))
    mean = float(np.mean(np.array(cs)[np.array(travel) > 0.15]))
    assert low < mean < high

def test_pressure_interpolation_is_exact_for_a_linear_field():
    grid, pos, _, _ = _disk()
    x, y, _ = grid.mesh(CENTRE, interior=False)
    p = 1000.0 + 300.0 * x - 9810.0 * y
    got = pressure_at_points(grid, p, pos)
    assert np.allclose(got, 1000.0 + 300.0 * pos[:, 0] - 9810.0 * pos[:, 1], rtol=1e-12)


def _ring_footprint(dimension):
    """A grid with a ring (2D) / spherical shell (3D) footprint phi_3, wall 0.03 m, outer radius 0.1 m."""
    dx = 0.01
    grid = StaggeredGrid((40,) * dimension, dx, dimension=dimension)
    mesh = grid.mesh(CENTRE, interior=False)
    r = np.sqrt(sum((c - 0.2) ** 2 for c in mesh[:dimension]))
    # a smeared wall between r = 0.07 and 0.1 m: 1 inside it, falling to 0 over 2 dx outside
    phi3 = np.clip(1.0 - np.maximum(np.maximum(r - 0.1, 0.07 - r), 0.0) / (2 * dx), 0.0, 1.0)
    return grid, mesh, r, phi3


@pytest.mark.parametrize("dimension", [2, 3])
def test_fluid_pressure_fit_ignores_the_pressure_inside_a_footprint_and_is_exact_for_a_linear_fluid_field(dimension):
    grid, mesh, r, phi3 = _ring_footprint(dimension)
    exact = 1000.0 + 300.0 * mesh[0] - 9810.0 * mesh[dimension - 1]
    rng = np.random.default_rng(3)
    # inside the footprint the projection's constraint: anything at all, here +-1e5 Pa noise
    p = np.where(phi3 >= FLUID_FIT["cut"], rng.uniform(-1e5, 1e5, exact.shape), exact)
    rng_points = np.random.default_rng(4)
    n = 200
    direction = rng_points.normal(size=(n, dimension))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    radii = rng_points.uniform(0.07, 0.1, n)  # points in the wall
    points = 0.2 + radii[:, None] * direction
    got = fluid_pressure_at_points(grid, p, phi3, points)
    want = 1000.0 + 300.0 * points[:, 0] - 9810.0 * points[:, -1]
    # a linear least-squares fit reproduces a linear field: only the ridge (1e-6 of the weight
    # sum on the gradient terms) and rounding stand between (measured under 1e-6 |grad p| dx)
    assert np.max(np.abs(got - want)) < 1e-4 * 9810.0 * grid.dx
    # the interpolated grid pressure there is the noise
    assert np.max(np.abs(pressure_at_points(grid, p, points) - want)) > 1e3


def test_fluid_pressure_fit_keeps_the_interpolated_value_where_no_fluid_cell_is_in_reach():
    grid = StaggeredGrid((40, 40), 0.01)
    phi3 = np.ones(grid.shape())
    x, y, _ = grid.mesh(CENTRE, interior=False)
    p = 1000.0 + 300.0 * x
    points = np.array([[0.2, 0.2], [0.13, 0.27]])
    assert np.allclose(fluid_pressure_at_points(grid, p, phi3, points), pressure_at_points(grid, p, points),
                       rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("dimension", [2, 3])
def test_corrected_m12_integrates_a_linear_pressure_exactly_and_a_uniform_one_to_zero(dimension):
    spacing = 0.01
    if dimension == 2:
        pos, vol = shapes.circle((0.0, 0.0), 0.06, spacing)
    else:
        pos, vol = shapes.sphere((0.0, 0.0, 0.0), 0.05, spacing)
    h = 1.3 * spacing
    nb = neighbour_list(pos, 2 * h)
    gradient = np.array([120.0, -9810.0, 40.0][:dimension])
    force = pressure_forces(pos, vol, 5e4 + pos @ gradient, nb, h).sum(axis=0)
    # Gauss: - integral grad p dV = - grad p V for a linear pressure, to round-off
    assert np.allclose(force, -gradient * vol.sum(), rtol=1e-10, atol=1e-12 * np.abs(gradient * vol.sum()).max())
    uniform = pressure_forces(pos, vol, np.full(len(pos), 1e5), nb, h).sum(axis=0)
    assert np.all(np.abs(uniform) < 1e-9)
    # M12 as written loses the outer layer's share (documented in coupling/fsi.py: 37-47 %)
    raw = pressure_forces(pos, vol, 5e4 + pos @ gradient, nb, h, form="raw").sum(axis=0)
    assert 0.3 < raw[1] / force[1] < 0.6


def test_surface_integral_of_hydrostatic_pressure_is_archimedes():
    # - integral P n dS of P = -rho g y over a circle of radius R: rho g pi R^2 upwards (2D), 4/3 pi R^3 (3D)
    f2 = surface_pressure_force(lambda p: -1000.0 * G * p[:, 1], (0.0, 0.0), 0.1, 2)
    assert f2[1] == pytest.approx(1000.0 * G * math.pi * 0.01, rel=1e-6)
    f3 = surface_pressure_force(lambda p: -1000.0 * G * p[:, 2], (0.0, 0.0, 0.0), 0.1, 3, samples=200)
    assert f3[2] == pytest.approx(1000.0 * G * 4.0 / 3.0 * math.pi * 1e-3, rel=1e-3)


def test_reference_curves():
    # DNV-RP-C205 values quoted in ../shared/reference/README.md
    assert campbell_weynberg([0.1, 0.2, 0.3]) == pytest.approx([2.67, 1.83, 1.42], abs=0.005)
    assert segment_area(0.1, 0.2) == pytest.approx(math.pi * 0.01)
    assert segment_area(0.1, 0.1) == pytest.approx(0.5 * math.pi * 0.01)


def test_modified_logvinovich_reference_for_the_slamming_cylinder():
    # Wagner's contact for a parabola is c = 2 sqrt(R s): the circle agrees as s -> 0 (0.1 % at s/R = 1e-4)
    c, rate = wagner_circle_contact(1e-4)
    assert c == pytest.approx(2.0 * math.sqrt(1e-4), rel=2e-3)
    assert rate == pytest.approx(1.0 / math.sqrt(1e-4), rel=2e-3)
    # the contact point reaches the equator at s/R = 1 - 2/pi (Wagner, exact circle)
    assert wagner_circle_contact(1.0 - 2.0 / math.pi - 1e-9)[0] == pytest.approx(1.0, abs=1e-3)
    assert math.isnan(wagner_circle_contact(0.4)[0])
    # Wagner's force pi c c' tends to 2 pi; the model's Bernoulli terms lower it by O(sqrt(s / R))
    cs = mlm_slamming_coefficient([1e-6, 0.1, 0.2, 0.3])
    assert cs[0] == pytest.approx(2.0 * math.pi, rel=0.01)
    assert np.all(np.diff(cs) < 0.0)
    for s_r, value in zip([0.1, 0.2, 0.3], cs[1:]):
        c, rate = wagner_circle_contact(s_r)
        assert value < math.pi * c * rate
    # the integral is that of the pressure: trapezoidal sum over the loaded width
    x = np.linspace(0.0, 1.0, 200001)
    assert 2.0 * np.trapezoid(mlm_pressure(x, 0.2), x) == pytest.approx(cs[2], rel=2e-3)
    # at the bottom p = rho (V c' - V^2 / 2)
    assert mlm_pressure([0.0], 0.2)[0] == pytest.approx(wagner_circle_contact(0.2)[1] - 0.5, rel=1e-12)


def test_wedge_slamming_references():
    from hydroelastic.verification.wedge_slamming import (mlm_force_coefficient, von_karman_force_coefficient,
                                                          wagner_contact_rate, wagner_force_coefficient)
    beta = math.radians(30.0)
    # ../shared/reference/README.md, Wagner flat-plate theory at 30 degrees: c / Vt = 2.72, F / (rho V^3 t) = 23.25
    assert wagner_contact_rate(beta) == pytest.approx(2.72, abs=0.005)
    assert wagner_force_coefficient(beta) == pytest.approx(23.25, abs=0.01)
    # von Karman's plate is the undisturbed water line (c = V t / tan beta): (2 / pi)^2 of Wagner's at any angle
    assert von_karman_force_coefficient(beta) / wagner_force_coefficient(beta) == pytest.approx(4.0 / math.pi ** 2)
    ratios = []
    for deg in (0.5, 10.0, 20.0, 30.0, 45.0):
        b = math.radians(deg)
        mlm = mlm_force_coefficient(b)
        assert von_karman_force_coefficient(b) < mlm < wagner_force_coefficient(b)
        ratios.append(mlm / wagner_force_coefficient(b))
    # the model's Bernoulli terms vanish against Wagner's as the wedge flattens, and grow with the deadrise
    assert ratios[0] == pytest.approx(1.0, abs=0.02)
    assert np.all(np.diff(ratios) < 0.0)
    # the same integral by a plain trapezoidal sum over the loaded width (p > 0) at 30 degrees
    k, xi = wagner_contact_rate(beta), np.linspace(0.0, 1.0 - 1e-9, 2_000_001)
    p = k / np.sqrt(1.0 - xi ** 2) - 0.75 * xi ** 2 / (2.0 * (1.0 - xi ** 2)) - 0.5
    loaded = xi[: np.argmax(p <= 0.0)]
    assert 2.0 * k * np.trapezoid(p[: loaded.size], loaded) == pytest.approx(mlm_force_coefficient(beta), rel=1e-3)


def test_added_mass_is_the_integral_of_the_slamming_coefficient():
    # von Karman's momentum balance at constant V: C_s = d(m_a / (rho R^2)) / d(s / R)
    x = np.linspace(0.0, 0.4, 40001)
    assert campbell_weynberg_added_mass(0.4) == pytest.approx(np.trapezoid(campbell_weynberg(x), x), rel=1e-8)
    # the modified Logvinovich model starts as Wagner's flat plate, (pi / 2) rho c^2 with c = 2 sqrt(R s): 2 pi s / R
    assert mlm_added_mass([1e-5])[0] == pytest.approx(2.0 * math.pi * 1e-5, rel=0.01)
    xm = np.linspace(1e-6, 0.3, 3001)
    assert mlm_added_mass([0.3])[0] == pytest.approx(np.trapezoid(mlm_slamming_coefficient(xm), xm), rel=2e-3)
    assert mlm_added_mass([0.0])[0] == 0.0 and math.isnan(mlm_added_mass([0.4])[0])
    # a run's series: trapezoids are exact on a linear C_s, from its first sample
    s = np.array([-0.1, 0.0, 0.05, 0.2, 0.35])
    m = added_mass_of_series(s, 3.0 - 2.0 * s)
    assert m == pytest.approx(3.0 * (s + 0.1) - (s ** 2 - 0.01), abs=1e-14)


def test_light_body_rises_with_the_added_mass_of_a_cylinder_and_stays_stable():
    # a light stiff structure (rho_b / rho_w = 0.05): a partitioned scheme with an explicit fluid load
    # would blow up; the pressure solve sees the body's density, so its acceleration carries the added
    # mass implicitly. Potential flow: m_a = rho_w pi R^2, a = (rho_w - rho_b) g / (rho_b + rho_w).
    dx, radius, rho_b = 0.01, 0.05, 50.0
    model = tank([0.6, 0.6], dx, water_level=None)
    pos, vol = shapes.circle((0.3, 0.25), radius, 0.6 * dx)
    body = rigid_body("light", pos, vol, rho_b, 0.6 * dx, gravity=(0.0, -G), dofs={"x": "fixed", "angle": "fixed"})
    model.add_body(body)
    model.initialise()
    times, speeds = [], []
    while model.time < 0.1 - 1e-12:
        model.step(min(model.stable_dt(0.25, 2e-3), 0.1 - model.time))
        times.append(model.time)
        speeds.append(body.rigid.velocity[1])
    t, v = np.array(times), np.array(speeds)
    assert np.all(np.isfinite(v))
    expected = (1000.0 - rho_b) * G / (rho_b + 1000.0)
    # mean acceleration over the first 20 ms (the body rises 2 mm, before drag matters: at 0.66 m/s by
    # t = 0.1 s the drag of C_d ~ 1 is a third of the net buoyancy); measured 8.54 m/s^2, -3.8 %
    k = int(np.argmin(np.abs(t - 0.02)))
    assert v[k] / t[k] == pytest.approx(expected, rel=0.10)
    # the step-to-step wobble of the explicit load dies out (measured 31 m/s^2 at the start, < 5 at the end)
    accel = np.diff(v) / np.diff(t)
    assert np.max(np.abs(np.diff(accel[-10:]))) < 0.5 * np.max(np.abs(np.diff(accel[:10])))
    assert np.all(v > 0.0)


def test_held_neutral_body_leaves_still_water_still():
    # a neutrally buoyant body held in still water: the incremental projection keeps the hydrostatic balance
    model = tank([0.4, 0.4], 0.01, water_level=0.32, compressible=False)
    pos, vol = shapes.circle((0.2, 0.16), 0.05, 0.006)
    body = rigid_body("neutral", pos, vol, 1000.0, 0.006, dofs={"x": "fixed", "y": "fixed", "angle": "fixed"})
    model.add_body(body)
    model.initialise()
    for _ in range(50):
        model.step(1e-3)
    # measured 7e-5 m/s after 200 steps; without the incremental projection 1e-2 m/s and growing
    assert model.max_speed() < 1e-3
    assert body.fluid_force()[0][1] == pytest.approx(1000.0 * G * vol.sum(), rel=0.01)



@pytest.mark.parametrize("density", [1000.0, 1700.0])
def test_a_body_that_starts_moving_in_air_feels_no_force_pulse_before_contact(density):
    # Model.initial_body_flow: the fluid starts in the flow the moving body imposes (M4 + projection).
    # A rigid cylinder (R = 0.05 m) driven down at 2.8 m/s five cells above still water: before it
    # reaches the water only air acts on it. Measured peak F / (rho_w R V^2) 0.22 (1000 kg/m^3);
    # starting the grid at rest gave 5.0 (1000 kg/m^3) and 6.8 (1700 kg/m^3), growing with density.
    from hydroelastic.verification.coupling_setup import prescribed_body
    radius, dx, speed = 0.05, 0.005, 2.8
    model = tank([0.6, 0.45], dx, water_level=0.3, compressible=True, open_top=True)
    pos, vol = shapes.circle((0.3, 0.3 + 5 * dx + radius), radius, 0.6 * dx)
    body = prescribed_body("cylinder", pos, vol, density, 0.6 * dx, [0.0, -speed])
    model.add_body(body)
    model.initialise()
    peak = 0.0
    for _ in range(12):  # 1.2 ms, 3.4 mm of the 25 mm gap
        model.step(1e-4)
        peak = max(peak, abs(body.fluid_force()[0][1]) / (1000.0 * radius * speed ** 2))
    assert peak < 0.5

# --- the paper's case through the run machinery ---------------------------------------------------

from pathlib import Path  # noqa: E402

from hydroelastic.config.loader import load_case  # noqa: E402
from hydroelastic.simulation import Interrupted, run_case  # noqa: E402

# the cylinder entry on a 1 cm grid, ring of 5 mm particles: about 20 fluid steps in 4 ms
COARSE = ["grid.dx=0.01", "bodies.0.spacing=0.005", "time.end=0.004", "output.interval=0.0004",
          "output.fields_interval=0.002", "output.figures=false"]


def _files(run_dir: Path) -> dict[str, bytes]:
    out = {"series.csv": (run_dir / "series.csv").read_bytes()}
    for p in sorted((run_dir / "fields").glob("*.vt[ip]")):
        out[p.name] = p.read_bytes()
    return out


def test_coupled_cylinder_restart_is_bitwise_identical(tmp_path):
    case = load_case("cylinder-entry", COARSE)
    straight, stopped = tmp_path / "straight", tmp_path / "stopped"
    run_case(case, straight, progress=False)
    with pytest.raises(Interrupted):
        run_case(case, stopped, progress=False, stop_after_steps=7)
    summary = run_case(case, stopped, progress=False, resume=True)
    assert summary["resumed_from"].endswith("checkpoint_000000007.h5")
    a, b = _files(straight), _files(stopped)
    assert a.keys() == b.keys() and "ring_00001.vtp" in a
    for name in a:
        assert a[name] == b[name], f"{name} differs after the restart"


def test_cylinder_entry_runs_through_the_cli_decelerates_and_rings(tmp_path):
    # docs/method.md section 8 through `hydroelastic run`, shortened to 15 ms on the quick preset's grid
    from hydroelastic.cli import main
    from hydroelastic.io.series import read_series
    import json
    out = tmp_path / "run"
    code = main(["run", "cylinder-entry", "--out", str(out), "--set", "time.end=0.015", "--quiet"])
    assert code == 0
    data = read_series(out / "series.csv")
    for column in data.values():
        assert np.all(np.isfinite(column))
    vy = data["ring.vy"]
    assert vy[0] == pytest.approx(-2.8)
    assert vy[-1] > -2.8 + 0.2          # the water has slowed the ring (measured -2.04 m/s at 15 ms)
    strains = np.column_stack([data[f"gauge{k}.strain"] for k in range(1, 13)])
    assert np.max(np.abs(strains)) > 1e-5   # the impact bends the ring (measured 1.7e-4)
    summary = json.loads((out / "summary.json").read_text())
    # a clear peak at the ring's wet ovalling mode: the SPH ring alone rings at 594 Hz (n = 2); water on
    # one side all round would lower that to 415 Hz (added-mass ratio 0.70, wet_ratio_theory), so a ring
    # a little over half submerged lies between (measured 522 Hz to 0.04 s since the case's M12 takes the
    # fluid's pressure, 490-494 Hz to 0.04-0.05 s with the grid pressure, whose dipole in the wall softened it). The
    # bounds leave 5 % below the fully wetted value for the short record's coarse spectrum; 305 Hz, what the film of
    # compressible gas in the footprint gave before numerics.body_gas_compressible = false, fails.
    assert 0.95 * 415.0 < summary["strain_dominant_frequency_hz"] < 594.0
    assert summary["solid_substeps_max"] > 10
    for name in ("ring_motion.png", "strain.png", "strain_spectrum.png", "ring_snapshots.png"):
        assert (out / "figures" / name).stat().st_size > 10_000


# --- bodies in case files: bad input answered in one line ------------------------------------------

from hydroelastic.config.loader import CaseError  # noqa: E402

BAD_BODIES = [
    (["bodies.0.center=[0.6, 0.86]"], "outside the domain"),
    (["bodies.0.material=\"steel\""], "material"),
    (['bodies.1={ name = "box", kind = "rigid", shape = "circle", center = [0.2, 0.3], radius = 0.05, '
      'spacing = 0.003, density = 500.0, dofs = { heave = "free" } }'], "unknown DOF"),
    (['bodies.1={ name = "ring", kind = "rigid", shape = "circle", center = [0.2, 0.3], radius = 0.05, '
      'spacing = 0.003, density = 500.0 }'], "duplicate body name"),
    (["bodies.0.spacing=0.02"], "coarser than 2 grid.dx"),
    (["bodies.0.outer_radius=0.05"], "must exceed inner_radius"),
    (["bodies.0.center=[0.6, 0.678, 0.1]"], "needs 2 components"),
    (["bodies.0.shape=\"sphere\""], "missing: shape 'sphere' needs center, radius"),
    (["bodies.0.kind=\"prescribed\""], "strain gauges need an elastic body"),
    (["bodies.0.density=900.0"], "the material already sets the density"),
    (["bodies.0.ring_gauges.count=0"], "count"),
    (["preset=\"fine\""], "unknown preset"),
    (["bodies.0.spacing=0.00001"], "particles"),
    (["bodies.0.contact.friction=-0.1"], "bodies.0.contact.friction = -0.1: must be at least 0"),
    (["bodies.0.contact.restitution=0.05"], "bodies.0.contact.restitution = 0.05: must be at least 0.135335"),
    (["bodies.0.contact.restitution=1.5"], "bodies.0.contact.restitution = 1.5: must be at most 1"),
    (["bodies.0.contact.modulus=0"], "bodies.0.contact.modulus = 0: must be greater than 0 (Pa)"),
    (["bodies.0.contact.stiffness=1e9"], "unknown key 'bodies.0.contact.stiffness'"),
    (['bodies.0.markers=[{ name = "tip", point = [0.6, 0.6, 0.1] }]'], "bodies.0.markers.0.point"),
    (['bodies.0.markers=[{ name = "a", point = [0.6, 0.6] }, { name = "a", point = [0.6, 0.6] }]'],
     "duplicate marker name"),
]


@pytest.mark.parametrize("overrides,message", BAD_BODIES)
def test_bad_bodies_give_one_clear_line(overrides, message):
    with pytest.raises(CaseError) as info:
        load_case("cylinder-entry", overrides)
    text = str(info.value)
    assert message in text
    assert "Traceback" not in text


def test_presets_apply_and_the_command_line_wins():
    quick = load_case("cylinder-entry")
    paper = load_case("cylinder-entry", ["preset=paper"])
    assert (quick.grid.dx, quick.bodies[0].spacing) == (0.006, 0.003)
    assert (paper.grid.dx, paper.cells) == (0.003, (400, 300, 1))
    assert paper.numerics.free_surface_particles
    mixed = load_case("cylinder-entry", ["preset=paper", "time.end=0.01"])
    assert mixed.time.end == 0.01 and mixed.grid.dx == 0.003
    # both presets ring at the ring's own frequency with these settings (docs/cases/cylinder-entry.md)
    assert (quick.time.max_dt, quick.numerics.body_gas_compressible) == (5e-5, False)
    assert (paper.time.max_dt, paper.numerics.body_gas_compressible) == (5e-5, False)
    # a plain open top: the spray no longer needs a lid that absorbs it (issue 26)
    assert not quick.boundaries.y_high.absorb_liquid and not paper.boundaries.y_high.absorb_liquid
    assert quick.numerics.fsi_pressure == paper.numerics.fsi_pressure == "fluid"


def test_fsi_pressure_is_a_case_key_that_reaches_the_model_and_a_bad_value_is_refused():
    from hydroelastic.cases.builder import build_model
    from hydroelastic.grid.boundary import BoundaryConditions
    from hydroelastic.model import Model, Numerics
    from hydroelastic.verification.coupling_setup import AIR, WATER
    assert Numerics().fsi_pressure == "grid"                # the library default: docs/method.md step 6
    assert build_model(load_case("cylinder-entry")).numerics.fsi_pressure == "fluid"
    grid_case = load_case("cylinder-entry", ["numerics.fsi_pressure=\"grid\""])
    assert build_model(grid_case).numerics.fsi_pressure == "grid"
    with pytest.raises(CaseError, match="fsi_pressure"):
        load_case("cylinder-entry", ["numerics.fsi_pressure=\"solid\""])
    grid = StaggeredGrid((4, 4), 0.1)
    with pytest.raises(ValueError, match="fsi_pressure"):
        Model(grid, BoundaryConditions.closed(), AIR, WATER, numerics=Numerics(fsi_pressure="solid"))


def test_body_slip_is_a_case_key_that_reaches_the_model():
    from hydroelastic.cases.builder import build_model
    assert not build_model(load_case("cylinder-entry")).numerics.body_slip
    assert build_model(load_case("cylinder-entry", ["numerics.body_slip=true"])).numerics.body_slip


def test_body_gas_compressible_is_a_case_key_that_reaches_the_model():
    from hydroelastic.cases.builder import build_model
    from hydroelastic.model import Numerics
    assert Numerics().body_gas_compressible                 # the library default: C-CUP's term everywhere
    assert not build_model(load_case("cylinder-entry")).numerics.body_gas_compressible  # the flagship's choice
    key = "numerics.body_gas_compressible=true"
    assert build_model(load_case("cylinder-entry", [key])).numerics.body_gas_compressible


@pytest.mark.parametrize("three_d", [False, True])
def test_near_bodies_marks_the_footprint_and_one_cell_around_it(three_d):
    from hydroelastic.fluid.phases import FOOTPRINT_THRESHOLD, near_bodies
    shape = (9, 9, 9 if three_d else 1)
    phi3 = np.zeros(shape)
    centre = (4, 4, 4 if three_d else 0)
    phi3[centre] = 0.5
    phi3[0, 0, 0] = 0.5 * FOOTPRINT_THRESHOLD  # the kernel's far tail: not a footprint
    mask = near_bodies(phi3, three_d)
    block = tuple(slice(c - 1, c + 2) for c in centre[:2]) + ((slice(3, 6),) if three_d else (slice(0, 1),))
    assert mask[block].all()
    assert mask.sum() == (27 if three_d else 9)


def test_the_pvc_ring_rings_in_air_at_its_in_vacuo_frequency_and_decay():
    """cylinder-entry's ring in compressible air at the quick preset's settings (verification ring-in-air, quick).

    Measured 2026-12-18 at 32 fluid steps per period: with M12 on the fluid's pressure
    (numerics.fsi_pressure = "fluid") the ring keeps 0.969 of its in-vacuo n = 2 decay over four
    periods and rings 1.3 % below its in-vacuo 594.4 Hz; with the grid pressure, 0.901 and 5.6 %
    low (the projection's constraint inside the footprint, an anti-stiffness). The bounds sit
    between. The run is the cached quick result that tests/test_verification.py also checks.
    """
    from conftest import quick_result
    metrics = quick_result("ring-in-air").metrics
    assert metrics["air_32_footprint_incompressible_amplitude_kept"].value > 0.95
    assert abs(metrics["air_32_footprint_incompressible_frequency_ratio"].value - 1.0) < 0.03


SOLID_ONLY = """
name = "falling-solids"
[domain]
dimension = 2
lower = [0.0, 0.0]
upper = [1.0, 1.0]
[grid]
dx = 0.05
[time]
end = 0.2
max_dt = 0.01
[[bodies]]
name = "stone"
kind = "rigid"
shape = "circle"
center = [0.3, 0.8]
radius = 0.05
spacing = 0.01
density = 2000.0
[[bodies]]
name = "ring"
kind = "elastic"
shape = "annulus"
center = [0.7, 0.8]
inner_radius = 0.08
outer_radius = 0.1
spacing = 0.005
material = "gms-rubber"
velocity = [0.5, 0.0]
ring_gauges = { count = 4, radius = 0.08 }
[output]
interval = 0.02
figures = false
"""


def test_a_solid_only_case_runs_bodies_in_vacuum(tmp_path):
    # no [[fluids]]: bodies fall freely, y = y0 - g t^2 / 2 (the rigid one exactly, the elastic one's
    # centre of mass to round-off: its internal forces sum to zero); so do the markers on them (the ring's
    # top, between two particles: it rides with the nearer one, at its offset), in m
    from hydroelastic.config.loader import loads_case
    from hydroelastic.io.series import read_series
    text = SOLID_ONLY.replace('velocity = [0.5, 0.0]', 'velocity = [0.5, 0.0]\nmarkers = [{ name = "top", point = '
                              '[0.7, 0.8985] }]').replace('density = 2000.0', 'density = 2000.0\nmarkers = '
                                                          '[{ name = "foot", point = [0.3, 0.755] }]')
    summary = run_case(loads_case(text), tmp_path, progress=False)
    assert summary["steps"] == 20
    data = read_series(tmp_path / "series.csv")
    t = data["time"]
    assert np.allclose(data["stone.y"], 0.8 - 0.5 * G * t ** 2, rtol=0, atol=1e-12)
    assert np.allclose(data["ring.y"], 0.8 - 0.5 * G * t ** 2, rtol=0, atol=1e-9)
    assert np.allclose(data["ring.x"], 0.7 + 0.5 * t, rtol=0, atol=1e-9)
    assert np.allclose(data["stone.fy"], 0.0) and "gauge1.strain" in data
    assert np.allclose(data["stone.foot_y"], 0.755 - 0.5 * G * t ** 2, rtol=0, atol=1e-12)
    assert np.allclose(data["stone.foot_x"], 0.3, rtol=0, atol=1e-12)
    assert np.allclose(data["ring.top_y"], 0.8985 - 0.5 * G * t ** 2, rtol=0, atol=1e-9)
    assert np.allclose(data["ring.top_x"], 0.7 + 0.5 * t, rtol=0, atol=1e-9)


def test_clamps_and_loads_from_the_case_file_bend_a_cantilever(tmp_path):
    # a rubber cantilever (L = 0.2 m, H = 0.02 m) clamped at its root, a tip load P: the static tip
    # deflection of Euler-Bernoulli in plane strain, P L^3 / (3 E' I): the beam oscillates about its
    # static shape (no damping), so the time-averaged drop of its centre of mass is the static one
    from hydroelastic.config.loader import loads_case
    from hydroelastic.io.series import read_series
    text = SOLID_ONLY.replace("""[[bodies]]
name = "stone"
kind = "rigid"
shape = "circle"
center = [0.3, 0.8]
radius = 0.05
spacing = 0.01
density = 2000.0
""", "").replace("""name = "ring"
kind = "elastic"
shape = "annulus"
center = [0.7, 0.8]
inner_radius = 0.08
outer_radius = 0.1
spacing = 0.005
material = "gms-rubber"
velocity = [0.5, 0.0]
ring_gauges = { count = 4, radius = 0.08 }""", """name = "beam"
kind = "elastic"
shape = "box"
lower = [0.2, 0.49]
upper = [0.44, 0.51]
spacing = 0.004
material = "gms-rubber"
gauges = [{ name = "root", point = [0.241, 0.509], direction = [1.0, 0.0] }]
clamps = [{ lower = [0.2, 0.0], upper = [0.24, 1.0] }]
loads = [{ lower = [0.435, 0.0], upper = [0.44, 1.0], force = [0.0, -0.2] }]""")
    case = loads_case(text, overrides=["domain.gravity=[0.0, 0.0]", "time.end=0.3", "output.interval=0.005"])
    run_case(case, tmp_path, progress=False)
    data = read_series(tmp_path / "series.csv")
    from hydroelastic.solid.materials import MATERIALS
    m = MATERIALS["gms-rubber"]
    e_plane = m.youngs_modulus / (1 - m.poisson_ratio ** 2)
    static = 0.2 * 0.2 ** 3 / (3 * e_plane * 0.02 ** 3 / 12)            # tip deflection, m
    # the centre of mass of a cantilever in its static shape sits 3/8 of the tip deflection down
    mean_drop = 0.5 - np.mean(data["beam.y"][data["time"] > 0.05])
    mean_drop_expected = 0.375 * static * (0.2 / 0.24) + 0.0              # only the free 0.2 m deflects
    assert mean_drop > 0
    # measured 1.11e-4 m against 1.05e-4 (+5.5 %: SPH at 5 particles across, shear deformation)
    assert mean_drop == pytest.approx(mean_drop_expected, rel=0.15)
    assert np.mean(data["root.strain"][data["time"] > 0.05]) > 0          # the top fibre at the root stretches


def test_a_rigid_body_towed_in_x_falls_freely_in_y(tmp_path):
    # dofs: x prescribed at 0.5 m/s (towed), y free under gravity, angle fixed (docs/method.md section 5)
    from hydroelastic.config.loader import loads_case
    from hydroelastic.io.series import read_series
    case = loads_case(SOLID_ONLY, overrides=['bodies.0.dofs={ x = { velocity = 0.5 }, angle = "fixed" }',
                                             "bodies.1.center=[0.7, 0.5]"])
    run_case(case, tmp_path, progress=False)
    data = read_series(tmp_path / "series.csv")
    t = data["time"]
    assert np.allclose(data["stone.x"], 0.3 + 0.5 * t, rtol=0, atol=1e-12)
    assert np.allclose(data["stone.vx"], 0.5) and np.allclose(data["stone.y"], 0.8 - 0.5 * G * t ** 2, atol=1e-12)


def test_an_stl_body_that_is_not_closed_is_one_line_of_bad_input(tmp_path, monkeypatch):
    from hydroelastic.config.loader import loads_case
    from hydroelastic.solid.mesh import write_stl
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]) * 0.1 + 0.2
    faces = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7),
             (2, 7, 6)]  # the x = 0.2 face is missing
    write_stl(tmp_path / "open.stl", np.array([[v[a], v[b], v[c]] for a, b, c in faces], dtype=float))
    monkeypatch.chdir(tmp_path)
    text = """name = "stl"
[domain]
dimension = 3
lower = [0.0, 0.0, 0.0]
upper = [0.5, 0.5, 0.5]
[grid]
dx = 0.05
[time]
end = 0.01
[[bodies]]
name = "block"
kind = "rigid"
shape = "stl"
path = "open.stl"
spacing = 0.02
density = 500.0
"""
    with pytest.raises(CaseError, match=r"bodies.0.path = \"open.stl\": not a closed surface mesh: mesh is not "
                                        r"closed \(watertight\): 4 boundary edges"):
        loads_case(text)
    with pytest.raises(CaseError, match="STL file not found"):
        loads_case(text.replace("open.stl", "missing.stl"))


def test_a_body_leaving_the_domain_stops_the_run_naming_it(tmp_path, capsys):
    # through an open floor (an outflow face: no contact there) the bodies fall out of the domain
    from hydroelastic.cli import main
    case = tmp_path / "falling.toml"
    case.write_text(SOLID_ONLY.replace("end = 0.2", "end = 1.0").replace(
        "[[bodies]]", "[boundaries]\ny_low = { type = \"outflow\" }\n[[bodies]]", 1))
    assert main(["run", str(case), "--out", str(tmp_path / "run"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # the ring (lowest point 0.7 m) reaches the floor first, at t = 0.378 s
    assert len(err) == 1 and "body 'ring' particle" in err[0] and "left the domain" in err[0]


def test_bodies_falling_on_the_walls_bounce_off_them_and_off_each_other(tmp_path):
    # the same case on its default walls, to 0.75 s: the ring lands in the corner of the floor and the right
    # wall at t = 0.38 s, the stone on the floor at 0.39 s; the ring, coming back, strikes the stone at 0.63 s
    # and pushes it to the left. The run reaches its end, each body bounces off the floor (its vertical
    # velocity turns upward), and no particle's surface overlaps a wall or the other body by more than 0.1
    # spacing (issue 32's bound; measured: at most 0.077 with a wall, 0.052 and 0.105 ring-stone, in the
    # stone's and the ring's spacing; the pair's bound is 0.15 here, its stiffness the soft ring's in series
    # with the stone's)
    from hydroelastic.config.loader import loads_case
    from hydroelastic.io.series import read_series
    summary = run_case(loads_case(SOLID_ONLY.replace("end = 0.2", "end = 0.75")), tmp_path, progress=False)
    assert summary["steps"] == 75
    data = read_series(tmp_path / "series.csv")
    first = data["time"] < 0.5
    for name in ("stone", "ring"):
        landed = int(np.argmin(data[f"{name}.y"][first]))
        assert data[f"{name}.vy"][landed - 1] < 0.0 < np.max(data[f"{name}.vy"][landed:][:5]), name
    assert np.allclose(data["stone.x"][first], 0.3, rtol=0, atol=1e-9) and np.min(data["stone.vx"]) < -0.3
    for name, contact in summary["contact"].items():
        assert 0.0 < contact["wall_overlap_max_spacings"] <= 0.1, name
        assert 0.0 < contact["body_overlap_max_spacings"] <= 0.15, name


def test_the_wet_ring_carries_the_water_added_mass_with_the_elastic_predictor():
    # numerics.elastic_predictor: the ring enters M4 with the velocity its own stresses give it over
    # the step. Quick elastic-ring-wet (h = R/5, water both sides, M12 on the grid pressure):
    # measured +2.4 % from the potential-flow ratio with it, +6.6 % without (89 % of the added mass):
    # a floor between the two. (With M12 on the fluid's pressure: -3.1 % with it and without.)
    from conftest import quick_result
    metric = quick_result("elastic-ring-wet").metrics["frequency_ratio"]
    assert abs(metric.value / metric.reference - 1.0) < 0.045


def test_the_dominant_strain_frequency_is_the_ringing_not_the_slow_deflection():
    # the paper-resolution cylinder entry: a slow deflection (15-35 Hz content in 0.1 s) that
    # decays after the impact, with weak ringing on top (291 Hz measured); a mean-only detrend
    # and a search from 2 cycles per window reported 20 Hz
    from hydroelastic.post.body_figures import strain_spectrum
    t = np.arange(0.0, 0.1, 2e-4)
    slow = 20e-6 * np.exp(-t / 0.03) + 8e-6 * np.sin(2 * np.pi * 15.0 * t)
    ring = 4e-6 * np.sin(2 * np.pi * 290.0 * t) * np.exp(-t / 0.04)
    strains = np.column_stack([slow + ring, 0.5 * slow - ring])
    strains[0] = 0.0  # impact at the first sample
    spectrum = strain_spectrum(t, strains)
    assert spectrum["dominant_hz"] == pytest.approx(290.0, rel=0.02)
    assert spectrum["warning"] is None and spectrum["cycles"] == pytest.approx(29.0, rel=0.02)


def _zero_crossing_frequency(t, x):
    """Frequency of x from its zero crossings (linear between samples): a straight line fitted to the
    crossing times against their count is half a period per crossing (averages the crossings' jitter)."""
    i = np.flatnonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)
    crossings = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return 1.0 / (2.0 * np.polyfit(np.arange(len(crossings)), crossings, 1)[0])


# a slow drift and a ringing: the thin ring of issue 29 (155 Hz) and the cylinder entry's wet n = 2 mode (485 Hz)
TWO_TONES = [(20.0, 155.0), (30.0, 485.0)]
RECORDS = [0.02, 0.03, 0.05, 0.1]  # s, sampled at the cylinder entry's output interval (2e-4 s)


@pytest.mark.parametrize("drift_hz, ring_hz", TWO_TONES)
@pytest.mark.parametrize("record", RECORDS)
def test_the_dominant_strain_frequency_is_the_ringing_of_a_two_tone_record_of_any_length(drift_hz, ring_hz, record):
    # issue 29: a 155 Hz ringing in a 0.03 s record (4.6 cycles) was skipped for a 458 Hz peak by the former
    # five-cycle rule. Drift 0.6 of the ringing's amplitude, so that the ringing owns the detrended record's
    # zero crossings. Tolerances in units of the resolution 1/T (T the window after impact):
    # * the tone, 0.1/T: the parabola through the log amplitudes of the 4x-padded Hann spectrum places an
    #   isolated tone to well under 0.01/T; the drift's and the negative frequency's leakage move it, by up to
    #   0.06/T where the ringing makes 3 cycles (measured over 16 drift phases);
    # * the zero crossings, 0.3/T: the drift's leftover after the cubic shifts each crossing by up to
    #   asin(0.6)/omega; the fitted line averages that, to 0.25/T at worst (measured, 16 phases)
    from hydroelastic.post.body_figures import RESOLVED_CYCLES, detrend_cubic, strain_spectrum
    t = np.arange(0.0, record - 1e-12, 2e-4)
    for phase in np.linspace(0.0, 2.0 * np.pi, 4, endpoint=False):
        x = 100e-6 * np.sin(2 * np.pi * ring_hz * t) + 60e-6 * np.sin(2 * np.pi * drift_hz * t + phase)
        x[0] = 0.0  # the impact at the first sample
        spectrum = strain_spectrum(t, x[:, None])
        window = spectrum["window_s"]
        assert window == pytest.approx(record, abs=6e-4)  # less the samples under IMPACT_FRACTION (up to 2)
        assert spectrum["drift_limit_hz"] == pytest.approx(2.0 / window)
        f = spectrum["dominant_hz"]
        assert abs(f - ring_hz) < 0.1 / window
        assert abs(f - _zero_crossing_frequency(t, detrend_cubic(t, x[:, None])[:, 0])) < 0.3 / window
        assert spectrum["cycles"] == pytest.approx(f * window)
        # the warning exactly where the record is too short: only 155 Hz in 0.02 s (3.0 cycles)
        assert (spectrum["warning"] is not None) == (ring_hz * window < RESOLVED_CYCLES)
        assert (spectrum["warning"] is not None) == (ring_hz == 155.0 and record == 0.02)


@pytest.mark.parametrize("drift_hz, ring_hz", TWO_TONES)
@pytest.mark.parametrize("record", [0.02, 0.03, 0.05])
def test_a_drift_larger_than_the_ringing_but_slower_than_the_drift_limit_is_not_the_dominant_frequency(
        drift_hz, ring_hz, record):
    # a drift three times the ringing making at most 1.5 cycles in the record (slower than the 1.75 cycles
    # whose leftover after the cubic peaks below the drift limit): the ringing is still the answer, to 0.1/T
    # (measured 0.06/T at worst over 16 phases). No zero crossings: the drift's leftover can exceed the ringing.
    from hydroelastic.post.body_figures import RESOLVED_CYCLES, strain_spectrum
    t = np.arange(0.0, record - 1e-12, 2e-4)
    for phase in np.linspace(0.0, 2.0 * np.pi, 4, endpoint=False):
        x = 100e-6 * np.sin(2 * np.pi * ring_hz * t) + 300e-6 * np.sin(2 * np.pi * drift_hz * t + phase)
        x[0] = 0.0
        spectrum = strain_spectrum(t, x[:, None])
        assert abs(spectrum["dominant_hz"] - ring_hz) < 0.1 / spectrum["window_s"]
        assert (spectrum["warning"] is not None) == (ring_hz * spectrum["window_s"] < RESOLVED_CYCLES)


def test_a_record_too_short_for_the_ringing_warns_instead_of_reporting_another_peak():
    # a 155 Hz ringing in 0.01 s (1.55 cycles) lies below the drift limit (204 Hz): the tallest peak above it,
    # 416 Hz, is its sidelobe (3.8 % of it). In 0.015 s (2.3 cycles) the ringing is above the limit but within
    # the window's main lobe of it (fewer than RESOLVED_CYCLES): reported, with the warning. A drift making
    # 3 cycles, three times the ringing, is the tallest peak of a 0.1 s record: reported with the warning too.
    from hydroelastic.post.body_figures import strain_spectrum
    for record, f_expected in [(0.01, None), (0.012, None), (0.015, 144.0)]:
        t = np.arange(0.0, record - 1e-12, 2e-4)
        x = 100e-6 * np.sin(2 * np.pi * 155.0 * t) + 60e-6 * np.sin(2 * np.pi * 20.0 * t + 1.0)
        x[0] = 0.0
        spectrum = strain_spectrum(t, x[:, None])
        assert "too short" in spectrum["warning"]
        if f_expected is None:
            assert spectrum["dominant_hz"] is None and spectrum["cycles"] is None
        else:  # the ringing's peak, pulled down 11 Hz (0.16/T) by the drift's main lobe it lies in
            assert spectrum["dominant_hz"] == pytest.approx(f_expected, abs=2.0)
    t = np.arange(0.0, 0.1, 2e-4)
    x = 100e-6 * np.sin(2 * np.pi * 485.0 * t) + 300e-6 * np.sin(2 * np.pi * 30.0 * t + 1.0)
    x[0] = 0.0
    spectrum = strain_spectrum(t, x[:, None])
    assert spectrum["cycles"] < 4.0 and "too short" in spectrum["warning"]


def test_floating_box_equilibrium_fit_recovers_the_level_or_fails_loudly(monkeypatch):
    """verification.coupling.equilibrium: the c of c + a exp(-b t) cos(w t + p) from noise-free samples of
    it (to 1e-8 of the level: least squares on exact data, stopped by curve_fit's tolerances), and a
    RuntimeError, never the biased plain mean, where the fit does not converge or settles outside the data."""
    import scipy.optimize

    from hydroelastic.verification.coupling import equilibrium
    t = np.linspace(0.0, 1.3, 400)  # 2.6 periods of 2 Hz: the plain mean is off by the part period
    x = 0.05 - 0.01 * np.exp(-0.8 * t) * np.cos(4 * np.pi * t + 0.3)
    assert abs(np.mean(x) - 0.05) > 1e-4
    assert equilibrium(t, x) == pytest.approx(0.05, rel=1e-8)

    def no_convergence(*args, **kwargs):
        raise RuntimeError("Optimal parameters not found: maxfev exceeded")
    monkeypatch.setattr(scipy.optimize, "curve_fit", no_convergence)
    with pytest.raises(RuntimeError, match="did not converge"):
        equilibrium(t, x)
    monkeypatch.setattr(scipy.optimize, "curve_fit", lambda *a, **k: (np.array([0.2, 0, 0, 1, 0]), None))
    with pytest.raises(RuntimeError, match="outside the range"):
        equilibrium(t, x)


@pytest.mark.parametrize("record, warned", [(0.03, False), (0.02, True)])
def test_the_summary_reports_the_strain_frequency_with_its_cycles_drift_limit_and_warning(tmp_path, record, warned):
    # body_summary's entries (what summary.json and the run log carry) and the spectrum figure, from a
    # series.csv holding the thin ring's 155 Hz ringing on a 20 Hz drift: 4.6 cycles in 0.03 s (no warning),
    # 3.0 cycles in 0.02 s (the warning)
    import json

    from hydroelastic.post.body_figures import body_summary, plot_strains
    t = np.arange(0.0, record - 1e-12, 2e-4)
    ring = 100e-6 * np.sin(2 * np.pi * 155.0 * t)
    drift = 60e-6 * np.sin(2 * np.pi * 20.0 * t + 1.0)
    drift -= drift[0]
    rows = ["time,ring.y,ring.vy,gauge1.strain,gauge2.strain"]
    for a, b, c in zip(t, ring + drift, 0.5 * drift - ring):
        rows.append(",".join(repr(float(v)) for v in (a, 0.5 - 2.8 * a, -2.8, b, c)))
    (tmp_path / "series.csv").write_text("\n".join(rows) + "\n")
    summary = json.loads(json.dumps(body_summary(tmp_path)))  # all of it JSON
    window = summary["strain_window_s"]
    assert abs(summary["strain_dominant_frequency_hz"] - 155.0) < 0.1 / window
    assert summary["strain_dominant_cycles"] == pytest.approx(summary["strain_dominant_frequency_hz"] * window)
    assert summary["strain_drift_limit_hz"] == pytest.approx(2.0 / window)
    assert (summary["strain_frequency_warning"] is not None) == warned
    made = plot_strains(tmp_path, tmp_path)
    assert [p.name for p in made] == ["strain.png", "strain_spectrum.png"]
    assert all(p.stat().st_size > 10_000 for p in made)
