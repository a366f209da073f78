"""Pressure Poisson solvers (docs/method.md M5): residuals, agreement, order, iteration bounds, API contract.

M5 is discretised as the SPD (semi-)definite system A p = b with

    (A p)_c = (1/dx^2) sum_f beta_f (p_c - p_nb(f)) + kappa_c p_c,    beta = 1/rho on faces.

Every solver in :data:`SOLVERS` is tested by the registry-parametrised tests, so a newly
registered solver is checked automatically.  Residuals are measured independently of the solvers
with the scipy matrix from :func:`assemble_matrix`, which is itself checked against a plain loop
written straight from M5 on small grids.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from hydroelastic.fluid.poisson import SOLVERS, apply_operator, assemble_matrix, make_solver

RATIO = 1000.0  # water : air density ratio of the 1000:1 problems (rho_air = 1, rho_water = 1000)

NEU2 = (("neumann", "neumann"), ("neumann", "neumann"))
NEU3 = NEU2 + (("neumann", "neumann"),)


# ------------------------------------------------------------------------------------------ problems
def face_betas(rho: np.ndarray, bc) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """beta = 2 / (rho_a + rho_b) on every face (M5); boundary faces take their one cell's 1/rho.

    On a periodic axis the wrap face couples cell n-1 with cell 0 and is stored at face 0 and at
    face n alike (the solvers read face 0).
    """
    threed = rho.shape[2] > 1
    out = []
    for axis in range(3 if threed else 2):
        first = np.take(rho, [0], axis=axis)
        last = np.take(rho, [rho.shape[axis] - 1], axis=axis)
        lo, hi = (last, first) if bc[axis][0] == "periodic" else (first, last)
        pad = np.concatenate([lo, rho, hi], axis=axis)
        n = pad.shape[axis]
        a = np.take(pad, np.arange(0, n - 1), axis=axis)
        b = np.take(pad, np.arange(1, n), axis=axis)
        out.append(2.0 / (a + b))
    if not threed:
        out.append(None)
    return tuple(out)


def cell_centres(shape, lengths):
    """Cell-centre coordinate arrays (m) of a grid with the given cell counts filling the box lengths."""
    axes = [(np.arange(n) + 0.5) * (L / n) for n, L in zip(shape, lengths)]
    return np.meshgrid(*axes, indexing="ij")


def random_drops(rng, count, lengths, r_range, low=None, high=None):
    """``count`` random (centre, radius) drops inside the box (m), centres between low and high."""
    low = [0.0] * len(lengths) if low is None else low
    high = list(lengths) if high is None else high
    return [(rng.uniform(low, high), rng.uniform(*r_range)) for _ in range(count)]


def density(shape, lengths, layer=None, drops=()):
    """Cell densities (kg/m^3): air (1) with a water layer below height ``layer`` (m) and water drops."""
    threed = len(shape) == 3
    X = cell_centres(shape, lengths)
    rho = np.ones(shape)
    up = X[-1]  # the vertical axis is the last one: y in 2D, z in 3D
    if layer is not None:
        rho[up < layer] = RATIO
    for centre, radius in drops:
        r2 = sum((X[a] - centre[a]) ** 2 for a in range(len(shape)))
        rho[r2 < radius * radius] = RATIO
    return rho if threed else rho[:, :, None]


def water_layer_with_drops(nx, ny, seed=7):
    """The 1000:1 benchmark geometry on a 1 m x 0.75 m box: water in the bottom 40 %, 8 drops above.

    The geometry is in metres, so every resolution sees the same drops (resolved or not).
    """
    lengths = (1.0, 0.75)
    rng = np.random.default_rng(seed)
    drops = random_drops(rng, 8, lengths, (0.02, 0.06), low=[0.05, 0.4], high=[0.95, 0.7])
    return density((nx, ny), lengths, layer=0.4 * lengths[1], drops=drops), lengths[0] / nx


def random_blobs(shape, seed):
    """Random 1000:1 blob pattern: 12 water blobs (radius 0.06-0.18 m) in air in a unit-ish box."""
    lengths = tuple(n / shape[0] for n in shape)
    rng = np.random.default_rng(seed)
    drops = random_drops(rng, 12, lengths, (0.06, 0.18))
    return density(shape, lengths, drops=drops), lengths[0] / shape[0]


def water_layer(shape):
    """Water filling the bottom 40 % of the box under air (1000:1), box 1 m long."""
    lengths = tuple(n / shape[0] for n in shape)
    return density(shape, lengths, layer=0.4 * lengths[-1]), lengths[0] / shape[0]


def kappa_field(rho, dt=1e-3, c=340.0):
    """Compressible-gas term of M5, kappa = 1/(rho c^2 dt^2) (m/kg, as beta/dx^2), in the air only."""
    return np.where(rho < 2.0, 1.0 / (rho * c * c * dt * dt), 0.0)


def is_singular(bc, kappa):
    """The system has the constants as null space: no dirichlet face and no kappa > 0."""
    return not any("dirichlet" in sides for sides in bc) and (kappa is None or not np.any(kappa > 0))


def rhs(shape, seed):
    """A random right-hand side (all wavelengths present: the hard case for multigrid)."""
    return np.random.default_rng(seed).standard_normal(shape)


def relative_residual(A, b, p, singular):
    """||b - A p|| / ||b|| with b projected onto zero mean when A is singular (independent of the solver)."""
    b = b.ravel().copy()
    if singular:
        b -= b.mean()
    return float(np.linalg.norm(b - A @ p.ravel()) / np.linalg.norm(b))


# --------------------------------------------------------------------------- the operator itself (M5)
def reference_operator(bx, by, bz, p, dx, bc, kappa=None):
    """A p written out cell by cell from M5 (slow, for small grids): the independent check of A.

    Neumann faces carry no flux; dirichlet faces hold p = 0 half a cell out (ghost -p_c, so the face
    term is 2 beta p_c / dx^2); periodic faces couple cell 0 with cell n-1 through face 0.
    """
    shape = p.shape
    threed = shape[2] > 1
    betas = (bx, by, bz)
    out = np.zeros(shape)
    for idx in np.ndindex(*shape):
        s = 0.0 if kappa is None else kappa[idx] * p[idx]
        for axis in range(3 if threed else 2):
            n = shape[axis]
            for side, step in ((0, -1), (1, 1)):
                i = idx[axis]
                face = list(idx)
                face[axis] = i if side == 0 else i + 1
                nb = list(idx)
                nb[axis] = i + step
                beta = betas[axis][tuple(face)]
                if 0 <= nb[axis] < n:
                    s += beta * (p[idx] - p[tuple(nb)]) / dx**2
                    continue
                kind = bc[axis][side]
                if kind == "dirichlet":
                    s += 2.0 * beta * p[idx] / dx**2
                elif kind == "periodic" and n > 1:
                    nb[axis] %= n
                    face[axis] = 0
                    s += betas[axis][tuple(face)] * (p[idx] - p[tuple(nb)]) / dx**2
        out[idx] = s
    return out


OPERATOR_CASES = {
    "2d-neumann": ((7, 6, 1), NEU2, False),
    "2d-dirichlet-top": ((7, 6, 1), (("neumann", "neumann"), ("neumann", "dirichlet")), False),
    "2d-periodic-x-kappa": ((7, 6, 1), (("periodic", "periodic"), ("dirichlet", "neumann")), True),
    "3d-mixed": ((5, 4, 3), (("periodic", "periodic"), ("dirichlet", "neumann"), ("neumann", "dirichlet")),
                 True),
}


@pytest.mark.parametrize("case", OPERATOR_CASES)
def test_operator_matches_m5(case):
    shape, bc, with_kappa = OPERATOR_CASES[case]
    rng = np.random.default_rng(1)
    rho = np.where(rng.random(shape) < 0.5, RATIO, 1.0)
    bx, by, bz = face_betas(rho, bc)
    kappa = kappa_field(rho) if with_kappa else None
    p = rng.standard_normal(shape)
    dx = 0.1
    ref = reference_operator(bx, by, bz, p, dx, bc, kappa)
    A = assemble_matrix(bx, by, bz, dx, bc, kappa)
    scale = np.abs(ref).max()
    # round-off only: both sum the same few O(scale) terms in different orders
    assert np.abs((A @ p.ravel()).reshape(shape) - ref).max() <= 1e-12 * scale
    assert np.abs(apply_operator(bx, by, bz, p, dx, bc, kappa) - ref).max() <= 1e-12 * scale
    # symmetric (exactly: both triangles get the same face value) and positive on random vectors
    assert abs(A - A.T).max() == 0.0
    assert float(p.ravel() @ (A @ p.ravel())) > 0.0


# ------------------------------------------------------------------------ residual for every solver
def _problem(kind, shape, bc, with_kappa, seed):
    if kind == "layer":
        rho, dx = water_layer(shape)
    else:
        rho, dx = random_blobs(shape, seed)
    if len(shape) == 2:
        shape = shape + (1,)
    bx, by, bz = face_betas(rho, bc)
    kappa = kappa_field(rho) if with_kappa else None
    return bx, by, bz, rhs(shape, seed), dx, kappa


PER2 = (("periodic", "periodic"), ("periodic", "periodic"))
DIR2 = (("neumann", "neumann"), ("neumann", "dirichlet"))
#: name: (density pattern, cells, bc, kappa > 0?).  Odd sizes exercise the half-full coarse cells
#: and the odd periodic wrap of the multigrid hierarchy.
RESIDUAL_CASES = {
    "2d-neumann-layer": ("layer", (48, 36), NEU2, False),
    "2d-neumann-blobs": ("blobs", (45, 37), NEU2, False),
    "2d-dirichlet-layer": ("layer", (48, 36), DIR2, False),
    "2d-dirichlet-blobs": ("blobs", (41, 30), (("dirichlet", "dirichlet"), ("neumann", "dirichlet")), False),
    "2d-periodic-blobs": ("blobs", (48, 36), PER2, False),
    "2d-periodic-odd-blobs": ("blobs", (45, 33), PER2, False),
    "2d-periodic-x-layer": ("layer", (47, 36), (("periodic", "periodic"), ("neumann", "neumann")), False),
    "2d-kappa-layer": ("layer", (48, 36), NEU2, True),
    "2d-kappa-blobs": ("blobs", (45, 37), PER2, True),
    "3d-neumann-layer": ("layer", (16, 12, 14), NEU3, False),
    "3d-neumann-blobs": ("blobs", (17, 15, 13), NEU3, False),
    "3d-dirichlet-layer": ("layer", (16, 12, 14), NEU2 + (("neumann", "dirichlet"),), False),
    "3d-periodic-blobs": ("blobs", (16, 15, 13), PER2 + (("periodic", "periodic"),), False),
    "3d-kappa-blobs": ("blobs", (16, 12, 14), NEU3, True),
}


@pytest.mark.parametrize("case", RESIDUAL_CASES)
@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_residual(name, case):
    kind, shape, bc, with_kappa = RESIDUAL_CASES[case]
    bx, by, bz, b, dx, kappa = _problem(kind, shape, bc, with_kappa, seed=3)
    rtol = 1e-8
    info = make_solver(name).solve(bx, by, bz, b, dx, bc, kappa=kappa, rtol=rtol)
    singular = is_singular(bc, kappa)
    A = assemble_matrix(bx, by, bz, dx, bc, kappa)
    res = relative_residual(A, b, info.p, singular)
    assert info.converged, (info.iterations, info.residual)
    # The solver's own residual and this scipy one differ only by summation-order round-off
    # (measured < 1e-13 here): 1 % of rtol is slack enough and still fails a solver that stops
    # early or reports a residual it did not reach.
    assert res <= 1.01 * rtol, res
    assert abs(info.residual - res) <= 0.01 * rtol
    assert info.p.shape == b.shape
    if singular:  # contract: the zero-mean solution (constants are the null space)
        assert abs(info.p.mean()) <= 1e-12 * np.abs(info.p).max()


# ------------------------------------------------------------------------ singular systems
# pyamg's CG used to abort ("Indefinite matrix/preconditioner detected") on some singular closed-box
# systems, even at uniform density: the V-cycle output kept a constant (null-space) part. Seeds 3
# and 10 hit it at 100x75; PyAMGSolver now removes the mean of M r.
@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_singular_closed_box_always_converges(name):
    nx, ny = 100, 75
    beta = (np.ones((nx + 1, ny, 1)), np.ones((nx, ny + 1, 1)), None)  # uniform density
    solver = make_solver(name)
    failed = []
    for seed in range(12):
        info = solver.solve(*beta, rhs((nx, ny, 1), seed), 1.0 / nx, NEU2, rtol=1e-8)
        if not info.converged:
            failed.append((seed, info.iterations, info.residual))
    # a consistent singular SPD system has a solution: every solve must reach rtol
    assert not failed, failed


# ------------------------------------------------------------------------ MGPCG and PyAMG agree
@pytest.mark.parametrize("bc", [DIR2, NEU2], ids=["dirichlet-top", "closed-box"])
def test_mgpcg_and_pyamg_agree(bc):
    # at rtol 1e-13 pyamg's CG meets round-off (p.Ap ~ 0) on the singular box and stops with an
    # "Indefinite preconditioner" warning, by then far below the 1e-8 agreement asserted here
    rho, dx = water_layer_with_drops(64, 48)
    bx, by, bz = face_betas(rho, bc)
    b = rhs(rho.shape, 11)
    p_mg = make_solver("mgpcg").solve(bx, by, bz, b, dx, bc, rtol=1e-13, maxiter=400).p.ravel()
    p_amg = make_solver("pyamg").solve(bx, by, bz, b, dx, bc, rtol=1e-13, maxiter=400).p.ravel()
    # exact solution of the same (projected, for the closed box) system by a sparse direct solve
    A = assemble_matrix(bx, by, bz, dx, bc).tocsc()
    bb = b.ravel() - (b.mean() if bc == NEU2 else 0.0)
    if bc == NEU2:  # pin the null space: fix cell 0, then shift to zero mean
        A = A[1:, 1:]
        p_ex = np.concatenate([[0.0], spla.spsolve(A, bb[1:])])
        p_ex -= p_ex.mean()
    else:
        p_ex = spla.spsolve(A, bb)
    # Each solve reaches ||r|| / ||b|| ~ 1e-13; the error is then <= cond(A) * 1e-13 at worst
    # (cond = 1.2e6 with the dirichlet top, 5e7 for the closed box, 1000:1 on 64x48) and in
    # practice far less, because the residual CG leaves is not concentrated on the smallest
    # eigenvector: measured 3e-15 / 7e-14 between the solvers and <= 3e-11 against the direct
    # solve (itself round-off limited).  So 1e-8 (the requirement) holds with a wide
    # margin, while a solver converging to a different discrete problem (a wrong face
    # coefficient or dirichlet term) misses it by orders of magnitude.
    ref = np.linalg.norm(p_ex)
    assert np.linalg.norm(p_mg - p_amg) / np.linalg.norm(p_amg) <= 1e-8
    assert np.linalg.norm(p_mg - p_ex) / ref <= 1e-8
    assert np.linalg.norm(p_amg - p_ex) / ref <= 1e-8


# ------------------------------------------------------------------------ analytic solutions: order 2
MANUFACTURED = {
    # p exact, b = -lap p, bc; both satisfy the boundary condition exactly on the unit square
    "neumann": (lambda x, y: np.cos(np.pi * x) * np.cos(np.pi * y), 2 * np.pi**2, NEU2),
    "dirichlet": (lambda x, y: np.sin(np.pi * x) * np.sin(np.pi * y), 2 * np.pi**2,
                  (("dirichlet", "dirichlet"), ("dirichlet", "dirichlet"))),
}


@pytest.mark.parametrize("case", MANUFACTURED)
@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_manufactured_solution_second_order(name, case):
    exact, k2, bc = MANUFACTURED[case]
    errors = []
    for n in (32, 64, 128):
        x, y = cell_centres((n, n), (1.0, 1.0))
        p_ex = exact(x, y)[:, :, None]
        beta = (np.ones((n + 1, n, 1)), np.ones((n, n + 1, 1)), None)  # constant beta = 1
        info = make_solver(name).solve(*beta, k2 * p_ex, 1.0 / n, bc, rtol=1e-10, maxiter=400)
        # Only the algebraic error has to be negligible here (whether every solve reaches rtol is
        # the business of the tests above; pyamg's singular-system abort leaves ~2e-7 on 128^2):
        # a relative residual <= 1e-6 bounds the algebraic error by 2e-6 ||p|| (||A^-1|| ||b|| =
        # 2 ||p|| for this mode), 25x below the 5e-5 relative discretisation error on 128^2.
        assert info.residual <= 1e-6, (n, info.iterations, info.residual)
        e = info.p - p_ex
        if case == "neumann":  # zero-mean parts (the discrete mean of p_ex is 0 by symmetry anyway)
            e = e - e.mean()
        errors.append(float(np.sqrt(np.mean(e**2))))
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    # A second-order scheme gives 2 up to the h^4 term (about 2.00 here); +-0.2 rejects both a
    # first-order boundary treatment (order ~1) and an algebraic error floor (order -> 0).
    assert all(abs(o - 2.0) <= 0.2 for o in orders), (errors, orders)


# ------------------------------------------------------------------------ MGPCG iteration bound
#: Measured 2026-12-14 (MGPCG nu=1, rtol 1e-8, the geometry of water_layer_with_drops, seed 7):
#:   closed box      100x75: 13   400x300: 14   800x600: 15
#:   dirichlet top   100x75: 17   400x300: 18   800x600: 18
#: The bound is ~1.5x the measured maximum (18 -> 27) so that harmless changes (smoother order,
#: rounding) pass, but losing the multigrid preconditioner (hundreds of iterations) fails.
ITERATION_BOUND = 27
ITERATION_SIZES = ((100, 75), (400, 300), (800, 600))


@pytest.mark.parametrize("bc", [NEU2, DIR2], ids=["closed-box", "dirichlet-top"])
def test_mgpcg_iterations_do_not_grow(bc):
    solver = make_solver("mgpcg")
    counts = {}
    for nx, ny in ITERATION_SIZES:  # one solve per size keeps the 800x600 case to ~1 s
        rho, dx = water_layer_with_drops(nx, ny)
        bx, by, bz = face_betas(rho, bc)
        info = solver.solve(bx, by, bz, rhs(rho.shape, 5), dx, bc, rtol=1e-8, maxiter=200)
        assert info.converged
        counts[(nx, ny)] = info.iterations
    assert max(counts.values()) <= ITERATION_BOUND, counts
    # mesh independence: 64x the cells may cost at most 1.5x the iterations
    assert counts[(800, 600)] <= 1.5 * counts[(100, 75)], counts


# ------------------------------------------------------------------------ API contract
def _small_problem(bc=DIR2, shape=(40, 30)):
    rho, dx = water_layer_with_drops(*shape)
    bx, by, bz = face_betas(rho, bc)
    return bx, by, bz, rhs(rho.shape, 2), dx


@pytest.mark.parametrize("bc", [DIR2, NEU2], ids=["dirichlet-top", "closed-box"])
@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_warm_start_from_solution(name, bc):
    bx, by, bz, b, dx = _small_problem(bc)
    solver = make_solver(name)
    cold = solver.solve(bx, by, bz, b, dx, bc, rtol=1e-10)
    assert cold.converged and cold.iterations > 3
    # a solution 100x tighter than asked already meets rtol: no iteration may be spent
    warm = solver.solve(bx, by, bz, b, dx, bc, x0=cold.p, rtol=1e-8)
    assert warm.iterations == 0 and warm.converged
    assert np.allclose(warm.p, cold.p, rtol=0.0, atol=1e-12 * np.abs(cold.p).max())
    if bc == NEU2:  # singular: a constant in x0 is invisible to A and must not survive
        shifted = solver.solve(bx, by, bz, b, dx, bc, x0=cold.p + 5.0, rtol=1e-8)
        assert shifted.converged and shifted.iterations == 0
        assert abs(shifted.p.mean()) <= 1e-12 * np.abs(cold.p).max()
    # a nearby start (solution + 1e-6 relative smooth error) needs fewer iterations than a cold one
    x, y = cell_centres(b.shape[:2], (1.0, 0.75))
    x0 = cold.p + 1e-6 * np.abs(cold.p).max() * np.cos(np.pi * x)[:, :, None]
    near = solver.solve(bx, by, bz, b, dx, bc, x0=x0, rtol=1e-8)
    ref = solver.solve(bx, by, bz, b, dx, bc, rtol=1e-8)
    assert near.converged and near.iterations < ref.iterations


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_not_converged_when_maxiter_too_small(name):
    bx, by, bz, b, dx = _small_problem()
    info = make_solver(name).solve(bx, by, bz, b, dx, DIR2, rtol=1e-12, maxiter=2)
    assert not info.converged
    assert info.iterations <= 2
    assert info.residual > 1e-12
    A = assemble_matrix(bx, by, bz, dx, DIR2)
    # the reported residual is the true one of the returned p (round-off apart)
    assert info.residual == pytest.approx(relative_residual(A, b, info.p, False), rel=1e-6)


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_zero_rhs_gives_zero(name):
    bx, by, bz, b, dx = _small_problem()
    info = make_solver(name).solve(bx, by, bz, np.zeros_like(b), dx, DIR2)
    assert info.converged and info.iterations == 0 and not np.any(info.p)


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_bad_shapes_raise(name):
    solver = make_solver(name)
    nx, ny, nz = 8, 6, 4
    b2 = np.ones((nx, ny, 1))
    bx2, by2 = np.ones((nx + 1, ny, 1)), np.ones((nx, ny + 1, 1))
    with pytest.raises(ValueError):
        solver.solve(np.ones((nx, ny, 1)), by2, None, b2, 0.1, NEU2)  # beta_x one face short
    with pytest.raises(ValueError):
        solver.solve(bx2, np.ones((nx, ny, 1)), None, b2, 0.1, NEU2)  # beta_y one face short
    b3 = np.ones((nx, ny, nz))
    bx3, by3 = np.ones((nx + 1, ny, nz)), np.ones((nx, ny + 1, nz))
    with pytest.raises(ValueError):
        solver.solve(bx3, by3, None, b3, 0.1, NEU3)  # 3D needs beta_z
    with pytest.raises(ValueError):
        solver.solve(bx3, by3, np.ones((nx, ny, nz)), b3, 0.1, NEU3)  # beta_z one face short
    with pytest.raises(ValueError):
        solver.solve(bx2, by2, None, b2, 0.1, (("neumann", "wall"), ("neumann", "neumann")))
    with pytest.raises(ValueError):
        solver.solve(bx2, by2, None, b2, 0.1, (("periodic", "neumann"), ("neumann", "neumann")))


def test_registry():
    assert {"mgpcg", "pyamg"} <= set(SOLVERS)
    for name in SOLVERS:
        assert callable(make_solver(name).solve)
    with pytest.raises(ValueError, match="unknown Poisson solver"):
        make_solver("no-such-solver")
