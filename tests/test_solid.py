"""The SPH solid (docs/method.md section 4, M7-M11): kernel, neighbours, conservation, strain, plasticity, verification."""
from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import quick_result
from hypothesis import given, settings
from hypothesis import strategies as st

from hydroelastic.solid import (FailureCriterion, Material, ParticleSet, SPHSolid, annulus, box,
                                brute_force_neighbours, circle, corrected_gradient, hoppe_frequency, kernel,
                                kernel_derivative, kernel_gradient, mesh_volume, neighbour_list, polygon,
                                radial_return, rigid_rotation_velocity, ring_gauges, small_strain, sphere, stl,
                                timoshenko_ring_frequency, uniform_velocity, velocity_from_function, von_mises, weld,
                                write_stl)
from hydroelastic.solid.kernels import _dwdr, _w
from hydroelastic.solid.strain import BondGeometry, deformation_gradient, reference_neighbours
from hydroelastic.verification import PROBLEMS

RUBBER = Material(1000.0, 2.0e6, 0.3975)


def _rotation(d, angle=0.7):
    c, s = math.cos(angle), math.sin(angle)
    if d == 2:
        return np.array([[c, -s], [s, c]])
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + s * k + (1 - c) * k @ k  # Rodrigues


# --- kernel ------------------------------------------------------------------------------------

@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_integrates_to_one(dim):
    # midpoint quadrature of a C2 function on a fine lattice: error ~ (dx / h)^2 / 24 * smoothness, < 1e-4
    h = 1.0
    dx = h / (40 if dim == 2 else 16)
    axis = np.arange(-2 * h + dx / 2, 2 * h, dx)
    grid = np.stack(np.meshgrid(*[axis] * dim, indexing="ij"), axis=-1).reshape(-1, dim)
    r = np.linalg.norm(grid, axis=1)
    assert abs(np.sum(kernel(r, h, dim)) * dx ** dim - 1.0) < 1e-4
    # first moment of grad W is -I (integration by parts): the gradient is normalised with W
    moment = -np.einsum("ni,nj->ij", grid, kernel_gradient(grid, h)) * dx ** dim
    assert np.allclose(moment, np.eye(dim), atol=1e-3)


@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_gradient_antisymmetric_and_consistent(dim):
    rng = np.random.default_rng(dim)
    dx = rng.uniform(-2.2, 2.2, (200, dim))
    g = kernel_gradient(dx, 1.1)
    assert np.array_equal(g, -kernel_gradient(-dx, 1.1))  # exact: grad_a W_ab = -grad_b W_ba
    r = np.linalg.norm(dx, axis=1)
    # the compiled per-particle kernels agree with the NumPy ones to round-off
    assert np.allclose([_w(x, 1.1, dim) for x in r], kernel(r, 1.1, dim), rtol=1e-13, atol=1e-15)
    assert np.allclose([_dwdr(x, 1.1, dim) for x in r], kernel_derivative(r, 1.1, dim), rtol=1e-13, atol=1e-15)
    # dW/dr is the derivative of W (central difference, error ~ eps^2 ~ 1e-10); zero at and past 2h
    eps = 1e-5
    fd = (kernel(r + eps, 1.1, dim) - kernel(r - eps, 1.1, dim)) / (2 * eps)
    assert np.allclose(fd, kernel_derivative(r, 1.1, dim), atol=1e-8)
    assert kernel(2.2, 1.1, dim) == 0.0 and kernel_derivative(2.2, 1.1, dim) == 0.0


# --- neighbours ----------------------------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(dim=st.sampled_from([2, 3]), n=st.integers(1, 200), radius=st.floats(0.02, 0.6), seed=st.integers(0, 10 ** 6),
       clustered=st.booleans())
def test_neighbour_list_equals_brute_force(dim, n, radius, seed, clustered):
    rng = np.random.default_rng(seed)
    x = rng.random((n, dim))
    if clustered:  # duplicates and a far outlier stress the cell grid (coincident points, sparse box)
        x[: n // 3] = x[0]
        x[-1] = 50.0
    offsets, indices = neighbour_list(x, radius)
    found = [set(indices[offsets[a]:offsets[a + 1]].tolist()) for a in range(n)]
    assert found == brute_force_neighbours(x, radius)
    assert all(len(set(indices[offsets[a]:offsets[a + 1]])) == offsets[a + 1] - offsets[a] for a in range(n))


# --- shapes ----------------------------------------------------------------------------------------

def test_shapes_volumes():
    pos, vol = box([0, 0], [0.3, 0.1], 0.01)
    assert len(pos) == 300 and math.isclose(vol.sum(), 0.03, rel_tol=1e-12)
    pos, vol = annulus([0, 0], 0.09, 0.11, 0.005)
    assert math.isclose(vol.sum(), math.pi * (0.11 ** 2 - 0.09 ** 2), rel_tol=1e-12)
    r = np.linalg.norm(pos, axis=1)
    assert r.min() > 0.09 and r.max() < 0.11
    pos, vol = circle([0, 0], 0.1, 0.01)
    assert math.isclose(vol.sum(), math.pi * 0.01, rel_tol=1e-12)
    pos, vol = sphere([0, 0, 0], 0.1, 0.01)
    assert abs(vol.sum() / (4 / 3 * math.pi * 1e-3) - 1) < 0.02  # lattice cut: the surface to half a spacing
    pos, vol = polygon([[0, 0], [1, 0], [0, 1]], 0.01)
    assert abs(vol.sum() / 0.5 - 1) < 0.02


def _cube_triangles(lo, hi):
    corners = np.array([[(hi if i >> k & 1 else lo)[k] for k in range(3)] for i in range(8)], dtype=float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]  # outward
    return corners[np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])]


def _icosphere(level, radius):
    t = (1 + 5 ** 0.5) / 2
    v = [np.array(x, dtype=float) for x in [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
                                            (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]]
    v = [x / np.linalg.norm(x) for x in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        cache, refined = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = v[a] + v[b]
                v.append(m / np.linalg.norm(m))
                cache[key] = len(v) - 1
            return cache[key]

        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            refined += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = refined
    return radius * np.array(v)[np.array(f)]


def test_stl_fill_cube_and_sphere(tmp_path):
    cube = _cube_triangles([0.0, 0.0, 0.0], [0.1, 0.2, 0.15])
    write_stl(tmp_path / "cube.stl", cube, binary=False)
    pos, vol = stl(tmp_path / "cube.stl", 0.01)
    # a commensurate lattice fills the box exactly: every cell centre inside, none outside
    assert len(pos) == 10 * 20 * 15 and math.isclose(vol.sum(), 0.003, rel_tol=1e-12)
    assert pos.min() > 0.0 and np.all(pos.max(axis=0) < [0.1, 0.2, 0.15])
    ball = _icosphere(3, 0.1)  # 1280 triangles
    write_stl(tmp_path / "ball.stl", ball)  # binary
    exact = mesh_volume(*weld(ball))
    assert abs(exact / (4 / 3 * math.pi * 0.1 ** 3) - 1) < 0.01
    pos, vol = stl(tmp_path / "ball.stl", 0.01)
    assert abs(vol.sum() / exact - 1) < 0.03  # lattice cut: the surface to half a spacing
    assert np.all(np.linalg.norm(pos, axis=1) < 0.1)


def test_stl_rejects_an_open_mesh(tmp_path):
    ball = _icosphere(2, 0.1)
    write_stl(tmp_path / "open.stl", ball[:-1])  # one triangle missing: a hole
    with pytest.raises(ValueError, match="not closed"):
        stl(tmp_path / "open.stl", 0.01)
    flipped = ball.copy()
    flipped[0] = flipped[0, ::-1]  # one triangle facing inwards
    write_stl(tmp_path / "flipped.stl", flipped)
    with pytest.raises(ValueError, match="oriented"):
        stl(tmp_path / "flipped.stl", 0.01)


def test_initial_velocity_fields():
    pos, _ = annulus([0.1, 0.2], 0.05, 0.06, 0.005)
    v = rigid_rotation_velocity(pos, [0.1, 0.2], 3.0, translation=[1.0, 0.0])
    r = pos - [0.1, 0.2]
    assert np.allclose(v - [1.0, 0.0], 3.0 * np.stack([-r[:, 1], r[:, 0]], axis=1))
    p = ParticleSet.from_positions(pos, 1e-5, 1000.0, 0.005, velocities=v)
    solid = SPHSolid(p, RUBBER)
    solid.initialise()
    # a rigid rotation has no strain rate: the corrected velocity gradient is the spin alone
    assert np.allclose(solid.velocity_gradient, [[0.0, -3.0], [3.0, 0.0]], atol=1e-9)
    pos3, _ = sphere([0, 0, 0], 0.05, 0.01)
    w = np.array([0.0, 1.0, 2.0])
    assert np.allclose(rigid_rotation_velocity(pos3, [0, 0, 0], w), np.cross(w, pos3))
    assert np.array_equal(uniform_velocity(pos3, [1.0, 2.0, 3.0]), np.tile([1.0, 2.0, 3.0], (len(pos3), 1)))
    assert np.allclose(velocity_from_function(pos3, lambda x: 2.0 * x), 2.0 * pos3)


def test_thick_ring_theory_tends_to_hoppe():
    # Timoshenko-type ring: -> Hoppe as h / R -> 0, the correction growing like (h / R)^2
    args = (3.4e9, 0.38, 1700.0, 0.1)
    ratios = [timoshenko_ring_frequency(2, *args, h) / hoppe_frequency(2, *args, h) for h in (0.004, 0.008)]
    assert 0.0 < 1 - ratios[0] < 2e-3 and abs((1 - ratios[1]) / (1 - ratios[0]) - 4.0) < 0.3
    assert timoshenko_ring_frequency(3, *args, 0.02) < hoppe_frequency(3, *args, 0.02)


# --- conservation ----------------------------------------------------------------------------------

def _random_block(dim, seed, **options):
    rng = np.random.default_rng(seed)
    dx = 0.01
    pos, vol = box([0] * dim, [0.06] * dim if dim == 3 else [0.1, 0.05], dx)
    pos = pos + rng.uniform(-0.1, 0.1, pos.shape) * dx  # an irregular arrangement: no symmetry to help
    p = ParticleSet.from_positions(pos, vol * rng.uniform(0.9, 1.1, len(vol)), RUBBER.density, dx)
    p.velocities[:] = rng.normal(0.0, 0.5, pos.shape)
    return SPHSolid(p, RUBBER, **options)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("artificial_stress", [0.0, 0.3])
def test_linear_momentum_conserved(dim, artificial_stress):
    solid = _random_block(dim, 3, artificial_stress=artificial_stress)
    p = solid.particles
    start = p.momentum()
    scale = float(np.sum(p.mass * np.linalg.norm(p.velocities, axis=1)))
    for _ in range(50):
        solid.step(solid.stable_dt())
    # the pair forces are equal and opposite (stress, viscosity, artificial stress, hourglass): only
    # round-off in the pair sums remains, ~1e-16 per step relative to the momentum scale
    assert np.max(np.abs(p.momentum() - start)) < 1e-12 * scale
    force_scale = float(np.sum(p.mass * np.linalg.norm(solid.acceleration, axis=1)))
    assert np.max(np.abs(solid.pair_force_sum())) < 1e-12 * force_scale
    assert np.max(np.abs(p.velocities - p.velocities.mean(0))) > 0.0  # it did move


def test_elastic_energy_nearly_conserved_without_dissipation():
    # no viscosity, no artificial stress, no hourglass penalty (whose energy is not counted): the
    # kick-drift-kick scheme keeps kinetic + strain energy to O(dt^2); measured 5e-4 over 400 steps, bound 2e-3
    solid = _random_block(2, 5, alpha=0.0, beta=0.0, artificial_stress=0.0, hourglass=0.0)
    p = solid.particles
    p.velocities[:] = 0.05 * np.sin(40.0 * p.positions[:, ::-1])
    solid.initialise()
    e0 = p.kinetic_energy() + solid.strain_energy()
    peak_strain, worst = 0.0, 0.0
    for _ in range(400):
        solid.step(solid.stable_dt())
        peak_strain = max(peak_strain, solid.strain_energy())
        worst = max(worst, abs(p.kinetic_energy() + solid.strain_energy() - e0))
    assert peak_strain > 0.1 * e0  # energy did move into strain and back
    assert worst < 2e-3 * e0


def test_body_force_and_loads_accelerate_the_centre_of_mass():
    # internal forces cancel in pairs, so the centre of mass sees exactly g + sum F_ext / M
    solid = _random_block(2, 4, gravity=[0.0, -9.81])
    p = solid.particles
    p.external_force[:5] = [3.0, 1.0]
    momentum0 = p.momentum()
    dt = solid.stable_dt()
    for _ in range(30):
        solid.step(dt)
    expected = momentum0 + 30 * dt * (p.mass.sum() * np.array([0.0, -9.81]) + 5 * np.array([3.0, 1.0]))
    assert np.allclose(p.momentum(), expected, rtol=1e-10, atol=1e-12 * np.sum(p.mass))


def test_failed_particles_release_stress():
    m = Material(7850.0, 200e9, 0.3, yield_stress=250e6, hardening_modulus=1e9,
                 failure=FailureCriterion("plastic-strain", 0.01))
    pos, vol = box([0, 0], [0.05, 0.05], 0.005)
    p = ParticleSet.from_positions(pos, vol, m.density, 0.005)
    p.velocities[:] = pos @ np.array([[0.5, 0.0], [0.0, 0.5]]).T  # expanding: tension everywhere
    p.plastic_strain[:10] = 0.02
    solid = SPHSolid(p, m, fracture="particles")  # the per-particle model: no bonds
    solid.step(solid.stable_dt())
    assert p.failed[:10].all() and not p.failed[10:].any()
    assert np.all(p.deviatoric_stress[:10] == 0.0) and np.all(solid.pressure[:10] >= 0.0)  # no tension left
    assert np.all(solid.pressure[10:] < 0.0)  # the intact ones are in tension


def _notched_bar(v0, threshold):
    # a 2D rubber bar 0.1 x 0.02 m, 10 particles deep, a notch 3 particles deep at mid-length on top;
    # its halves thrown apart at +-v0 (a smooth step over a few spacings): a tensile wave from the middle
    m = Material(1000.0, 2.0e6, 0.3975, failure=FailureCriterion("max-principal-strain", threshold))
    dx, length, depth = 0.002, 0.1, 0.02
    pos, vol = box([-length / 2, -depth / 2], [length / 2, depth / 2], dx)
    notch = (np.abs(pos[:, 0]) < 0.6 * dx) & (pos[:, 1] > depth / 2 - 3 * dx)
    p = ParticleSet.from_positions(pos[~notch], vol[~notch], m.density, dx)
    p.velocities[:, 0] = v0 * np.tanh(p.positions[:, 0] / (2 * dx))
    return SPHSolid(p, m), 4 * length / m.sound_speed


def test_notched_bar_breaks_into_two_pieces_that_separate():
    # the stretch wave v0 / c ~ 0.012 is below the 0.02 limit away from the notch, above it at its root
    solid, t_end = _notched_bar(0.6, 0.02)
    p = solid.particles
    scale = float(np.sum(p.mass * np.linalg.norm(p.velocities, axis=1)))
    start = p.momentum()
    solid.advance(0.5 * t_end)
    count, labels = solid.fragments(min_size=5)
    assert count == 2 and solid.broken_bonds > 0
    gap_mid = _fragment_gap(p.positions, labels)
    solid.advance(0.5 * t_end)
    count, labels = solid.fragments(min_size=5)
    assert count == 2
    # the crack runs through the notch: each piece is one half of the bar
    big = np.argsort(np.bincount(labels))[::-1][:2]
    for k in big:
        side = np.sign(p.reference_positions[labels == k, 0])
        assert np.all(side == side[0])
    # they separate, at about the speed they were thrown with less the elastic energy spent
    gap_end = _fragment_gap(p.positions, labels)
    assert gap_end > gap_mid + 0.5 * p.spacing and gap_end > 2 * solid.h  # out of each other's kernel support
    speeds = [abs(float(np.mean(p.velocities[labels == k, 0]))) for k in big]
    assert min(speeds) > 0.2
    # broken pairs carry no stress, and what is left of every pair term is still equal and opposite
    assert np.max(np.abs(p.momentum() - start)) < 1e-10 * scale
    assert p.failed.any() and solid.damage().max() > 0.0


def _fragment_gap(positions, labels):
    big = np.argsort(np.bincount(labels))[::-1][:2]
    a, b = positions[labels == big[0]], positions[labels == big[1]]
    return float(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)))


def test_no_bond_breaks_below_the_threshold():
    solid, t_end = _notched_bar(0.15, 0.02)  # a quarter of the load: peak stretch well under the limit
    solid.advance(t_end)
    assert solid.broken_bonds == 0 and not solid.particles.failed.any()
    assert solid.fragments()[0] == 1


@pytest.mark.parametrize("dim", [2, 3])
def test_bonds_break_symmetrically_by_plastic_strain(dim):
    m = Material(7850.0, 200e9, 0.3, yield_stress=250e6, hardening_modulus=1e9,
                 failure=FailureCriterion("plastic-strain", 0.01))
    pos, vol = box([0] * dim, [0.05] * dim if dim == 2 else [0.04] * 3, 0.005)
    p = ParticleSet.from_positions(pos, vol, m.density, 0.005)
    p.plastic_strain[pos[:, 0] < 0.02] = 0.03  # the left part past the limit, the pairs across its edge at 0.015
    solid = SPHSolid(p, m)
    solid.step(solid.stable_dt())
    offsets, indices = solid.bonds()
    a = np.repeat(np.arange(p.n), np.diff(offsets))
    broken = solid.bond_intact == 0
    assert broken.any()
    # each broken pair is broken both ways, and only pairs with mean plastic strain above the limit
    pairs = set(zip(a[broken].tolist(), indices[broken].tolist()))
    assert all((j, i) in pairs for i, j in pairs)
    assert np.all(0.5 * (p.plastic_strain[a[broken]] + p.plastic_strain[indices[broken]]) > 0.01)
    assert solid.broken_bonds == len(pairs) // 2
    # the left part (x < 0.02 m) has lost its inner bonds: it is now loose particles, each its own piece,
    # while the rest holds together; momentum is kept with the broken pairs left out
    count, labels = solid.fragments(min_size=2)
    assert count == 1 and np.all(solid.damage()[pos[:, 0] < 0.015] == 1.0)
    p.velocities[:] = np.random.default_rng(1).normal(0.0, 1.0, p.velocities.shape)
    start, scale = p.momentum(), float(np.sum(p.mass * np.linalg.norm(p.velocities, axis=1)))
    for _ in range(5):
        solid.step(solid.stable_dt())
    assert np.max(np.abs(p.momentum() - start)) < 1e-12 * scale


# --- gradients and strain --------------------------------------------------------------------------

@pytest.mark.parametrize("dim", [2, 3])
def test_corrected_gradient_exact_for_linear_fields(dim):
    pos, vol = box([0] * dim, [0.05] * dim, 0.01) if dim == 3 else annulus([0, 0], 0.05, 0.08, 0.01)
    A = np.arange(1.0, 1.0 + dim * dim).reshape(dim, dim) / 7.0
    nbrs = neighbour_list(pos, 2.6 * 0.01)
    grad, _ = corrected_gradient(pos, pos @ A.T + 3.0, vol, nbrs, 1.3 * 0.01)
    # exact at every particle, free surfaces included (round-off only)
    assert np.max(np.abs(grad - A)) < 1e-10


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_motion_gives_zero_strain(dim):
    pos, vol = annulus([0, 0], 0.09, 0.11, 0.005) if dim == 2 else sphere([0, 0, 0], 0.05, 0.01)
    p = ParticleSet.from_positions(pos, vol, 1000.0, 0.005 if dim == 2 else 0.01)
    p.positions = pos @ _rotation(dim, 2.3).T + 0.37  # a large rotation and a translation
    eps = small_strain(p, 1.3 * p.spacing)
    assert np.max(np.abs(eps)) < 1e-6  # the bound; round-off is ~1e-14


@pytest.mark.parametrize("dim", [2, 3])
def test_uniform_strain_patch_is_exact(dim):
    pos, vol = box([0] * dim, [0.05] * dim, 0.005)
    E = np.array([[2e-3, 5e-4, -1e-4], [5e-4, -1e-3, 3e-4], [-1e-4, 3e-4, 4e-4]])[:dim, :dim]
    p = ParticleSet.from_positions(pos, vol, 1000.0, 0.005)
    p.positions = pos @ (_rotation(dim) @ (np.eye(dim) + E)).T  # stretch, then rotate the body
    eps = small_strain(p, 1.3 * 0.005)
    # affine motion: the corrected F is exact, its polar decomposition returns U = I + E to round-off
    assert np.max(np.abs(eps - E)) < 1e-10


@pytest.mark.parametrize("dim", [2, 3])
def test_cached_bond_terms_reproduce_the_deformation_gradient_bit_for_bit(dim):
    # the sub-steps' F (strain.BondGeometry, reference terms cached) against strain.deformation_gradient,
    # which evaluates the kernels afresh: same terms in the same order, so equal to the last bit
    pos, vol = annulus([0, 0], 0.05, 0.08, 0.01) if dim == 2 else box([0] * dim, [0.05] * dim, 0.01)
    p = ParticleSet.from_positions(pos, vol, 1000.0, 0.01)
    rng = np.random.default_rng(3)
    p.positions = pos @ (_rotation(dim) @ (np.eye(dim) + 0.01 * rng.normal(size=(dim, dim)))).T \
        + 1e-4 * rng.normal(size=pos.shape)  # affine plus a non-affine jitter
    h = 1.3 * 0.01
    bonds = reference_neighbours(p, h)
    geometry = BondGeometry(p, h, bonds, coefficient=2.5e7)
    assert np.array_equal(geometry.deformation_gradient(), deformation_gradient(p, h, bonds))
    mask = (rng.random(len(bonds[1])) > 0.2).astype(np.uint8)  # a fifth of the bond entries broken
    assert np.array_equal(geometry.deformation_gradient(mask, key=1), deformation_gradient(p, h, bonds, mask))
    # the hourglass weight -alpha E V0_a V0_b W(|X_ab|) / (2 |X_ab|^2) of every bond (round-off)
    a = np.repeat(np.arange(p.n), np.diff(bonds[0]))
    X = p.reference_positions[bonds[1]] - p.reference_positions[a]
    r = np.linalg.norm(X, axis=1)
    expected = -0.5 * 2.5e7 * p.reference_volumes[a] * p.reference_volumes[bonds[1]] * kernel(r, h, dim) / r ** 2
    assert np.allclose(geometry.penalty, expected, rtol=1e-13, atol=0.0)
    assert np.array_equal(geometry.vector[:, :dim], X)


def test_ring_hoop_gauges_read_uniform_expansion():
    pos, vol = annulus([0, 0], 0.095, 0.105, 0.0025)
    p = ParticleSet.from_positions(pos, vol, 1000.0, 0.0025)
    gauges = ring_gauges(p, [0, 0], 0.095, 12)
    p.positions = 1.003 * pos @ _rotation(2, 1.1).T  # expand by 0.3 %, then rotate the ring
    reading = gauges.read(small_strain(p, 1.3 * 0.0025))
    assert np.allclose(reading, 0.003, atol=1e-10)  # affine: exact hoop strain at every gauge


def test_solid_velocity_gradient_and_stress_rate_of_a_uniform_stretch():
    # a uniform stretching velocity field: every particle, surface included, gets the same strain rate
    pos, vol = box([0, 0], [0.1, 0.05], 0.005)
    p = ParticleSet.from_positions(pos, vol, RUBBER.density, 0.005)
    rate = np.array([[1e-2, 0.0], [0.0, -4e-3]])
    p.velocities[:] = pos @ rate.T
    solid = SPHSolid(p, RUBBER, artificial_stress=0.0)
    solid.initialise()
    assert np.max(np.abs(solid.velocity_gradient - rate)) < 1e-10
    dt = 1e-6
    solid._rates()
    solid._update_stress(dt)
    G = RUBBER.shear_modulus
    expected = 2 * G * dt * (rate - np.trace(rate) / 3 * np.eye(2))  # M10 with no spin
    assert np.max(np.abs(p.deviatoric_stress - expected)) < 1e-9 * np.max(np.abs(expected)) + 1e-12


# --- plasticity ------------------------------------------------------------------------------------

@pytest.mark.parametrize("dim", [2, 3])
def test_radial_return_lands_on_yield_surface(dim):
    m = Material(7850.0, 200e9, 0.3, yield_stress=250e6, hardening_modulus=20e9)
    rng = np.random.default_rng(7)
    S = rng.normal(0.0, 300e6, (500, dim, dim))
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    if dim == 3:
        S -= np.trace(S, axis1=1, axis2=2)[:, None, None] / 3 * np.eye(3)
    eps_p = rng.uniform(0.0, 0.01, 500)
    q_trial, eps0, S0 = von_mises(S), eps_p.copy(), S.copy()
    radial_return(S, eps_p, m)
    yielding = q_trial > m.yield_stress + m.hardening_modulus * eps0
    assert 50 < yielding.sum() < 500
    # on the grown yield surface to round-off; the increment is the consistency condition's
    surface = m.yield_stress + m.hardening_modulus * eps_p
    assert np.allclose(von_mises(S)[yielding], surface[yielding], rtol=1e-12)
    assert np.allclose((eps_p - eps0)[yielding], (q_trial - m.yield_stress - m.hardening_modulus * eps0)[yielding]
                       / (3 * m.shear_modulus + m.hardening_modulus), rtol=1e-12)
    # radial: the direction is kept; elastic states are untouched
    ratio = S[yielding] / S0[yielding]
    assert np.allclose(ratio, ratio[:, :1, :1], rtol=1e-10)
    assert np.array_equal(S[~yielding], S0[~yielding]) and np.array_equal(eps_p[~yielding], eps0[~yielding])


# --- time step ---------------------------------------------------------------------------------------

def test_stable_dt_scales_with_h_over_c():
    def dt(spacing, E):
        pos, vol = box([0, 0], [0.1, 0.05], spacing)
        return SPHSolid(ParticleSet.from_positions(pos, vol, 1000.0, spacing), Material(1000.0, E, 0.3)).stable_dt()

    base = dt(0.005, 2e6)
    assert math.isclose(dt(0.0025, 2e6), base / 2, rel_tol=1e-12)   # h halves
    assert math.isclose(dt(0.005, 8e6), base / 2, rel_tol=1e-12)    # c doubles
    m = Material(1000.0, 2e6, 0.3)
    assert math.isclose(base, 0.5 * 1.3 * 0.005 / m.wave_speed, rel_tol=1e-12)  # the default cfl 0.5


def test_advance_covers_dt_in_stable_substeps():
    solid = _random_block(2, 1)
    stable = solid.stable_dt()
    substeps = solid.advance(7.3 * stable)
    assert substeps == 8 and math.isclose(solid.time, 7.3 * stable, rel_tol=1e-14)


def test_clamped_particles_stay_put():
    solid = _random_block(2, 2)
    p = solid.particles
    p.clamp(p.positions[:, 0] < 0.02)
    x0 = p.positions[p.clamped].copy()
    for _ in range(20):
        solid.step(solid.stable_dt())
    assert np.array_equal(p.positions[p.clamped], x0)


# --- verification (quick) ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["oscillating-plate", "ring-vibration", "plastic-bar", "colliding-rings"])
def test_quick_verification(name):
    # each metric's tolerance is the issue's, stated with its reason where the problem is defined
    result = quick_result(name)
    assert result.metrics
    failed = {k: (m.value, m.reference, m.tolerance) for k, m in result.metrics.items() if not m.passed}
    assert not failed, f"{name}: {failed}; notes: {result.notes}"
