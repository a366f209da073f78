"""CIP advection (M3): orders and square wave from the quick verification, and exact properties."""
import numpy as np
import pytest

from hydroelastic.fluid.cip import central_gradient, cip_advect, cip_gradient_source
from hydroelastic.verification.base import PROBLEMS
from hydroelastic.verification.cip_advection import PeriodicBox, run, square_wave


@pytest.fixture(scope="module")
def quick():
    return run(True)


def _random_state(box, seed, cfl=0.4):
    """Random f, grad and a random velocity with |u| dt / dx <= cfl for dt = dx = box.dx (all halos filled)."""
    rng = np.random.default_rng(seed)
    f = rng.random(box.shape)
    grad = rng.standard_normal((3, *box.shape))
    if box.dim == 2:
        grad[2] = 0.0
    vel = [cfl * (2.0 * rng.random(box.shape) - 1.0) for _ in range(3)]
    if box.dim == 2:
        vel[2][...] = 0.0
    box.fill(f, grad)
    return f, grad, vel


def _steps(box, f, grad, vel, steps, dt=None, **kw):
    dt = box.dx if dt is None else dt
    for step in range(steps):
        box.fill(f, grad)
        cip_advect(f, grad, *vel, dt, box.dx, box.lo, box.hi, box.sz, reverse=bool(step % 2), **kw)


def test_registered():
    assert "cip-advection" in PROBLEMS and PROBLEMS["cip-advection"].plot is not None


@pytest.mark.parametrize("name", ["1d", "2d", "3d", "2d_rotation"])
def test_orders(quick, name):
    assert quick.metrics[f"order_{name}"].value >= 2.5


def test_square_wave(quick):
    assert quick.metrics["square_wave_l1"].value <= 0.16
    assert quick.metrics["square_wave_overshoot"].value <= 0.07
    assert quick.data["square_l1_upwind"] > 0.9  # first-order upwind smears far more
    assert quick.passed


@pytest.mark.parametrize("n", [(12, 10, 1), (8, 6, 5)])
def test_constant_stays_constant(n):
    box = PeriodicBox(n)
    f, grad, vel = _random_state(box, 1)
    f[...] = 3.7
    grad[...] = 0.0
    _steps(box, f, grad, vel, 5)
    assert np.all(f[box.interior] == 3.7)
    assert np.all(grad[(slice(None), *box.interior)] == 0.0)


@pytest.mark.parametrize("n", [(12, 10, 1), (8, 6, 5)])
def test_identity(n):
    """Zero velocity, or dt = 0, leave f and grad unchanged to rounding (fastmath reassociates)."""
    box = PeriodicBox(n)
    f, grad, vel = _random_state(box, 2)
    f0, g0 = f.copy(), grad.copy()
    _steps(box, f, grad, [np.zeros(box.shape)] * 3, 3)
    np.testing.assert_allclose(f, f0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(grad, g0, rtol=0, atol=1e-14)
    _steps(box, f, grad, vel, 3, dt=0.0)
    np.testing.assert_allclose(f, f0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(grad, g0, rtol=0, atol=1e-14)


def test_writes_only_the_given_range():
    box = PeriodicBox((10, 9, 6))
    f, grad, vel = _random_state(box, 3)
    f0, g0 = f.copy(), grad.copy()
    lo, hi = (3, 2, 4), (11, 10, 6)
    cip_advect(f, grad, *vel, box.dx, box.dx, lo, hi, box.sz)
    inside = tuple(slice(a, b) for a, b in zip(lo, hi))
    changed = np.zeros(box.shape, dtype=bool)
    changed[inside] = True
    np.testing.assert_array_equal(f[~changed], f0[~changed])
    np.testing.assert_array_equal(grad[:, ~changed], g0[:, ~changed])
    assert np.all(f[inside] != f0[inside])


def test_2d_equals_3d_uniform_in_z():
    box2, box3 = PeriodicBox((12, 10, 1)), PeriodicBox((12, 10, 4))
    f2, g2, vel2 = _random_state(box2, 4)
    f2 = np.ascontiguousarray(f2)
    g2 = central_gradient(f2, box2.dx, box2.lo, box2.hi, box2.sz)  # a smoother, consistent gradient
    nz = box3.shape[2]
    f3 = np.ascontiguousarray(np.repeat(f2, nz, axis=2))
    g3 = np.ascontiguousarray(np.repeat(g2, nz, axis=3))
    vel3 = [np.ascontiguousarray(np.repeat(v, nz, axis=2)) for v in vel2]
    _steps(box2, f2, g2, vel2, 6)
    _steps(box3, f3, g3, vel3, 6)
    for k in range(box3.lo[2], box3.hi[2]):
        np.testing.assert_allclose(f3[box3.interior[0], box3.interior[1], k], f2[box2.interior][..., 0],
                                   rtol=0, atol=1e-14)
        np.testing.assert_allclose(g3[:2, box3.interior[0], box3.interior[1], k],
                                   g2[(slice(0, 2), *box2.interior)][..., 0], rtol=0, atol=1e-12)
    assert np.all(g3[(2, *box3.interior)] == 0.0)


@pytest.mark.parametrize("n", [(8, 7, 1), (7, 6, 5)])
def test_gradient_source_keeps_grad_f_for_linear_fields(n):
    """Linear f in a linear velocity: each sweep is exact, so grad must stay the gradient of f (M3 source term)."""
    box = PeriodicBox(n)
    dim, dt = box.dim, 0.3 * box.dx
    x = np.array(box.x[:dim])
    p = np.array([0.7, -1.3, 0.4][:dim])
    velocity = np.array([[0.5, -0.8, 0.3], [0.9, 0.2, -0.6], [-0.4, 0.7, 0.1]])[:dim, :dim]
    f = np.ascontiguousarray(np.tensordot(p, x, axes=1))
    grad = np.zeros((3, *box.shape))
    grad[:dim] = p[:, None, None, None]
    vel = [np.ascontiguousarray(np.tensordot(velocity[d], x, axes=1)) for d in range(dim)]
    vel += [np.zeros(box.shape)] * (3 - dim)
    cip_advect(f, grad, *vel, dt, box.dx, box.lo, box.hi, box.sz)  # halos hold the exact linear data
    # Exact split solution: sweep by sweep, p <- p - dt p_a A[a, :].
    for a in range(dim):
        p = p - dt * p[a] * velocity[a]
    exact = np.tensordot(p, x, axes=1)
    np.testing.assert_allclose(f[box.interior], exact[box.interior], rtol=0, atol=1e-13)
    for d in range(dim):
        np.testing.assert_allclose(grad[(d, *box.interior)], p[d], rtol=0, atol=1e-12)


def test_gradient_helpers():
    box = PeriodicBox((8, 7, 5))
    x, y, z = box.x
    f_old = np.ascontiguousarray(x ** 2 + 2.0 * y * z)
    grad = central_gradient(f_old, box.dx, box.lo, box.hi, box.sz)
    inside = (slice(None), *box.interior)
    exact = np.array([2.0 * x, 2.0 * z, 2.0 * y])  # central differences are exact for quadratics
    np.testing.assert_allclose(grad[inside], exact[inside], atol=1e-12)
    f_new = np.ascontiguousarray(f_old + 3.0 * x - z)
    cip_gradient_source(f_new, f_old, grad, box.dx, box.lo, box.hi, box.sz)
    exact += np.array([3.0, 0.0, -1.0])[:, None, None, None]
    np.testing.assert_allclose(grad[inside], exact[inside], atol=1e-11)
    box2 = PeriodicBox((8, 7, 1))
    assert np.all(central_gradient(np.ascontiguousarray(box2.x[0] ** 2), box2.dx, box2.lo, box2.hi, 0)[2] == 0)


def test_clip_keeps_unit_range():
    _, _, plain = square_wave(steps=300)
    assert plain.min() < 0.0 and plain.max() > 1.0  # plain CIP over/undershoots at the jumps
    _, _, clipped = square_wave(steps=300, clip_range=(0.0, 1.0))
    assert clipped.min() >= 0.0 and clipped.max() <= 1.0
