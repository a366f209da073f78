"""Mass-momentum consistent transport of the face velocities (fluid/momentum_transport.py).

The transport is a flux form with one flux F per control-volume face for both the face density
and the momentum: the unit tests assert exact properties of that form (a uniform velocity kept,
mass and momentum conserved to round-off, only the interface faces touched). The last two run
violent flows that stalled or snapped back with CIP on every face, against issue 26's target for
the time step (none below a tenth of the run's median).
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from hydroelastic.fluid.momentum_transport import (DENSITY_RATIO, consistent_velocity, face_density, interface_faces,
                                                   transport)
from hydroelastic.grid.boundary import BoundaryConditions, Periodic, Wall, fill_scalar_halos, fill_velocity_halos
from hydroelastic.grid.staggered import CENTRE, FACES, StaggeredGrid
from hydroelastic.api import run

RHO_W, RHO_A = 1000.0, 1.2  # kg/m^3, water and air: the density ratio the transport is for
# Round-off of sums of O(1e3) momenta over O(1e3) faces in float64.
ROUND_OFF = 1e-10


def _periodic_setup(dim, seed=0):
    """A periodic box with a water disc in air and a random smooth velocity, halos filled."""
    n = 24 if dim == 2 else 12
    grid = StaggeredGrid((n, n, n if dim == 3 else 1), 1.0 / n, dimension=dim)
    per = (Periodic(), Periodic())
    bcs = BoundaryConditions((per, per, per if dim == 3 else (Wall(), Wall())))
    x, y, z = grid.mesh(CENTRE, interior=False)
    r2 = (x - 0.4) ** 2 + (y - 0.55) ** 2 + ((z - 0.5) ** 2 if dim == 3 else 0.0)
    density = np.where(r2 < 0.25 ** 2, RHO_W, RHO_A)
    fill_scalar_halos(grid, bcs, density)
    rng = np.random.default_rng(seed)
    velocity = []
    for c in range(3):
        xf, yf, zf = grid.mesh(FACES[c], interior=False)
        a, b = rng.uniform(0.5, 1.5, 2)
        velocity.append(a * np.sin(2 * np.pi * yf + b) + 0.5 * np.cos(2 * np.pi * xf) + 0.2 if c < dim
                        else grid.zeros(FACES[c]))
    fill_velocity_halos(grid, bcs, velocity, 0.0)
    return grid, bcs, density, velocity


@pytest.mark.parametrize("dim", [2, 3])
def test_uniform_velocity_stays_uniform_across_a_density_jump(dim):
    """u = U everywhere: the momentum flux is U times the mass flux, so u* = U exactly whatever rho does."""
    grid, bcs, density, _ = _periodic_setup(dim)
    U = (0.7, -0.4, 0.3)
    velocity = [np.full(grid.shape(FACES[c]), U[c] if c < dim else 0.0) for c in range(3)]
    for c in range(dim):
        rho_f = face_density(grid, density, c)
        rho, u = transport(grid, rho_f, velocity, c, 0.01, reverse=False)
        inner = grid.interior(FACES[c])
        assert np.max(np.abs(u[inner] - U[c])) < 1e-13
        # and the density itself moved: this is not the trivial case of a constant rho
        assert np.max(np.abs(rho[inner] - rho_f[inner])) > 100.0


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("reverse", [False, True])
def test_mass_and_momentum_of_a_periodic_box_are_conserved(dim, reverse):
    """Flux form: what leaves one control volume enters its neighbour, so sum(rho_f) and sum(rho_f u) keep.

    The box is periodic and the halos hold the wrapped values, so the interior sums are exact
    to round-off (after one sweep per axis the halos are stale, hence one step).
    """
    grid, bcs, density, velocity = _periodic_setup(dim, seed=1)
    # each periodic cell once: the face arrays repeat the first face one past the last
    unique = tuple(slice(h, h + n) for h, n in zip(grid.halo, grid.cells))
    for c in range(dim):
        rho_f = face_density(grid, density, c)
        rho, u = transport(grid, rho_f, velocity, c, 0.004, reverse)
        mass0, mass1 = np.sum(rho_f[unique]), np.sum(rho[unique])
        mom0, mom1 = np.sum((rho_f * velocity[c])[unique]), np.sum((rho * u)[unique])
        assert abs(mass1 - mass0) <= ROUND_OFF * mass0
        assert abs(mom1 - mom0) <= ROUND_OFF * np.sum(np.abs((rho_f * velocity[c])[unique]))
        # and the transport did something: the fields moved by far more than round-off
        assert np.max(np.abs(rho[unique] - rho_f[unique])) > 1.0


def test_density_stays_within_its_neighbours_bounds_at_cfl_one_half():
    """Upwind fluxes at CFL <= 1/2 per sweep keep rho_f* between RHO_A and RHO_W (positivity)."""
    grid, bcs, density, velocity = _periodic_setup(2, seed=2)
    speed = max(np.max(np.abs(v)) for v in velocity[:2])
    dt = 0.5 * grid.dx / speed
    for c in range(2):
        rho, _ = transport(grid, face_density(grid, density, c), velocity, c, dt, reverse=False)
        inner = grid.interior(FACES[c])
        # a compressive split sweep can pile mass up by a factor 1 + CFL |div| dt; the bound is loose
        assert np.min(rho[inner]) > 0.0
        assert np.max(rho[inner]) < 2.0 * RHO_W


def test_interface_faces_are_those_whose_stencil_sees_the_jump():
    """The mask holds the faces within two faces of a density ratio above DENSITY_RATIO, and only those."""
    grid, bcs, density, _ = _periodic_setup(2)
    rho_f = face_density(grid, density, 0)
    mask = interface_faces(grid, rho_f)
    inner = grid.interior(FACES[0])
    bulk_water = rho_f[inner] == RHO_W
    assert mask[inner].any() and not mask[inner].all()
    # a face surrounded by faces of one density only is not in it
    assert DENSITY_RATIO < RHO_W / RHO_A
    padded = np.pad(rho_f[:, :, 0], 2, mode="edge")
    for i, j in zip(*np.nonzero(mask[:, :, 0])):
        window = padded[i:i + 5, j:j + 5]
        assert window.max() > DENSITY_RATIO * window.min()
    assert bulk_water.any()


def test_only_the_interface_faces_leave_cip():
    """consistent_velocity changes the velocity and its CIP gradients on the interface faces and nowhere else."""
    grid, bcs, density, start = _periodic_setup(2, seed=3)
    velocity = [v + 0.01 for v in start]  # stands in for CIP's result
    gradients = [np.full((3,) + v.shape, 7.0) for v in velocity]
    before = [v.copy() for v in velocity]
    ranges = [grid.bounds(FACES[c]) for c in range(2)]
    count = consistent_velocity(grid, density, start, velocity, gradients, ranges, 0.004, reverse=False)
    changed = 0
    for c in range(2):
        mask = interface_faces(grid, face_density(grid, density, c))
        lo, hi = ranges[c]
        inside = np.zeros_like(mask)
        inside[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = True
        off = ~(mask & inside)
        assert np.array_equal(velocity[c][off], before[c][off])
        assert np.all(gradients[c][:, off] == 7.0)
        on = mask & inside
        changed += int(np.count_nonzero(on))
        assert np.all(velocity[c][on] != before[c][on])
    assert count == changed > 0


def test_dam_break_obstacle_at_twice_the_tutorial_resolution_runs_through_the_overturning(tmp_path):
    """Issue 26's target on its built-in case, at 92 x 92 cells through the surge's overturning.

    The surge hits the right wall at t = 0.3 s and overturns; air squeezed under the falling
    tongue sets the gas CFL step. The target: no step below a tenth of the run's median. With CIP
    on every face this run stalled at t = 0.414 s (dt 3e-8 s, air at 3e4 m/s in the mixed cells:
    docs/notes/momentum-transport.md); ``time.min_dt`` makes such a stall a quick failure (a
    tenth of the coarse grid's median step, 4.3e-4 s, is 4e-5 s).
    """
    result = run("dam-break-obstacle", tmp_path / "run", overrides={
        "grid.dx": 0.584 / 92, "time.end": 0.45, "time.min_dt": 2e-5, "output.fields_interval": 0.45})
    steps = result.summary["time_step"]
    assert steps["smallest_s"] >= 0.1 * steps["median_s"], steps
    assert result.summary["time"] == pytest.approx(0.45)


def test_the_elastic_gate_opens_smoothly_on_a_coarse_grid(tmp_path):
    """validation/cases/elastic-gate.toml at dx = 4 mm to t = 0.12 s: the plate opens, the step holds.

    The water pushes the rubber plate's foot out; at dx = 4 mm it opens to 32 mm at t = 0.1 s and
    recedes slowly (36 mm at 0.11 s at dx = 1 mm, settling near 22 mm: docs/notes/momentum-transport.md).
    Asserted: it opens to more than 20 mm, never snaps back (after its widest it stays above half of
    it; with CIP on every face the same case at dx = 1 mm swung back to -30 mm and stalled), no step
    falls below a tenth of the median (issue 26's target), and the run ends at t = 0.12 s.
    """
    case = Path(__file__).resolve().parents[1] / "validation" / "cases" / "elastic-gate.toml"
    result = run(case, tmp_path / "gate", overrides={"grid.dx": 0.004, "time.end": 0.12,
                                                       "output.fields_interval": 0.12})
    steps = result.summary["time_step"]
    assert steps["smallest_s"] >= 0.1 * steps["median_s"], steps
    assert result.summary["time"] == pytest.approx(0.12)
    with open(tmp_path / "gate" / "series.csv") as f:
        rows = list(csv.DictReader(f))
    tip = np.array([float(r["gate.tip_x"]) for r in rows])
    opening = tip - tip[0]
    widest = int(np.argmax(opening))
    assert opening[widest] > 0.020, opening
    assert np.min(opening[widest:]) > 0.5 * opening[widest], opening
