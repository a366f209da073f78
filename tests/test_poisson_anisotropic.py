"""Pressure Poisson solve and projection on box cells (issue 24: a flume's 4:1 cells), 2D and 3D.

On cells of sides (hx, hy, hz) the finite-volume form of M5 puts beta / h_a^2 on the faces normal to
axis a (docs/method.md M5; :mod:`hydroelastic.fluid.poisson.operator`).  Checked here: the operator
against a loop written from that formula, its second order against manufactured solutions at a fixed
4:1 aspect ratio, the multigrid's iteration count at 4:1 and 8:1 (semi-coarsening), the projection's
divergence on box cells, and that cubic cells give the same numbers whichever way dx is passed.

Run as a script, the file prints the iteration table of docs/notes/poisson-anisotropic.md.
"""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from test_poisson import RATIO, cell_centres, face_betas, kappa_field, relative_residual

from hydroelastic.fluid.poisson import SOLVERS, apply_operator, assemble_matrix, make_solver
from hydroelastic.fluid.poisson.multigrid import MGPCGSolver, build_levels
from hydroelastic.fluid.pressure import project
from hydroelastic.grid.boundary import BoundaryConditions, Outflow, Wall, fill_scalar_halos, fill_velocity_halos
from hydroelastic.grid.staggered import FACES, StaggeredGrid
from hydroelastic.operators.staggered_ops import divergence_faces_to_centres


# --------------------------------------------------------------------------- the operator on box cells
def reference_operator(bx, by, bz, p, h, bc, kappa=None):
    """A p written out cell by cell from M5 on box cells of sides h = (hx, hy, hz) (slow, small grids).

    A face normal to axis a carries beta (p_c - p_nb) / h_a^2; dirichlet faces hold p = 0 half a cell
    out (2 beta p_c / h_a^2); periodic faces couple cell 0 with cell n-1 through face 0.
    """
    shape = p.shape
    threed = shape[2] > 1
    betas = (bx, by, bz)
    out = np.zeros(shape)
    for idx in np.ndindex(*shape):
        s = 0.0 if kappa is None else kappa[idx] * p[idx]
        for axis in range(3 if threed else 2):
            n, h2 = shape[axis], h[axis] ** 2
            for side, step in ((0, -1), (1, 1)):
                face, nb = list(idx), list(idx)
                face[axis] = idx[axis] + side
                nb[axis] = idx[axis] + step
                beta = betas[axis][tuple(face)]
                if 0 <= nb[axis] < n:
                    s += beta * (p[idx] - p[tuple(nb)]) / h2
                elif bc[axis][side] == "dirichlet":
                    s += 2.0 * beta * p[idx] / h2
                elif bc[axis][side] == "periodic" and n > 1:
                    nb[axis] %= n
                    face[axis] = 0
                    s += betas[axis][tuple(face)] * (p[idx] - p[tuple(nb)]) / h2
        out[idx] = s
    return out


BOX_OPERATOR_CASES = {
    "2d-4to1-dirichlet-top": ((7, 6, 1), (0.4, 0.1), (("neumann", "neumann"), ("neumann", "dirichlet")), False),
    "2d-1to8-periodic-x-kappa": ((7, 6, 1), (0.05, 0.4), (("periodic", "periodic"), ("dirichlet", "neumann")), True),
    "3d-three-sides-mixed": ((5, 4, 3), (0.4, 0.1, 0.2),
                             (("periodic", "periodic"), ("dirichlet", "neumann"), ("neumann", "dirichlet")), True),
    "3d-dirichlet-everywhere": ((4, 5, 3), (0.4, 0.2, 0.1), (("dirichlet", "dirichlet"),) * 3, False),
}


@pytest.mark.parametrize("case", BOX_OPERATOR_CASES)
def test_operator_on_box_cells_matches_m5(case):
    shape, h, bc, with_kappa = BOX_OPERATOR_CASES[case]
    rng = np.random.default_rng(1)
    rho = np.where(rng.random(shape) < 0.5, RATIO, 1.0)
    bx, by, bz = face_betas(rho, bc)
    kappa = kappa_field(rho) if with_kappa else None
    p = rng.standard_normal(shape)
    spacing = h + ((h[0],) if len(h) == 2 else ())
    ref = reference_operator(bx, by, bz, p, spacing, bc, kappa)
    A = assemble_matrix(bx, by, bz, h, bc, kappa)
    scale = np.abs(ref).max()
    # round-off only: the same few O(scale) terms summed in different orders
    assert np.abs((A @ p.ravel()).reshape(shape) - ref).max() <= 1e-12 * scale
    assert np.abs(apply_operator(bx, by, bz, p, h, bc, kappa) - ref).max() <= 1e-12 * scale
    assert abs(A - A.T).max() == 0.0
    assert float(p.ravel() @ (A @ p.ravel())) > 0.0
    # the per-axis factors matter: the cubic-cell operator of any one of the sides is far from it
    for hh in set(h):
        assert np.abs(apply_operator(bx, by, bz, p, hh, bc, kappa) - ref).max() > 1e-3 * scale


@pytest.mark.parametrize("case", ["2d-dirichlet-top", "3d-mixed"])
def test_cubic_cells_one_spacing_or_three_give_the_same_bits(case):
    """dx = h and dx = (h, h, h) are one operator, one hierarchy and one solve, bit for bit."""
    if case == "2d-dirichlet-top":
        shape, bc = (40, 30, 1), (("neumann", "neumann"), ("neumann", "dirichlet"))
    else:
        shape, bc = (12, 10, 9), (("periodic", "periodic"), ("neumann", "neumann"), ("neumann", "dirichlet"))
    rng = np.random.default_rng(4)
    rho = np.where(rng.random(shape) < 0.5, RATIO, 1.0)
    bx, by, bz = face_betas(rho, bc)
    b = rng.standard_normal(shape)
    h = 0.1 / 3.0  # not a power of two: the same rounding must come out either way
    np.testing.assert_array_equal(apply_operator(bx, by, bz, b, h, bc), apply_operator(bx, by, bz, b, (h, h, h), bc))
    A1, A3 = assemble_matrix(bx, by, bz, h, bc), assemble_matrix(bx, by, bz, (h, h, h), bc)
    np.testing.assert_array_equal(A1.indptr, A3.indptr)
    np.testing.assert_array_equal(A1.indices, A3.indices)
    np.testing.assert_array_equal(A1.data, A3.data)
    one = MGPCGSolver().solve(bx, by, bz, b, h, bc, rtol=1e-10)
    solver = MGPCGSolver()
    three = solver.solve(bx, by, bz, b, (h, h, h), bc, rtol=1e-10)
    full = MGPCGSolver(coarsening="full").solve(bx, by, bz, b, (h, h, h), bc, rtol=1e-10)
    assert one.iterations == three.iterations == full.iterations
    np.testing.assert_array_equal(one.p, three.p)
    np.testing.assert_array_equal(one.p, full.p)
    # cubic cells coarsen every axis with n > 1 on every level, as the hierarchy always did
    threed = shape[2] > 1
    sizes = [shape]
    while int(np.prod(sizes[-1])) > 64:
        sizes.append(tuple((n + 1) // 2 if n > 1 and (a < 2 or threed) else n for a, n in enumerate(sizes[-1])))
    assert solver.levels() == sizes


# ------------------------------------------------------------------------ manufactured solutions, 4:1
#: p exact on the box [0, L]: both satisfy their boundary condition exactly, and -div grad p = k2 p
#: with k2 = pi^2 sum 1/L_a^2 (constant beta = 1).
def _cosines(X, L):
    return np.prod([np.cos(np.pi * x / l) for x, l in zip(X, L)], axis=0)


def _sines(X, L):
    return np.prod([np.sin(np.pi * x / l) for x, l in zip(X, L)], axis=0)


MANUFACTURED_BOX = {
    # name: (exact, walls or dirichlet, box lengths (m), cells per axis for each refinement)
    "2d-neumann-4to1": (_cosines, "neumann", (4.0, 1.0), (16, 32, 64)),
    "2d-dirichlet-4to1": (_sines, "dirichlet", (4.0, 1.0), (16, 32, 64)),
    "3d-neumann-4to4to1": (_cosines, "neumann", (4.0, 4.0, 1.0), (8, 16, 32)),
    "3d-dirichlet-4to1to1": (_sines, "dirichlet", (4.0, 1.0, 1.0), (8, 16, 32)),
}


@pytest.mark.parametrize("case", MANUFACTURED_BOX)
@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_manufactured_solution_second_order_on_4to1_cells(name, case):
    exact, kind, L, sizes = MANUFACTURED_BOX[case]
    d = len(L)
    bc = ((kind, kind),) * d
    k2 = sum((np.pi / length) ** 2 for length in L)
    errors = []
    for n in sizes:  # n cells on every axis: the cells keep the box's aspect ratio (4:1) at each refinement
        shape = (n,) * d
        h = tuple(length / n for length in L)
        p_ex = exact(cell_centres(shape, L), L).reshape(shape + ((1,) if d == 2 else ()))
        beta = [np.ones(tuple(m + (a == axis) for a, m in enumerate(p_ex.shape))) for axis in range(d)]
        beta = beta + ([None] if d == 2 else [])
        info = make_solver(name).solve(*beta, k2 * p_ex, h, bc, rtol=1e-10, maxiter=400)
        # The algebraic error must be negligible against the discretisation error: a relative residual
        # <= 1e-6 bounds it by ~1e-6 ||p|| (||A^-1|| ||b|| ~ ||p|| for this lowest mode), 200x below the
        # relative discretisation error of the finest grids here (2e-4 in 2D, 8e-4 in 3D, measured).
        assert info.residual <= 1e-6, (n, info.iterations, info.residual)
        e = info.p - p_ex
        if kind == "neumann":  # zero-mean parts (the discrete mean of p_ex is 0 by symmetry anyway)
            e = e - e.mean()
        errors.append(float(np.sqrt(np.mean(e**2))))
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    # second order gives 2 up to the h^4 term (2.00-2.01 measured); +-0.2 rejects a first-order boundary
    # term, an algebraic error floor (order -> 0) and a wrong per-axis factor (no convergence at all)
    assert all(abs(o - 2.0) <= 0.2 for o in orders), (errors, orders)


# ------------------------------------------------------------------------ MGPCG on 4:1 and 8:1 cells
def layered_problem(cells, aspect, ratio, interface, seed=5, h0=0.01):
    """Water (``ratio`` times the air's density) under air on cells of sides aspect * h0 (m), walls
    and an open (dirichlet) top, a random right-hand side (all wavelengths: the hard case).

    ``interface``: "flat" at 40 % of the height, or "wavy": +-10 % of the height, one wavelength along
    x (and y in 3D).  The geometry scales with the box, so every aspect ratio sees the same density
    array (the same problem in cell indices): aspect (1, 1[, 1]) is its cubic-cell twin.
    """
    h = tuple(a * h0 for a in aspect)
    L = [n * hh for n, hh in zip(cells, h)]
    X = cell_centres(cells, L)
    level = 0.4 * L[-1]
    if interface == "wavy":
        across = np.cos(2 * np.pi * X[1] / L[1]) if len(cells) == 3 else 1.0
        level = level + 0.1 * L[-1] * np.sin(2 * np.pi * X[0] / L[0]) * across
    rho = np.where(X[-1] < level, ratio, 1.0)
    if len(cells) == 2:
        rho = rho[:, :, None]
    bc = (("neumann", "neumann"),) * (len(cells) - 1) + (("neumann", "dirichlet"),)
    bx, by, bz = face_betas(rho, bc)
    b = np.random.default_rng(seed).standard_normal(rho.shape)
    return (bx, by, bz), b, h, bc


#: (cells, aspect (hx : hy [: hz])): 2D 4:1 and 8:1 (cells long in x), 3D flat cells (hx = hy = 4 hz)
#: and long cells (hx = 4 hy = 4 hz).
ANISOTROPIC_GRIDS = {
    "2d-4to1": ((128, 96), (4, 1)),
    "2d-8to1": ((128, 96), (8, 1)),
    "3d-4to4to1": ((32, 32, 32), (4, 4, 1)),
    "3d-4to1to1": ((32, 32, 32), (4, 1, 1)),
}


#: (density ratio, interface): one density (the interface's shape plays no part then), 1000:1 flat and wavy.
DENSITIES = {"uniform": (1.0, "flat"), "1000-flat": (RATIO, "flat"), "1000-wavy": (RATIO, "wavy")}


@pytest.mark.parametrize("density", DENSITIES)
@pytest.mark.parametrize("grid", ANISOTROPIC_GRIDS)
def test_mgpcg_iterations_bounded_on_long_cells(grid, density):
    cells, aspect = ANISOTROPIC_GRIDS[grid]
    ratio, interface = DENSITIES[density]
    cubic = layered_problem(cells, (1,) * len(cells), ratio, interface)
    box = layered_problem(cells, aspect, ratio, interface)
    counts = []
    for betas, b, h, bc in (cubic, box):
        info = make_solver("mgpcg").solve(*betas, b, h, bc, rtol=1e-8, maxiter=200)
        assert info.converged, (h, info.iterations, info.residual)
        A = assemble_matrix(*betas, h, bc)
        assert relative_residual(A, b, info.p, False) <= 1.01e-8  # the solver's own check, independently
        counts.append(info.iterations)
    # Measured (docs/notes/poisson-anisotropic.md): cubic cells 11-18 iterations; the same problems on
    # 4:1 and 8:1 cells 12-22 with semi-coarsening (0.86-1.55x the cubic count) and 47-101 with the
    # full coarsening of cubic cells (2.6-9x).  So 2x the cubic count passes the semi-coarsened
    # hierarchy with margin and fails one that coarsens the weakly coupled axis (every case does).
    assert counts[1] <= 2 * counts[0], counts


def test_levels_coarsen_the_short_axes_first():
    """4:1 cells halve y only until the cells are square, then every axis (the semi-coarsened hierarchy)."""
    lv, _, _ = build_levels((64, 48, 1), (False, False, False), False, 64, (0.04, 0.01, 0.04))
    assert [tuple(int(v) for v in row[:3]) for row in lv] == [(64, 48, 1), (64, 24, 1), (64, 12, 1), (32, 6, 1),
                                                             (16, 3, 1)]
    lv, _, _ = build_levels((32, 32, 32), (False, False, False), True, 64, (0.04, 0.01, 0.01))
    assert [tuple(int(v) for v in row[:3]) for row in lv] == [(32, 32, 32), (32, 16, 16), (32, 8, 8), (16, 4, 4),
                                                             (8, 2, 2)]
    # an axis of one cell does not count: 8:1 cells with one row left coarsen x
    lv, _, _ = build_levels((64, 2, 1), (False, False, False), False, 4, (0.08, 0.01, 0.08))
    assert [tuple(int(v) for v in row[:3]) for row in lv] == [(64, 2, 1), (64, 1, 1), (32, 1, 1), (16, 1, 1),
                                                             (8, 1, 1), (4, 1, 1)]


# ------------------------------------------------------------------------ divergence and projection
def test_divergence_on_box_cells():
    """sum_a (u_a,high - u_a,low) / h_a: a linear field's divergence a + b + c exactly (up to rounding)."""
    for dim, h in ((2, (0.04, 0.01)), (3, (0.04, 0.01, 0.02))):
        grid = StaggeredGrid((6, 5, 4)[:dim], h, dimension=dim)
        vel = [grid.zeros(f) for f in FACES]
        slopes = (3.0, -5.0, 7.0)
        for a in range(dim):
            x = grid.coordinates(FACES[a])[a]  # face positions (m) along the face normal
            vel[a][...] = slopes[a] * x.reshape([-1 if d == a else 1 for d in range(3)])
        lo, hi = grid.bounds()
        div = divergence_faces_to_centres(*vel, grid.spacing, lo, hi, grid.sz)[grid.interior()]
        np.testing.assert_allclose(div, sum(slopes[:dim]), rtol=1e-12)
        # the cubic-cell formula of one side is wrong here (by 3.75 in 2D, 0.25 in 3D)
        one = divergence_faces_to_centres(*vel, h[0], lo, hi, grid.sz)[grid.interior()]
        assert np.abs(one - sum(slopes[:dim])).min() > 0.1


@pytest.mark.parametrize("dim", [2, 3])
def test_projection_on_box_cells_is_divergence_free(dim):
    """project() on 4:1 cells (walls, open top, 1000:1 wavy interface): max |div u| ~ 0 after it.

    The divergence after the projection is D(u* - dt beta G p) = D u* - dt A p: it vanishes only when
    the operator solved (beta / h_a^2) and the gradient subtracted (difference / h_a) agree per axis.
    """
    cells, h = ((48, 32), (0.04, 0.01)) if dim == 2 else ((16, 12, 12), (0.04, 0.04, 0.01))
    grid = StaggeredGrid(cells, h, dimension=dim)
    W, O = Wall(slip=True), Outflow(0.0)
    faces = [(W, W), (W, W), (W, W)]
    faces[dim - 1] = (W, O)
    bcs = BoundaryConditions(tuple(faces))
    rng = np.random.default_rng(8)
    vel = [grid.zeros(f) for f in FACES]
    for c in range(dim):
        view = vel[c][grid.interior(FACES[c])]
        view[:] = rng.uniform(-1.0, 1.0, view.shape)
    fill_velocity_halos(grid, bcs, vel, 0.0)
    X = cell_centres(cells, grid.lengths[:dim])
    across = np.cos(2 * np.pi * X[1] / grid.lengths[1]) if dim == 3 else 1.0
    level = grid.lengths[dim - 1] * (0.4 + 0.1 * np.sin(2 * np.pi * X[0] / grid.lengths[0]) * across)
    rho = grid.zeros()
    rho[grid.interior()] = np.where(X[-1] < level, RATIO, 1.0).reshape(grid.cells)
    fill_scalar_halos(grid, bcs, rho)
    lo, hi = grid.bounds()
    before = np.abs(divergence_faces_to_centres(*vel, grid.spacing, lo, hi, grid.sz)[grid.interior()]).max()
    info = project(grid, bcs, vel, rho, grid.zeros(), 1e-3, make_solver("mgpcg"), rtol=1e-12, maxiter=300)
    assert info.converged
    after = np.abs(divergence_faces_to_centres(*vel, grid.spacing, lo, hi, grid.sz)[grid.interior()]).max()
    # the residual is 1e-12 of ||div u*||_2 / dt, which leaves round-off per cell: measured 1e-12 to
    # 5e-12 of before (2D, 3D); 1e-9 of it is slack for round-off, while a per-axis mismatch of the
    # operator and the gradient leaves an O(1) fraction of before
    assert after <= 1e-9 * before, (before, after)
    assert info.max_divergence == pytest.approx(after, rel=1e-12, abs=1e-300)


# ------------------------------------------------------------------------ the table of the notes page
def iteration_table() -> str:
    """The iteration counts of docs/notes/poisson-anisotropic.md (MGPCG, rtol 1e-8) as a markdown table."""
    rows = ["| cells | aspect (hx:hy[:hz]) | density ratio | interface | full coarsening | semi-coarsening |",
            "|---|---|---|---|---|---|"]
    grids = [((128, 96), (1, 1)), ((128, 96), (4, 1)), ((128, 96), (8, 1)), ((256, 192), (8, 1)),
             ((32, 32, 32), (1, 1, 1)), ((32, 32, 32), (4, 4, 1)), ((32, 32, 32), (4, 1, 1)),
             ((32, 32, 32), (8, 8, 1))]
    for cells, aspect in grids:
        for ratio, interface in DENSITIES.values():
            betas, b, h, bc = layered_problem(cells, aspect, ratio, interface)
            its = [MGPCGSolver(coarsening=c).solve(*betas, b, h, bc, rtol=1e-8, maxiter=500).iterations
                   for c in ("full", "semi")]
            rows.append(f"| {' x '.join(map(str, cells))} | {':'.join(map(str, aspect))} | {ratio:g} | "
                        f"{interface if ratio != 1.0 else '-'} | {its[0]} | {its[1]} |")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(print(iteration_table()))
