"""The body set-up (cases/bodies.py): a case's ``[[bodies]]`` tables become particles whose count, volume,
mass, centre, velocities, inertia, clamps and loads are those of the shape, checked against closed forms.

Tolerances are round-off (the closed forms are exact for these particle fills: the box lattice tiles
the box, the circle's and annulus's layer volumes sum to the exact areas by construction, and the layers
are equally spaced in angle, so their first moments vanish), stated as a few hundred eps of the quantity.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydroelastic.cases.bodies import build_bodies
from hydroelastic.config.loader import builtin_case_text, loads_case

EPS = np.finfo(float).eps
RTOL = 200 * EPS  # sums over up to ~10^3 particles of terms of one sign: a few hundred eps

BODIES = """
[[bodies]]
name = "plate"
kind = "rigid"
shape = "box"
lower = [0.2, 0.2]
upper = [0.32, 0.26]
spacing = 0.006
density = 500.0
velocity = [1.0, -0.5]
angular_velocity = 2.0

[[bodies]]
name = "disk"
kind = "rigid"
shape = "circle"
center = [0.7, 0.4]
radius = 0.05
spacing = 0.005
density = 1000.0

[[bodies]]
name = "beam"
kind = "elastic"
shape = "box"
lower = [0.9, 0.3]
upper = [1.1, 0.32]
spacing = 0.004
material = "mild-steel"
clamps = [{ lower = [0.89, 0.29], upper = [0.905, 0.33] }]
loads = [{ lower = [1.095, 0.29], upper = [1.11, 0.33], force = [0.0, -150.0] }]
"""


@pytest.fixture(scope="module")
def bodies():
    # cylinder-entry: a 1.2 m x 0.9 m tank at dx 6 mm with its elastic PVC ring (annulus), plus three bodies
    case = loads_case(builtin_case_text("cylinder-entry") + BODIES, "cylinder-entry + bodies")
    return {b.name: b for b in build_bodies(case)}, {s.name: s for s in case.bodies}


def test_every_body_is_built_in_case_order(bodies):
    built, specs = bodies
    assert list(built) == ["ring", "plate", "disk", "beam"]
    assert [built[n].kind for n in built] == ["elastic", "rigid", "rigid", "elastic"]


def test_box_fills_its_area_with_a_lattice_and_carries_the_rigid_motion(bodies):
    """20 x 10 particles of 6 mm on 0.12 m x 0.06 m; mass rho A; centre the box's; every particle moves with
    v + w x (x - c); the rigid body's inertia is the lattice's sum m r^2 = M (a^2 (1 - 1/nx^2) + b^2 (1 - 1/ny^2)) / 12
    and its momenta M v and I w."""
    plate = bodies[0]["plate"]
    p = plate.particles
    a, b, nx, ny, rho, v, w = 0.12, 0.06, 20, 10, 500.0, np.array([1.0, -0.5]), 2.0
    assert p.n == nx * ny
    np.testing.assert_allclose(np.sum(p.reference_volumes), a * b, rtol=RTOL)
    mass = rho * a * b
    np.testing.assert_allclose(np.sum(p.mass), mass, rtol=RTOL)
    centre = np.array([0.26, 0.23])
    np.testing.assert_allclose(p.centre_of_mass(), centre, rtol=RTOL)
    arm = p.positions - centre
    np.testing.assert_allclose(p.velocities, v + w * np.column_stack([-arm[:, 1], arm[:, 0]]), rtol=0, atol=RTOL)
    rigid = plate.rigid
    np.testing.assert_allclose(rigid.mass, mass, rtol=RTOL)
    np.testing.assert_allclose(rigid.position, centre, rtol=RTOL)
    inertia = mass * (a * a * (1 - 1 / nx ** 2) + b * b * (1 - 1 / ny ** 2)) / 12.0
    np.testing.assert_allclose(rigid.inertia, inertia, rtol=RTOL)
    np.testing.assert_allclose(rigid.velocity, v, rtol=RTOL)
    np.testing.assert_allclose(rigid.angular_momentum(), inertia * w, rtol=RTOL)


def test_circle_has_the_disk_area_mass_and_centre(bodies):
    disk = bodies[0]["disk"]
    p = disk.particles
    area = math.pi * 0.05 ** 2
    # a centre particle and round(R / s - 1/2) = 10 layers 2 pi r / s apart at r = k R / 10.5
    layers = [max(1, round(2 * math.pi * k * (0.05 / 10.5) / 0.005)) for k in range(1, 11)]
    assert p.n == 1 + sum(layers)
    np.testing.assert_allclose(np.sum(p.reference_volumes), area, rtol=RTOL)
    np.testing.assert_allclose(np.sum(p.mass), 1000.0 * area, rtol=RTOL)
    np.testing.assert_allclose(p.centre_of_mass(), [0.7, 0.4], rtol=RTOL)
    assert np.all(np.hypot(*(p.positions - [0.7, 0.4]).T) <= 0.05)
    np.testing.assert_array_equal(p.velocities, 0.0)
    np.testing.assert_allclose(disk.rigid.mass, 1000.0 * area, rtol=RTOL)


def test_ring_is_the_annulus_of_the_case_with_its_gauges_and_probes(bodies):
    """cylinder-entry's PVC ring: R 60-75 mm (5 layers of 3 mm), rho 1700, all at -2.8 m/s; 12 gauges on
    the inner face and 12 probes one kernel support outside the outer face, from the lowest point."""
    ring = bodies[0]["ring"]
    p = ring.particles
    area = math.pi * (0.075 ** 2 - 0.06 ** 2)
    np.testing.assert_allclose(np.sum(p.reference_volumes), area, rtol=RTOL)
    np.testing.assert_allclose(np.sum(p.mass), 1700.0 * area, rtol=RTOL)
    np.testing.assert_allclose(p.centre_of_mass(), [0.6, 0.678], rtol=RTOL)
    r = np.hypot(*(p.positions - [0.6, 0.678]).T)
    assert np.all((r > 0.06) & (r < 0.075))
    assert len(np.unique(np.round(r, 12))) == 5  # five layers of 3 mm
    np.testing.assert_array_equal(p.velocities, np.tile([0.0, -2.8], (p.n, 1)))
    assert ring.gauge_names == [f"gauge{k}" for k in range(1, 13)]
    assert ring.surface_names == [f"p{k}" for k in range(1, 13)]
    radii = np.hypot(*(ring.surface_points - [0.6, 0.678]).T)
    assert np.all(radii > 0.075) and np.ptp(radii) < 1e-12
    np.testing.assert_allclose(ring.surface_points[0], [0.6, 0.678 - radii[0]], rtol=0, atol=1e-12)


def test_clamp_holds_its_particles_and_the_load_is_shared_by_mass(bodies):
    """The beam's left column is clamped (all components fixed, at rest); the right column carries the total
    load, shared in proportion to the particle masses (the shares sum to one: total force exact)."""
    built, specs = bodies
    p = built["beam"].particles
    x = p.reference_positions
    left, right = x[:, 0] < 0.905, x[:, 0] > 1.095
    assert left.sum() == right.sum() == 5  # 50 x 5 particles of 4 mm: one column each
    assert np.array_equal(p.clamped, left)
    np.testing.assert_array_equal(p.velocities[left], 0.0)
    np.testing.assert_allclose(np.sum(p.external_force, axis=0), [0.0, -150.0], rtol=RTOL, atol=0)
    np.testing.assert_array_equal(p.external_force[~right], 0.0)
    np.testing.assert_allclose(p.external_force[right, 1], -150.0 * p.mass[right] / p.mass[right].sum(), rtol=RTOL)
    np.testing.assert_allclose(np.sum(p.mass), 7850.0 * 0.2 * 0.02, rtol=RTOL)
