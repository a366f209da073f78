"""Set-ups shared by the coupling verification problems: a tank of water (and air) and bodies in it.

Everything in SI units. The tank is a closed box of free-slip walls (the top may be an
outflow at p = 0), water of 1000 kg/m^3 and 1e-3 Pa s below ``water_level``, air of
1.2 kg/m^3 above it, compressible (c = 340 m/s) unless asked otherwise.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import integrate, optimize, special

from ..coupling.bodies import Body
from ..fluid.phases import PhaseProperties
from ..grid.boundary import BoundaryConditions, Outflow, Wall
from ..grid.staggered import StaggeredGrid
from ..model import Model, Numerics
from ..rigid.body import Prescribed, RigidBody
from ..solid.particles import ParticleSet

WATER = PhaseProperties(1000.0, 1e-3)
AIR = PhaseProperties(1.2, 1.8e-5, 340.0)
AIR_INCOMPRESSIBLE = PhaseProperties(1.2, 1.8e-5)
G = 9.81


def tank(lengths, dx, water_level: float | None, gravity: bool = True, compressible: bool = True,
         open_top: bool = False, numerics: Numerics | None = None) -> Model:
    """A Model of a tank (lengths m, 2 or 3 of them) filled with water to ``water_level`` m (None: all water).

    ``dx``: the cell size (m), or one per axis (box cells).
    """
    d = len(lengths)
    sizes = [float(dx)] * d if np.ndim(dx) == 0 else [float(h) for h in dx]
    cells = tuple(int(round(length / h)) for length, h in zip(lengths, sizes))
    grid = StaggeredGrid(cells, dx if np.ndim(dx) == 0 else sizes, dimension=d)
    dx = sizes[d - 1]  # the water's cell fractions run up the vertical axis
    walls = [(Wall(slip=True), Wall(slip=True)) for _ in range(3)]
    if open_top:
        walls[d - 1] = (Wall(slip=True), Outflow(pressure=0.0))
    gas = AIR if compressible else AIR_INCOMPRESSIBLE
    if water_level is None:
        gas = WATER
    g = [0.0] * d
    if gravity:
        g[-1] = -G
    model = Model(grid, BoundaryConditions(tuple(walls)), gas, WATER, gravity=tuple(g),
                  numerics=numerics or Numerics(les=False))
    mesh = grid.mesh()
    up = mesh[d - 1]
    if water_level is None:
        model.phi_liquid[grid.interior()] = 1.0
    else:
        # exact cell fractions of a flat surface
        model.phi_liquid[grid.interior()] = np.clip((water_level - (up - 0.5 * dx)) / dx, 0.0, 1.0)
    return model


def rigid_body(name: str, positions, volumes, density: float, spacing: float, dofs=None, gravity=None,
               velocity=None, smoothing_ratio: float = 1.3) -> Body:
    """A rigid Body of the given particles (m, m^d) and density (kg/m^3); dofs as RigidBody takes them."""
    particles = ParticleSet.from_positions(positions, volumes, density, spacing)
    if velocity is not None:
        particles.velocities[:] = velocity
    rigid = RigidBody.from_particles(particles.mass, particles.positions, dofs=dofs, gravity=gravity,
                                     velocity=velocity)
    return Body(name, "rigid", particles, smoothing_ratio * spacing, rigid=rigid)


def prescribed_body(name: str, positions, volumes, density: float, spacing: float, velocity,
                    smoothing_ratio: float = 1.3) -> Body:
    """A body moving at a constant velocity (m/s), without rotation, whatever the fluid does."""
    particles = ParticleSet.from_positions(positions, volumes, density, spacing)
    particles.velocities[:] = velocity
    start = particles.centre_of_mass()
    d = particles.dimension
    dofs = {}
    for k, axis in enumerate("xyz"[:d]):
        dofs[axis] = Prescribed.constant_rate(start[k], velocity[k])
    for axis in (["angle"] if d == 2 else ["roll", "pitch", "yaw"]):
        dofs[axis] = "fixed"
    rigid = RigidBody.from_particles(particles.mass, particles.positions, dofs=dofs, velocity=velocity)
    return Body(name, "prescribed", particles, smoothing_ratio * spacing, rigid=rigid)


def segment_area(radius: float, depth: float) -> float:
    """Area (m^2) of the circular segment of a circle of ``radius`` (m) below a chord ``depth`` (m) above its bottom."""
    s = min(max(depth, 0.0), 2.0 * radius)
    return radius ** 2 * math.acos((radius - s) / radius) - (radius - s) * math.sqrt(max(2.0 * radius * s - s * s, 0.0))


def campbell_weynberg(s_over_r, diameter: float = 1.0):
    """Slamming coefficient C_s of a smooth circular cylinder (Campbell & Weynberg 1980, DNV-RP-C205) at s / R."""
    s = np.asarray(s_over_r, dtype=float) * 0.5 * diameter
    return 5.15 * (diameter / (diameter + 19.0 * s) + 0.107 * s / diameter)


def campbell_weynberg_added_mass(s_over_r) -> np.ndarray:
    """The integral of :func:`campbell_weynberg` over s / R from 0: the experiment's m_a / (rho R^2).

    See :func:`mlm_added_mass`. With x = s / R and D = 2 R: 5.15 ((2 / 19) ln(1 + 19 x / 2) + 0.107 x^2 / 4).
    """
    x = np.asarray(s_over_r, dtype=float)
    return 5.15 * (2.0 / 19.0 * np.log1p(9.5 * x) + 0.107 * x * x / 4.0)


def _wagner_circle(k: float) -> tuple[float, float]:
    """Wagner's contact condition for a circle of unit radius: penetration h and dh/dc at half-width c = k < 1.

    h(c) = (2/pi) int_0^{pi/2} f(c sin t) dt with f(x) = 1 - sqrt(1 - x^2) gives h = 1 - (2/pi) E(k);
    dh/dc = (2/pi) (K(k) - E(k)) / k (complete elliptic integrals of modulus k).
    """
    m = k * k
    e, kk = special.ellipe(m), special.ellipk(m)
    return 1.0 - 2.0 / math.pi * e, 2.0 / math.pi * (kk - e) / k


def wagner_circle_contact(s_over_r: float) -> tuple[float, float]:
    """Wagner's wetted half-width c / R and its rate (dc/dt) / V of a circle entering at constant V, at s / R.

    NaN beyond s / R = 1 - 2/pi = 0.363, where Wagner's contact point reaches the equator.
    """
    s = float(s_over_r)
    if not 0.0 < s < 1.0 - 2.0 / math.pi:
        return float("nan"), float("nan")
    k = optimize.brentq(lambda kk: _wagner_circle(kk)[0] - s, 1e-9, 1.0 - 1e-15, xtol=1e-14)
    return k, 1.0 / _wagner_circle(k)[1]


def mlm_pressure(x_over_r, s_over_r: float):
    """Pressure p / (rho V^2) on a circle entering at constant V at s / R, by the modified Logvinovich model.

    Korobkin (2004, Eur. J. Appl. Math. 15, 821-838): the potential of Wagner's flat plate
    phi = -V sqrt(c^2 - x^2), continued to the body surface by a Taylor step, in the full
    Bernoulli equation. For constant V this is

        p / rho = V c c' / sqrt(c^2 - x^2) - V^2 x^2 / (2 (c^2 - x^2) (1 + f_x^2)) - V^2 / 2,

    with c from Wagner's condition and f(x) = R - sqrt(R^2 - x^2) the body contour. Only the
    central part up to the first zero of p carries load (beyond it the formula turns to suction
    at the jet root); points there, and |x| >= c, get 0.
    """
    c, rate = wagner_circle_contact(s_over_r)
    x = np.abs(np.asarray(x_over_r, dtype=float))
    if not np.isfinite(c):
        return np.full_like(x, np.nan)
    inside = x < c
    p = _mlm_p(np.where(inside, x, 0.0), c, rate)
    # the loaded region ends where p first reaches zero on the way out to the jet root
    x0 = _mlm_zero(c, rate)
    return np.where(inside & (x < x0), p, 0.0)


def _mlm_p(x, c: float, rate: float):
    """The MLM pressure p / (rho V^2) at |x| / R < c (:func:`mlm_pressure`); 1 + f_x^2 = 1 / (1 - x^2)."""
    root2 = c * c - x * x
    return c * rate / np.sqrt(root2) - 0.5 * x * x * (1.0 - x * x) / root2 - 0.5


def _mlm_zero(c: float, rate: float) -> float:
    """Half-width (x / R) where the MLM pressure first falls to zero, or c if it never does."""
    def p(x):
        return float(_mlm_p(x, c, rate))
    if p(0.0) <= 0.0:
        return 0.0
    grid = np.linspace(0.0, c * (1.0 - 1e-9), 2001)
    vals = _mlm_p(grid, c, rate)
    neg = np.nonzero(vals <= 0.0)[0]
    if len(neg) == 0:
        return c
    return optimize.brentq(p, grid[neg[0] - 1], grid[neg[0]], xtol=1e-13)


def mlm_slamming_coefficient(s_over_r) -> np.ndarray:
    """C_s = F / (rho R V^2) of a circle entering still water at constant V, modified Logvinovich model.

    2D potential flow without gravity (Korobkin 2004): the integral of :func:`mlm_pressure` over
    the loaded part of the wetted width. It tends to Wagner's 2 pi as s -> 0 and is NaN from
    s / R = 0.363, where Wagner's contact point passes the equator (the flow separates there).
    """
    out = []
    for s in np.atleast_1d(np.asarray(s_over_r, dtype=float)):
        c, rate = wagner_circle_contact(s)
        if not np.isfinite(c):
            out.append(float("nan"))
            continue
        x0 = _mlm_zero(c, rate)

        def p(theta):
            # x = c sin(theta): p dx = p c cos(theta) dtheta removes the inverse square root at x = c
            root = c * math.cos(theta)
            return float(_mlm_p(c * math.sin(theta), c, rate)) * root if root > 0 else c * rate
        top = math.asin(min(x0 / c, 1.0))
        out.append(2.0 * integrate.quad(p, 0.0, top, limit=200)[0])
    return np.array(out)


def mlm_added_mass(s_over_r) -> np.ndarray:
    """Added mass m_a / (rho R^2) of a circle entering at constant V by s / R, modified Logvinovich model.

    At constant speed von Karman's momentum balance F = d(m_a V)/dt = V^2 dm_a/ds makes it the
    integral of :func:`mlm_slamming_coefficient` over s / R from first contact; Wagner's flat
    plate, m_a = (pi / 2) rho c^2 with c = 2 sqrt(R s), gives 2 pi s / R at small s. 0 for s <= 0,
    NaN from s / R = 0.363, as the model.
    """
    out = []
    for s in np.atleast_1d(np.asarray(s_over_r, dtype=float)):
        if not 0.0 <= s < 1.0 - 2.0 / math.pi:
            out.append(float("nan") if s > 0 else 0.0)
            continue
        out.append(integrate.quad(lambda x: float(mlm_slamming_coefficient(x)[0]), 0.0, s, limit=100)[0])
    return np.array(out)


def added_mass_of_series(s_over_r, cs) -> np.ndarray:
    """Added mass m_a / (rho R^2) the body has given the water, the running integral of C_s over s / R (trapezoids).

    From the first sample on, so the impulse before contact (the gas cushion) counts too; C_s is
    F / (rho R V^2) at constant V, and m_a(s) = rho R^2 int C_s d(s / R) (:func:`mlm_added_mass`).
    """
    return integrate.cumulative_trapezoid(np.asarray(cs, dtype=float), np.asarray(s_over_r, dtype=float), initial=0.0)
