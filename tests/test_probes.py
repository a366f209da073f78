"""Probes (io/probes.py): point sampling and the liquid front / height detection behind the Ghia and the
Martin & Moyce comparisons, on fields whose answer is known in closed form.

Sampling is bi-/trilinear interpolation of the storage points: exact (to round-off) for fields linear in
each coordinate (a + b x + c y + d z + e xy ...), and for x^2 half-way between two points off by
exactly dx^2 / 4, the interpolation error of a parabola. The front is the first 0.5 crossing of phi along
the probe's line, found by linear interpolation between cell centres: exact for a linear ramp.
Tolerances are round-off: 100 eps of the field's scale.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from hydroelastic.grid.staggered import CENTRE, FACES, StaggeredGrid
from hydroelastic.io.probes import Probe, sample

EPS = np.finfo(float).eps
TOL = 100 * EPS


def _fill(grid, location, f):
    return f(*np.meshgrid(*grid.coordinates(location), indexing="ij"))


def _grid(dim):
    # an origin off zero and a dx that is not a power of two: no lucky exact arithmetic
    return StaggeredGrid((12, 10, 8)[:dim], 0.07, origin=(0.3, -0.2, 0.1)[:dim], dimension=dim)


def _inside(grid, rng, count):
    lo = np.array(grid.origin[:grid.dimension])
    hi = lo + np.array(grid.lengths[:grid.dimension])
    return lo + (hi - lo) * rng.uniform(0.05, 0.95, (count, grid.dimension))


@pytest.mark.parametrize("dim, location", [(2, loc) for loc in (CENTRE, *FACES[:2])]
                         + [(3, loc) for loc in (CENTRE, *FACES)])
def test_sampling_is_exact_for_multilinear_fields(dim, location):
    grid = _grid(dim)
    f = (lambda x, y, z: 1.5 + 2.0 * x - 3.0 * y + 0.7 * x * y) if dim == 2 else \
        (lambda x, y, z: 1.5 + 2.0 * x - 3.0 * y + 4.0 * z + 0.7 * x * y - 0.4 * y * z + 0.9 * x * y * z)
    array = _fill(grid, location, f)
    rng = np.random.default_rng(7)  # fixed points: the same every run
    for point in _inside(grid, rng, 25):
        full = tuple(point) + (grid.origin[2] + 0.5 * grid.dx,) * (3 - dim)
        assert sample(grid, array, location, full) == pytest.approx(f(*full), rel=0, abs=TOL * 10)


def test_sampling_a_parabola_midway_is_off_by_dx_squared_over_four():
    grid = _grid(2)
    array = _fill(grid, CENTRE, lambda x, y, z: x * x)
    xs = grid.coordinates(CENTRE)[0]
    z = grid.origin[2] + 0.5 * grid.dx
    for i in range(3, 12):
        mid = 0.5 * (xs[i] + xs[i + 1])
        assert sample(grid, array, CENTRE, (mid, 0.1, z)) - mid * mid == pytest.approx(grid.dx ** 2 / 4, rel=1e-9)


def _model(grid, phi=None):
    vel = [_fill(grid, FACES[c], lambda x, y, z, c=c: (0.5 + x, -2.0 + 3.0 * y, 0.25 - z)[c]) for c in range(3)]
    return SimpleNamespace(grid=grid, pressure=_fill(grid, CENTRE, lambda x, y, z: 1e5 - 9810.0 * y),
                           density=_fill(grid, CENTRE, lambda x, y, z: 1000.0 + 0 * x),
                           phi_liquid=_fill(grid, CENTRE, phi or (lambda x, y, z: 0.5 + 0 * x)), velocity=vel)


@pytest.mark.parametrize("dim", [2, 3])
def test_point_probes_read_pressure_velocity_and_speed(dim):
    grid = _grid(dim)
    model = _model(grid)
    point = (0.61, 0.17, 0.33)[:dim]  # a 2D probe names two coordinates; the z of the cell centre is added
    x, y, z = point + (grid.origin[2] + 0.5 * grid.dx,) * (3 - dim)
    u = np.array([0.5 + x, -2.0 + 3.0 * y, 0.25 - z][:dim])
    assert Probe("p", "pressure", point).measure(model) == pytest.approx(1e5 - 9810.0 * y, rel=TOL)
    assert Probe("rho", "density", point).measure(model) == pytest.approx(1000.0, rel=TOL)
    for c, axis in enumerate("xyz"):
        want = u[c] if c < dim else 0.0
        assert Probe("u", f"velocity_{axis}", point).measure(model) == pytest.approx(want, rel=TOL, abs=TOL)
    assert Probe("s", "speed", point).measure(model) == pytest.approx(np.linalg.norm(u), rel=TOL)


def _ramp(axis, front, width):
    """phi falling linearly from 1 to 0 over ``width`` (m) around ``front`` along ``axis``."""
    return lambda x, y, z: np.clip(0.5 - ((x, y, z)[axis] - front) / width, 0.0, 1.0)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("front", [0.4123, 0.7, 0.9871, 0.3 + 0.07 * 6.5])  # the last one on a cell centre
def test_liquid_front_is_the_half_crossing_of_a_linear_ramp(dim, front):
    grid = _grid(dim)
    model = _model(grid, _ramp(0, front, 0.25))
    start = (0.35, 0.1, 0.3)[:dim]
    assert Probe("front", "liquid_front", start).measure(model) == pytest.approx(front, rel=0, abs=TOL)


@pytest.mark.parametrize("dim", [2, 3])
def test_liquid_height_runs_up_the_last_axis(dim):
    grid = _grid(dim)
    axis, height = dim - 1, (0.31, 0.47)[dim - 2]
    model = _model(grid, _ramp(axis, height, 0.3))
    start = (0.5, -0.15, 0.12)[:dim]
    assert Probe("h", "liquid_height", start).measure(model) == pytest.approx(height, rel=0, abs=TOL)


def test_front_is_the_first_crossing_beyond_the_probe_and_the_wall_when_all_is_liquid():
    grid = _grid(2)
    # liquid up to x = 0.5, gas, then a second body of liquid from x = 0.85 to the wall
    model = _model(grid, lambda x, y, z: np.where((x < 0.5) | (x > 0.85), 1.0, 0.0))
    xs = grid.coordinates(CENTRE)[0]
    # between the last liquid centre and the first gas centre the crossing is half-way (phi 1 -> 0)
    last = xs[(xs < 0.5) & (xs > 0.3)].max()
    assert Probe("f", "liquid_front", (0.31, 0.1)).measure(model) == pytest.approx(last + 0.5 * grid.dx, abs=TOL)
    # a probe starting in the second body finds no crossing: the front is at the wall x = 0.3 + 12 dx
    wall = grid.origin[0] + grid.lengths[0]
    assert Probe("f", "liquid_front", (0.9, 0.1)).measure(model) == pytest.approx(wall, abs=TOL)
    model_full = _model(grid, lambda x, y, z: 1.0 + 0 * x)
    assert Probe("f", "liquid_front", (0.31, 0.1)).measure(model_full) == pytest.approx(wall, abs=TOL)
