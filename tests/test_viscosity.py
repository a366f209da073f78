"""The viscous stress with variable viscosity and the Smagorinsky eddy viscosity (fluid/viscosity.py)
against manufactured solutions: exact for the fields the stencils must reproduce to round-off, and
second-order convergent for a smooth field whose exact value is written down here.

The discrete operators are central differences on the staggered grid, O(dx^2): the viscous term
(1/rho) div[mu (grad u + grad u^T)] is exact (to round-off) for velocity quadratic and mu, rho linear
in x (every difference is then of a quadratic at a midpoint, and every mean of a linear function), and
|S| = sqrt(2 S:S) for a linear velocity. The fields fill the halos too, so no boundary condition enters.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydroelastic.fluid.viscosity import add_smagorinsky_viscosity, add_viscous_acceleration
from hydroelastic.grid.staggered import CENTRE, FACES, StaggeredGrid

EPS = np.finfo(float).eps
K = 2.0 * math.pi


def _fill(grid, location, f):
    """``f(x, y, z)`` at every storage point of ``location`` (halos included)."""
    return np.ascontiguousarray(f(*np.meshgrid(*grid.coordinates(location), indexing="ij")), dtype=float)


def _viscous(grid, vel, mu, rho, c):
    lo, hi = grid.bounds(FACES[c])
    out = grid.zeros(FACES[c])
    add_viscous_acceleration(vel, mu, rho, c, grid.spacing, 1.0, lo, hi, grid.sz, out)
    sl = grid.interior(FACES[c])
    return out[sl]


def _eddy(grid, vel, rho, cs):
    mu = grid.zeros(CENTRE)
    lo, hi = grid.bounds()
    add_smagorinsky_viscosity(vel, rho, mu, cs, grid.spacing, lo, hi, grid.sz)
    return mu[grid.interior()]


# --- polynomial fields: exact to round-off -------------------------------------------------------

RNG = np.random.default_rng(31)  # fixed coefficients: the same fields every run


def _quadratic(dim):
    """Velocity u_c = a_c + b_c.x + x.Q_c.x, viscosity m0 + m.x, density r0 + r.x (positive on the box)."""
    a = RNG.uniform(-1, 1, 3)
    b = RNG.uniform(-1, 1, (3, 3))
    q = RNG.uniform(-1, 1, (3, 3, 3))
    q = 0.5 * (q + q.transpose(0, 2, 1))
    m, r = RNG.uniform(-0.3, 0.3, 3), RNG.uniform(-0.3, 0.3, 3)
    if dim == 2:  # no z dependence and no w in 2D
        b[:, 2] = 0.0
        q[:, 2, :] = q[:, :, 2] = 0.0
        m[2] = r[2] = 0.0
        a[2] = 0.0
        b[2] = q[2] = 0.0
    return a, b, q, (1.0, m), (2.0, r)


#: box cells (issue 24's flume cells): x twice y in 2D; in 3D x = y = 2 z, and a third shape with all three unequal
BOX = {2: [(2.0, 1.0)], 3: [(2.0, 2.0, 1.0), (1.0, 2.0, 4.0)]}


def _polynomial_case(dim, n, aspect=None):
    h = 1.0 / n if aspect is None else tuple(a / (n * max(aspect)) for a in aspect)
    grid = StaggeredGrid((n,) * dim, h, dimension=dim)
    a, b, q, (m0, m), (r0, r) = _quadratic(dim)

    def u(c):
        def field(x, y, z):
            pos = (x, y, z)
            return (a[c] + b[c, 0] * x + b[c, 1] * y + b[c, 2] * z
                    + sum(q[c, i, j] * pos[i] * pos[j] for i in range(3) for j in range(3)))
        return field

    def lin(c0, cv):
        return lambda x, y, z: c0 + cv[0] * x + cv[1] * y + cv[2] * z

    vel = [_fill(grid, FACES[c], u(c)) for c in range(3)]
    mu = _fill(grid, CENTRE, lin(m0, m))
    rho = _fill(grid, CENTRE, lin(r0, r))

    def exact(c, x, y, z):
        """(1/rho) sum_j d_j[mu (d_j u_c + d_c u_j)] with grad u_c = b_c + 2 Q_c x, d_jk u_c = 2 Q_c[j, k]."""
        pos = (x, y, z)
        grad = [[b[cc, j] + 2 * sum(q[cc, j, i] * pos[i] for i in range(3)) for j in range(3)] for cc in range(3)]
        total = 0.0
        for j in range(dim):
            total = total + m[j] * (grad[c][j] + grad[j][c]) + lin(m0, m)(x, y, z) * (2 * q[c, j, j] + 2 * q[j, c, j])
        return total / lin(r0, r)(x, y, z)

    return grid, vel, mu, rho, exact


@pytest.mark.parametrize("dim, aspect", [(2, None), (3, None)] + [(d, a) for d in (2, 3) for a in BOX[d]])
def test_viscous_stress_is_exact_for_quadratic_velocity_and_linear_viscosity(dim, aspect):
    """On cubic and on box cells (each difference over its own axis' spacing) alike."""
    n = 12
    grid, vel, mu, rho, exact = _polynomial_case(dim, n, aspect)
    n = 1.0 / grid.min_spacing  # the round-off bound scales with 1 / h_min^2
    for c in range(dim):
        got = _viscous(grid, vel, mu, rho, c)
        want = exact(c, *grid.mesh(FACES[c]))
        # round-off: the stencil subtracts O(1) face values and divides by dx^2 = 1/144; 1000 eps of that
        bound = 1e3 * EPS * n ** 2 * np.max(np.abs(want))
        err = np.max(np.abs(got - want))
        assert err <= bound, f"component {c}: max error {err:.3g} above the round-off bound {bound:.3g}"


@pytest.mark.parametrize("dim, aspect", [(2, None), (3, None)] + [(d, a) for d in (2, 3) for a in BOX[d]])
def test_eddy_viscosity_is_exact_for_a_linear_velocity(dim, aspect):
    """|S| = sqrt(2 S:S), S = (G + G^T) / 2 for u = a + G x: the eddy viscosity rho (C_s Delta)^2 |S| everywhere,
    Delta = dx on cubes and Deardorff's (h_x h_y h_z)^(1/3) (2D: sqrt(h_x h_y)) on box cells."""
    n, cs = 10, 0.17
    h = 0.1 if aspect is None else tuple(0.1 * a / max(aspect) for a in aspect)
    grid = StaggeredGrid((n,) * dim, h, dimension=dim)
    g = RNG.uniform(-2, 2, (3, 3))
    if dim == 2:
        g[2, :] = g[:, 2] = 0.0
    vel = [_fill(grid, FACES[c], lambda x, y, z, c=c: 0.3 + g[c, 0] * x + g[c, 1] * y + g[c, 2] * z) for c in range(3)]
    rho = _fill(grid, CENTRE, lambda x, y, z: 1000.0 + 100.0 * x - 50.0 * y)
    s = 0.5 * (g + g.T)
    norm = math.sqrt(2.0 * np.sum(s * s))
    got = _eddy(grid, vel, rho, cs)
    delta = float(np.prod(grid.spacing[:dim])) ** (1.0 / dim)
    want = rho[grid.interior()] * (cs * delta) ** 2 * norm
    # round-off: differences of O(1) values divided by dx = 0.1, then squared and summed; 100 eps of that
    np.testing.assert_allclose(got, want, rtol=100 * EPS * n, atol=0)


# --- a smooth 2D field: second-order convergence ---------------------------------------------------
# u = sin(kx) cos(ky), v = cos(kx) sin(ky) (not divergence-free: the normal stresses count),
# mu = 1 + sin(kx) sin(ky) / 2, rho = 1 + cos(kx) cos(ky) / 2 on the unit square, k = 2 pi.

def _u(x, y, z): return np.sin(K * x) * np.cos(K * y)
def _v(x, y, z): return np.cos(K * x) * np.sin(K * y)
def _mu(x, y, z): return 1.0 + 0.5 * np.sin(K * x) * np.sin(K * y)
def _rho(x, y, z): return 1.0 + 0.5 * np.cos(K * x) * np.cos(K * y)


def _smooth_exact(x, y):
    """Exact (div tau)_x / rho, (div tau)_y / rho and |S| of the smooth field, by hand."""
    sx, cx, sy, cy = np.sin(K * x), np.cos(K * x), np.sin(K * y), np.cos(K * y)
    u_x, u_y, u_xx, u_yy, u_xy = K * cx * cy, -K * sx * sy, -K * K * sx * cy, -K * K * sx * cy, -K * K * cx * sy
    v_x, v_y, v_xx, v_yy, v_xy = -K * sx * sy, K * cx * cy, -K * K * cx * sy, -K * K * cx * sy, -K * K * sx * cy
    mu, mu_x, mu_y = 1.0 + 0.5 * sx * sy, 0.5 * K * cx * sy, 0.5 * K * sx * cy
    rho = 1.0 + 0.5 * cx * cy
    fx = 2 * mu_x * u_x + 2 * mu * u_xx + mu_y * (u_y + v_x) + mu * (u_yy + v_xy)
    fy = mu_x * (u_y + v_x) + mu * (u_xy + v_xx) + 2 * mu_y * v_y + 2 * mu * v_yy
    norm = np.sqrt(2.0 * (u_x ** 2 + v_y ** 2 + 0.5 * (u_y + v_x) ** 2))
    return fx / rho, fy / rho, norm


def _smooth_errors(n, aspect=1):
    """Max-norm errors of the x and y viscous accelerations and of |S|, each relative to the exact
    field's maximum on the grid (``aspect``: cells that many times longer in x than in y)."""
    grid = StaggeredGrid((n, aspect * n), (1.0 / n, 1.0 / (aspect * n)))
    vel = [_fill(grid, FACES[0], _u), _fill(grid, FACES[1], _v), grid.zeros(FACES[2])]
    mu, rho = _fill(grid, CENTRE, _mu), _fill(grid, CENTRE, _rho)
    errors = []
    for c in range(2):
        x, y, _ = grid.mesh(FACES[c])
        want = _smooth_exact(x, y)[c]
        errors.append(np.max(np.abs(_viscous(grid, vel, mu, rho, c) - want)) / np.max(np.abs(want)))
    x, y, _ = grid.mesh(CENTRE)
    cs = 0.2
    delta = math.sqrt(grid.spacing[0] * grid.spacing[1])
    eddy = _eddy(grid, vel, _fill(grid, CENTRE, lambda x, y, z: np.ones_like(x)), cs) / (cs * delta) ** 2
    want = _smooth_exact(x, y)[2]
    errors.append(np.max(np.abs(eddy - want)) / np.max(np.abs(want)))
    return np.array(errors)


@pytest.mark.parametrize("aspect", [1, 4])
def test_viscous_stress_and_strain_rate_converge_at_second_order(aspect):
    """Relative max-norm errors at 16, 32, 64 cells along x (cubic cells, and cells 4:1): each halving
    of dx divides them by 4 (orders 1.9-2.1: the O(dx^2) truncation error of central differences, its
    O(dx^4) remainder still felt at 16 cells), and each is below (k dx)^2, a second-order error with a
    constant below one."""
    errors = {n: _smooth_errors(n, aspect) for n in (16, 32, 64)}
    orders = np.log2(np.vstack([errors[16] / errors[32], errors[32] / errors[64]]))
    assert np.all((orders > 1.9) & (orders < 2.1)), orders
    for n, e in errors.items():
        assert np.all(e < (K / n) ** 2), (n, e)
