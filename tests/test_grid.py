"""The staggered grid (shapes, coordinates, cell_index) and halo filling for every boundary kind, 2D and 3D.

Layout: docs/grid.md. Storage index = logical index + halo; cell ``I`` has its low
face at storage ``I`` and its high face at ``I + 1``. A 2D grid has nz = 1 and no z halo.
Halo values are checked by the property each boundary condition stands for, e.g. at a
no-slip wall the mean of the first ghost and the first interior tangential value is the
wall velocity, so the velocity interpolated to the wall is the wall velocity.
"""
from __future__ import annotations

import numpy as np
import pytest

from hydroelastic.grid.boundary import (ABSORB_CELLS, BoundaryConditions, Inflow, Outflow, Periodic, Wall,
                                        absorb_liquid, absorbs_liquid, fill_scalar_halos, fill_velocity_halos)
from hydroelastic.grid.staggered import CENTRE, FACES, HALO, XFACE, YFACE, ZFACE, StaggeredGrid

# Halo values are sums/differences of two float64 numbers of order 1 (2 U - u):
# exact up to one rounding of the subtraction, so a few ulps of order-1 numbers.
EXACT = 1e-14

G = HALO


def _grid(dim: int) -> StaggeredGrid:
    """Small grid with different counts per axis (so swapped axes show up)."""
    if dim == 2:
        return StaggeredGrid((5, 4), 0.1, origin=(-0.2, 0.3), dimension=2)
    return StaggeredGrid((5, 4, 3), 0.1, origin=(-0.2, 0.3, 1.0), dimension=3)


def _random_velocity(grid: StaggeredGrid, seed: int = 0):
    """Face velocities with random values everywhere (halos too, so stale halos are not mistaken for fills)."""
    rng = np.random.default_rng(seed)
    vel = [rng.uniform(-1.0, 1.0, grid.shape(f)) for f in FACES]
    if grid.dimension == 2:
        vel[2][:] = 0.0
    return vel


def _take(a: np.ndarray, axis: int, index, grid: StaggeredGrid | None = None, loc: str = CENTRE):
    """The plane ``index`` normal to ``axis``; with ``grid``, only its interior points along the other axes.

    Halo corners (halo along two axes) are written by the fill of the later axis, so the
    one-axis properties below hold on the interior of the other axes.
    """
    sl = list(grid.interior(loc)) if grid is not None else [slice(None)] * 3
    sl[axis] = index
    return a[tuple(sl)]


def _plane(a: np.ndarray, axis: int, grid: StaggeredGrid, loc: str):
    """index -> interior part of plane ``index`` of ``a`` normal to ``axis``."""
    return lambda index: _take(a, axis, index, grid, loc)


def _bcs_on_axis(dim: int, axis: int, low, high, other=None) -> BoundaryConditions:
    """Conditions ``low``/``high`` on ``axis``; free-slip walls (or ``other``) elsewhere."""
    other = other or Wall(slip=True)
    faces = [[other, other] for _ in range(3)]
    faces[axis] = [low, high]
    return BoundaryConditions(tuple(tuple(f) for f in faces))


DIMS_AXES = [(2, 0), (2, 1), (3, 0), (3, 1), (3, 2)]
IDS = ["2d-x", "2d-y", "3d-x", "3d-y", "3d-z"]


# ---------------------------------------------------------------------------------------- grid basics
@pytest.mark.parametrize("dim", [2, 3])
def test_shapes_per_location(dim):
    grid = _grid(dim)
    nx, ny, nz = grid.cells
    gz = G if dim == 3 else 0
    assert grid.halo == (G, G, gz)
    assert grid.sz == (1 if dim == 3 else 0)
    assert grid.shape(CENTRE) == (nx + 2 * G, ny + 2 * G, nz + 2 * gz)
    assert grid.shape(XFACE) == (nx + 1 + 2 * G, ny + 2 * G, nz + 2 * gz)
    assert grid.shape(YFACE) == (nx + 2 * G, ny + 1 + 2 * G, nz + 2 * gz)
    assert grid.shape(ZFACE) == (nx + 2 * G, ny + 2 * G, nz + 1 + 2 * gz)
    for loc in (CENTRE,) + FACES:
        z = grid.zeros(loc)
        assert z.shape == grid.shape(loc) and z.dtype == np.float64 and not z.any()
        # interior: all cells; faces: both boundary faces included
        sub = z[grid.interior(loc)]
        expect = list(grid.cells)
        if loc != CENTRE:
            expect[FACES.index(loc)] += 1
        assert sub.shape == tuple(expect)
    assert grid.ncells == nx * ny * nz
    assert grid.cell_volume == pytest.approx(0.1 ** dim, rel=EXACT)


def test_2d_grid_has_one_cell_in_z_and_rejects_more():
    grid = StaggeredGrid((4, 3), 0.5)
    assert grid.cells == (4, 3, 1) and grid.shape(ZFACE)[2] == 2
    with pytest.raises(ValueError):
        StaggeredGrid((4, 3, 2), 0.5, dimension=2)
    with pytest.raises(ValueError):
        StaggeredGrid((4, 3), -0.5)


@pytest.mark.parametrize("dim", [2, 3])
def test_coordinates_of_centres_and_faces(dim):
    grid = _grid(dim)
    dx = grid.dx
    for a in range(3):
        h = grid.halo[a]
        # centres: logical cell i at x0 + (i + 1/2) dx, storage index i + h
        xc = grid.coordinates(CENTRE)[a]
        i = np.arange(grid.shape(CENTRE)[a]) - h
        np.testing.assert_allclose(xc, grid.origin[a] + (i + 0.5) * dx, rtol=0, atol=EXACT)
        # faces normal to a: logical face i at x0 + i dx; storage index of cell I's low face is I
        xf = grid.coordinates(FACES[a])[a]
        i = np.arange(grid.shape(FACES[a])[a]) - h
        np.testing.assert_allclose(xf, grid.origin[a] + i * dx, rtol=0, atol=EXACT)
        if grid.dimension == 3 or a < 2:
            lo, hi = h, h + grid.cells[a]
            assert xf[lo] == pytest.approx(grid.origin[a], abs=EXACT)
            assert xf[hi] == pytest.approx(grid.origin[a] + grid.lengths[a], abs=EXACT)
            # cell I lies between its faces I and I + 1
            np.testing.assert_allclose(xc[lo:hi], 0.5 * (xf[lo:hi] + xf[lo + 1:hi + 1]), atol=EXACT)
        # faces along the other axes sit at the centre coordinates
        for f in FACES:
            if f != FACES[a]:
                np.testing.assert_array_equal(grid.coordinates(f)[a], xc)
    # interior mesh of the x-faces runs from the low wall to the high wall
    X, Y, Z = grid.mesh(XFACE)
    assert X.shape == grid.zeros(XFACE)[grid.interior(XFACE)].shape
    assert X[0, 0, 0] == pytest.approx(grid.origin[0], abs=EXACT)
    assert X[-1, 0, 0] == pytest.approx(grid.origin[0] + grid.lengths[0], abs=EXACT)
    assert Y[0, 0, 0] == pytest.approx(grid.origin[1] + 0.5 * dx, abs=EXACT)


@pytest.mark.parametrize("dim", [2, 3])
def test_cell_index(dim):
    grid = _grid(dim)
    dx, o = grid.dx, grid.origin
    # the centre of every cell maps to its own storage index
    xs = grid.mesh(CENTRE)
    for idx in np.ndindex(*grid.cells):
        point = tuple(xs[a][idx] for a in range(dim))
        assert grid.cell_index(point) == tuple(idx[a] + grid.halo[a] for a in range(3))
    # a point just inside the low corner of logical cell (2, 1[, 1]) belongs to it
    logical = (2, 1, 1 if dim == 3 else 0)
    point = tuple(o[a] + (logical[a] + 1e-6) * dx for a in range(dim))
    assert grid.cell_index(point) == tuple(logical[a] + grid.halo[a] for a in range(3))
    # outside the domain: clamped to the nearest interior cell
    far = tuple(o[a] - 10.0 for a in range(dim))
    assert grid.cell_index(far) == tuple(grid.halo)
    far = tuple(o[a] + 10.0 + grid.lengths[a] for a in range(dim))
    assert grid.cell_index(far) == tuple(grid.halo[a] + grid.cells[a] - 1 for a in range(3))


# ---------------------------------------------------------------------------------------- walls
@pytest.mark.parametrize("dim,axis", DIMS_AXES, ids=IDS)
def test_no_slip_wall(dim, axis):
    grid = _grid(dim)
    lo_v = [0.0, 0.0, 0.0]
    hi_v = [0.0, 0.0, 0.0]
    for c in range(3):  # a wall moves only along itself
        if c != axis:
            lo_v[c] = 0.3 + 0.1 * c
            hi_v[c] = -0.7 + 0.2 * c
    bcs = _bcs_on_axis(dim, axis, Wall(slip=False, velocity=tuple(lo_v)), Wall(slip=False, velocity=tuple(hi_v)))
    vel = _random_velocity(grid)
    fill_velocity_halos(grid, bcs, vel, t=0.0)
    h, n = grid.halo[axis], grid.cells[axis]
    for c in range(dim):
        a = vel[c]
        P = _plane(a, axis, grid, FACES[c])
        if c == axis:
            # no flow through: the normal face velocity on the wall is zero, ghost faces odd about it
            assert np.all(P(h) == 0.0) and np.all(P(h + n) == 0.0)
            for m in range(1, h + 1):
                np.testing.assert_allclose(P(h - m), -P(h + m), atol=EXACT)
                np.testing.assert_allclose(P(h + n + m), -P(h + n - m), atol=EXACT)
        else:
            # tangential: ghost = 2 U_wall - mirror, so the value interpolated to the wall is U_wall
            wall_lo = 0.5 * (P(h - 1) + P(h))
            wall_hi = 0.5 * (P(h + n - 1) + P(h + n))
            np.testing.assert_allclose(wall_lo, lo_v[c], atol=EXACT)
            np.testing.assert_allclose(wall_hi, hi_v[c], atol=EXACT)
            for m in range(h):
                np.testing.assert_allclose(P(h - 1 - m), 2 * lo_v[c] - P(h + m), atol=EXACT)
                np.testing.assert_allclose(P(h + n + m), 2 * hi_v[c] - P(h + n - 1 - m),
                                           atol=EXACT)


@pytest.mark.parametrize("dim,axis", DIMS_AXES, ids=IDS)
def test_free_slip_wall(dim, axis):
    grid = _grid(dim)
    bcs = _bcs_on_axis(dim, axis, Wall(slip=True), Wall(slip=True))
    vel = _random_velocity(grid, seed=1)
    fill_velocity_halos(grid, bcs, vel, t=0.0)
    h, n = grid.halo[axis], grid.cells[axis]
    for c in range(dim):
        a = vel[c]
        P = _plane(a, axis, grid, FACES[c])
        if c == axis:  # normal velocity zero on the wall, odd reflection
            assert np.all(P(h) == 0.0) and np.all(P(h + n) == 0.0)
            for m in range(1, h + 1):
                np.testing.assert_array_equal(P(h - m), -P(h + m))
                np.testing.assert_array_equal(P(h + n + m), -P(h + n - m))
        else:  # tangential mirrored even: zero normal derivative at the wall (no shear stress)
            for m in range(h):
                np.testing.assert_array_equal(P(h - 1 - m), P(h + m))
                np.testing.assert_array_equal(P(h + n + m), P(h + n - 1 - m))


def test_wall_cip_gradients_reflect_consistently():
    """The carried CIP gradient of an even-reflected value is odd along the wall normal, and vice versa."""
    grid = _grid(2)
    rng = np.random.default_rng(3)
    bcs = BoundaryConditions(((Wall(slip=True), Wall(slip=False, velocity=(0.0, 0.4, 0.0))),
                              (Wall(slip=True), Wall(slip=True)), (Wall(slip=True), Wall(slip=True))))
    vel = _random_velocity(grid, seed=4)
    grads = [rng.uniform(-1, 1, (3,) + grid.shape(f)) for f in FACES]
    fill_velocity_halos(grid, bcs, vel, 0.0, grads=grads)
    h, n = G, grid.cells[0]
    j = grid.interior(YFACE)[1]  # interior rows only: the y fill later writes the corners
    v, gv = vel[1][:, j], grads[1][:, :, j]  # v is tangential to the x walls
    # low x: free slip, v even -> dv/dx odd, dv/dy even
    np.testing.assert_array_equal(gv[0][h - 1], -gv[0][h])
    np.testing.assert_array_equal(gv[1][h - 1], gv[1][h])
    # high x: no slip, v odd about 0.4 -> dv/dx even, dv/dy odd
    np.testing.assert_allclose(0.5 * (v[h + n] + v[h + n - 1]), 0.4, atol=EXACT)
    np.testing.assert_array_equal(gv[0][h + n], gv[0][h + n - 1])
    np.testing.assert_array_equal(gv[1][h + n], -gv[1][h + n - 1])


# ---------------------------------------------------------------------------------------- inflow / outflow
def _inflow_profile(t: float):
    """A time-dependent inflow velocity (m/s): ramps and swirls."""
    return (0.5 + 2.0 * t, -0.25 * t, 0.1 + t * t)


@pytest.mark.parametrize("dim,axis", DIMS_AXES, ids=IDS)
@pytest.mark.parametrize("t", [0.0, 0.75])
def test_inflow_time_dependent(dim, axis, t):
    grid = _grid(dim)
    bcs = _bcs_on_axis(dim, axis, Inflow(velocity=_inflow_profile), Outflow())
    vel = _random_velocity(grid, seed=2)
    fill_velocity_halos(grid, bcs, vel, t=t)
    U = _inflow_profile(t)
    h = grid.halo[axis]
    for c in range(dim):
        a = vel[c]
        P = _plane(a, axis, grid, FACES[c])
        if c == axis:
            # the inflow face carries the normal velocity u(t); the halo extends it
            np.testing.assert_array_equal(P(h), U[c])
            for m in range(1, h + 1):
                np.testing.assert_array_equal(P(h - m), U[c])
        else:
            # tangential: the value interpolated to the inflow face is the inflow's tangential u(t)
            np.testing.assert_allclose(0.5 * (P(h - 1) + P(h)), U[c], atol=EXACT)
    # a later time gives the later velocity (the profile is evaluated at t, not frozen)
    fill_velocity_halos(grid, bcs, vel, t=t + 1.0)
    np.testing.assert_array_equal(_take(vel[axis], axis, h), _inflow_profile(t + 1.0)[axis])


@pytest.mark.parametrize("dim,axis", DIMS_AXES, ids=IDS)
def test_outflow_zero_gradient(dim, axis):
    grid = _grid(dim)
    bcs = _bcs_on_axis(dim, axis, Outflow(pressure=5.0), Outflow(pressure=5.0))
    vel = _random_velocity(grid, seed=5)
    fill_velocity_halos(grid, bcs, vel, t=0.0)
    h, n = grid.halo[axis], grid.cells[axis]
    for c in range(dim):
        a = vel[c]
        P = _plane(a, axis, grid, FACES[c])
        if c == axis:
            # open face = its inner neighbour (zero normal gradient); halo = constant extension
            np.testing.assert_array_equal(P(h), P(h + 1))
            np.testing.assert_array_equal(P(h + n), P(h + n - 1))
            for m in range(1, h + 1):
                np.testing.assert_array_equal(P(h - m), P(h))
                np.testing.assert_array_equal(P(h + n + m), P(h + n))
        else:
            for m in range(h):
                np.testing.assert_array_equal(P(h - 1 - m), P(h))
                np.testing.assert_array_equal(P(h + n + m), P(h + n - 1))
    # the pressure equation sees the open faces as dirichlet
    kinds = bcs.pressure_bc(dim)
    assert kinds[axis] == ("dirichlet", "dirichlet")


@pytest.mark.parametrize("dim,axis", DIMS_AXES, ids=IDS)
def test_absorbing_open_face_takes_the_liquid_of_its_cells_and_reports_its_volume(dim, axis):
    """Outflow(absorb_liquid=True) on the high face only: its ABSORB_CELLS layers go to 0, nothing else changes."""
    grid = _grid(dim)
    bcs = _bcs_on_axis(dim, axis, Outflow(pressure=0.0), Outflow(pressure=0.0, absorb_liquid=True))
    assert absorbs_liquid(bcs) and not absorbs_liquid(_bcs_on_axis(dim, axis, Outflow(), Outflow()))
    rng = np.random.default_rng(3)
    phi = rng.uniform(0.0, 1.0, grid.shape())
    grad = rng.uniform(-1.0, 1.0, (3,) + grid.shape())
    before, grad_before = phi.copy(), grad.copy()
    h, n = grid.halo[axis], grid.cells[axis]
    layers = list(grid.interior())
    layers[axis] = slice(h + n - ABSORB_CELLS, h + n)
    layers = tuple(layers)
    expected = float(np.sum(before[layers])) * grid.cell_volume
    removed = absorb_liquid(grid, bcs, phi, grad)
    assert removed == pytest.approx(expected, rel=1e-14)
    assert np.all(phi[layers] == 0.0) and np.all(grad[(slice(None),) + layers] == 0.0)
    untouched = np.ones(grid.shape(), dtype=bool)
    untouched[layers] = False
    np.testing.assert_array_equal(phi[untouched], before[untouched])
    np.testing.assert_array_equal(grad[:, untouched], grad_before[:, untouched])
    # a second call finds nothing left to take
    assert absorb_liquid(grid, bcs, phi, grad) == 0.0


# ---------------------------------------------------------------------------------------- periodic
@pytest.mark.parametrize("dim,axis", DIMS_AXES, ids=IDS)
def test_periodic_halo_is_copy_of_opposite_interior(dim, axis):
    grid = _grid(dim)
    P = Periodic()
    bcs = _bcs_on_axis(dim, axis, P, P)
    vel = _random_velocity(grid, seed=6)
    fill_velocity_halos(grid, bcs, vel, t=0.0)
    h, n = grid.halo[axis], grid.cells[axis]
    for c in range(dim):
        a = vel[c]
        P = _plane(a, axis, grid, FACES[c])
        if c == axis:
            # face n is face 0 (the same physical face); halo faces wrap with period n
            np.testing.assert_array_equal(P(h + n), P(h))
            for m in range(1, h + 1):
                np.testing.assert_array_equal(P(h - m), P(h + n - m))
                np.testing.assert_array_equal(P(h + n + m), P(h + m))
        else:
            for m in range(h):
                np.testing.assert_array_equal(P(h - 1 - m), P(h + n - 1 - m))
                np.testing.assert_array_equal(P(h + n + m), P(h + m))
    # a scalar wraps the same way
    s = np.random.default_rng(7).uniform(size=grid.shape())
    fill_scalar_halos(grid, bcs, s)
    for m in range(h):
        np.testing.assert_array_equal(_take(s, axis, h - 1 - m), _take(s, axis, h + n - 1 - m))
        np.testing.assert_array_equal(_take(s, axis, h + n + m), _take(s, axis, h + m))
    assert bcs.pressure_bc(dim)[axis] == ("periodic", "periodic")


def test_periodic_on_one_side_only_is_rejected():
    bcs = _bcs_on_axis(2, 0, Periodic(), Wall())
    with pytest.raises(ValueError):
        bcs.validate(2)


@pytest.mark.parametrize("dim", [2, 3])
def test_scalar_halos_zero_gradient_at_walls(dim):
    grid = _grid(dim)
    bcs = BoundaryConditions.closed()
    s = np.random.default_rng(8).uniform(size=grid.shape())
    fill_scalar_halos(grid, bcs, s)
    for axis in range(dim):
        h, n = grid.halo[axis], grid.cells[axis]
        for m in range(h):
            np.testing.assert_array_equal(_take(s, axis, h - 1 - m), _take(s, axis, h + m))
            np.testing.assert_array_equal(_take(s, axis, h + n + m), _take(s, axis, h + n - 1 - m))


def test_2d_has_no_z_halo_and_w_stays_zero():
    grid = _grid(2)
    vel = _random_velocity(grid)
    w_before = vel[2].copy()
    fill_velocity_halos(grid, BoundaryConditions.closed(slip=False), vel, 0.0)
    np.testing.assert_array_equal(vel[2], w_before)
    assert vel[0].shape[2] == 1


def test_corner_halo_of_two_no_slip_walls():
    """In a corner the ghost is reflected across both walls: the doubly reflected value."""
    grid = _grid(2)
    U = 0.6
    bcs = BoundaryConditions(((Wall(), Wall()), (Wall(), Wall(velocity=(U, 0.0, 0.0))), (Wall(), Wall())))
    vel = _random_velocity(grid, seed=9)
    fill_velocity_halos(grid, bcs, vel, 0.0)
    u = vel[0]
    h, ny = G, grid.cells[1]
    # u ghost row above the lid averaged with the last interior row gives U, including the x halo columns
    np.testing.assert_allclose(0.5 * (u[:, h + ny, 0] + u[:, h + ny - 1, 0]), U, atol=EXACT)


@pytest.mark.parametrize("on_axis", [True, False])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_compiled_halo_fill_matches_the_numpy_reference_bit_for_bit(axis, on_axis):
    """The compiled halo fill writes exactly what the numpy slice version writes, every mode pair."""
    from hydroelastic.grid.boundary import _fill_axis, _fill_axis_numpy

    rng = np.random.default_rng(axis + 3 * on_axis)
    g, n = 2, 5
    shape = [7, 6, 4]
    shape[axis] = n + 2 * g + (1 if on_axis else 0)
    modes = ("even", "odd", "copy", "periodic")
    for m0 in modes:
        for m1 in modes:
            if (m0 == "periodic") != (m1 == "periodic"):
                continue
            a = rng.standard_normal(shape)
            before, b = a.copy(), a.copy()
            _fill_axis(a, axis, g, n, on_axis, (m0, m1), (0.3, -1.7))
            _fill_axis_numpy(b, axis, g, n, on_axis, (m0, m1), (0.3, -1.7))
            assert np.array_equal(a, b), (m0, m1)
            assert not np.array_equal(a, before)  # the halo was written


@pytest.mark.parametrize("periodic", [False, True])
def test_halos_wider_than_the_axis_are_filled_from_the_interior_alone(periodic):
    """Two cells across (fewer than the halo is wide, as in a 3D wave tank's narrow strip): the third halo
    layer's mirror lies in the other side's halo. The fill must take it from there once that is filled,
    so no value left in a halo before the fill survives it. Along y the storage holds, for cells (a, b),
    b b a | a b | b a a (even) or b a b | a b | a b a (periodic)."""
    grid = StaggeredGrid((5, 2, 4), 0.1, dimension=3)
    bcs = _bcs_on_axis(3, 1, Periodic(), Periodic()) if periodic else _bcs_on_axis(3, 1, Wall(), Wall())
    stale = np.random.default_rng(3)
    inside = np.zeros(grid.shape(), bool)
    inside[grid.interior()] = True
    results = []
    for _ in range(2):
        phi = np.where(inside, np.random.default_rng(7).uniform(size=grid.shape()), 0.0)
        grad = np.where(inside, 1.0, 0.0) * np.ones((3, 1, 1, 1))
        phi[~inside] = stale.uniform(size=np.count_nonzero(~inside))  # different stale values each time
        grad[:, ~inside] = stale.uniform(size=(3, np.count_nonzero(~inside)))
        fill_scalar_halos(grid, bcs, phi, grad)
        results.append((phi, grad))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])
    column = results[0][0][G + 1, :, G + 1]
    a, b = column[G], column[G + 1]
    want = [b, a, b, a, b, a, b, a] if periodic else [b, b, a, a, b, b, a, a]
    np.testing.assert_array_equal(column, want)
