"""Contact (hydroelastic.solid.contact, coupling.contact): the penalty law, its integration, and bodies in contact.

The single-particle checks integrate the law exactly as the SPH solid and the rigid body do (kick-drift-kick
with the force at the new position), against the linear spring-dashpot's closed-form restitution and
Coulomb's law; the body checks use the coupled bodies of a case file.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hydroelastic.coupling.bodies import Body
from hydroelastic.coupling.contact import advance_bodies, contact_groups
from hydroelastic.rigid.body import RigidBody
from hydroelastic.solid import Material, ParticleSet, SPHSolid, annulus, box
from hydroelastic.solid.contact import (CONTACT_STEPS, RIGID_CONTACT_SPEED, ContactLaw, ContactSide, WallContact, box_walls, damping_ratio, pair_energy,
                                        pair_forces, restitution_of)

FLOOR = box_walls([-1.0, 0.0], [1.0, 1.0], ["y_low"])


def bounce(law: ContactLaw, speed: float = 1.0, spacing: float = 0.01, steps_per_period: int = 60,
           gravity=(0.0, 0.0), tangential: float = 0.0, t_end: float | None = None, phase: float = 0.0):
    """One particle (1000 kg/m^3) thrown at the floor by kick-drift-kick: its history (t, y, vx, vy).

    It starts (2 + ``phase``) steps' travel above the floor: ``phase`` sets where between two steps it touches.
    """
    mass, volume = np.array([1000.0 * spacing ** 2]), np.array([spacing ** 2])
    walls = WallContact(FLOOR, law, mass, volume, spacing)
    omega = math.sqrt(walls.stiffness[0] / mass[0])
    dt = 2.0 * math.pi / omega / steps_per_period
    x = np.array([[0.0, 0.5 * spacing + (2.0 + phase) * speed * dt]])
    v = np.array([[tangential, -speed]])
    g = np.asarray(gravity, dtype=float)

    def acceleration():
        f = np.zeros((1, 2))
        walls.add_forces(x, v, dt, f)
        return f / mass[:, None] + g

    a = acceleration()
    out = []
    t, t_end = 0.0, (t_end if t_end is not None else 8.0 * math.pi / omega)
    while t < t_end:
        v += 0.5 * dt * a
        x += dt * v
        a = acceleration()
        v += 0.5 * dt * a
        t += dt
        out.append((t, x[0, 1], v[0, 0], v[0, 1]))
    return np.array(out), walls


@pytest.mark.parametrize("restitution", [1.0, 0.8, 0.5, 0.2])
def test_one_contact_rebounds_with_the_laws_restitution(restitution):
    # the compression-only spring-dashpot with zeta(e) rebounds at e times the impact speed (closed form);
    # kick-drift-kick's error on it is first order in dt and takes either sign with where between two steps
    # the contact begins and ends: over that phase, measured at most 0.002 / 0.028 / 0.044 / 0.064 off at
    # e = 1 / 0.8 / 0.5 / 0.2 with the library's CONTACT_STEPS = 20 a period, 0.002 with 600
    for steps, tolerance in ((CONTACT_STEPS, 0.07), (600, 0.003)):
        for phase in np.linspace(0.0, 1.0, 5):
            history, _ = bounce(ContactLaw(1e7, 0.0, restitution), steps_per_period=steps, phase=phase)
            assert history[-1, 3] == pytest.approx(restitution, abs=tolerance)


def test_the_undamped_contact_keeps_the_energy_and_overlaps_by_the_spring_law():
    # e = 1: the rebound speed is the impact speed (to 0.3 % at CONTACT_STEPS a period, whatever the phase
    # of the steps against the moment of contact; 11 % too fast at 7, the SPH sub-step's rate); the deepest
    # overlap is v / omega of the spring
    law = ContactLaw(1e7, 0.0, 1.0)
    for shift in np.linspace(0.0, 1.0, 7):
        history, _ = bounce(law, speed=1.0, steps_per_period=CONTACT_STEPS, phase=shift)
        assert history[-1, 3] == pytest.approx(1.0, abs=3e-3)
    history, walls = bounce(law, speed=1.0)
    assert history[-1, 3] == pytest.approx(1.0, abs=1e-3)
    omega = math.sqrt(walls.stiffness[0] / 0.1)
    assert walls.largest == pytest.approx(1.0 / omega, rel=0.01)


def test_damping_ratio_of_the_restitution_is_the_closed_form_and_bad_values_are_refused():
    assert damping_ratio(1.0) == 0.0 and restitution_of(0.0) == 1.0
    # critically damped, the compression-only contact ends at x'' = 0: t* = 2, e = exp(-2)
    assert restitution_of(1.0) == pytest.approx(math.exp(-2.0), rel=1e-6)
    for e in (0.9, 0.5, 0.2, 0.14):
        assert restitution_of(damping_ratio(e)) == pytest.approx(e, rel=1e-9)
    # a dashpot that may pull would rebound at exp(-pi zeta / sqrt(1 - zeta^2)): lower
    zeta = damping_ratio(0.5)
    assert math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta ** 2)) < 0.5
    for bad in (0.0, -0.1, 0.1, 1.5):
        with pytest.raises(ValueError, match="restitution"):
            ContactLaw(1e7, 0.0, bad)
    with pytest.raises(ValueError, match="modulus"):
        ContactLaw(0.0)
    with pytest.raises(ValueError, match="friction"):
        ContactLaw(1e7, -0.2)


def test_kinetic_friction_decelerates_a_sliding_particle_at_mu_g_and_then_it_sticks():
    # resting on the floor under g, sliding at 1 m/s: Coulomb gives dv/dt = -mu g until it stops; then the
    # stick branch holds it (no reversal: friction never pushes it back)
    mu, g = 0.4, 9.81
    history, _ = bounce(ContactLaw(1e7, mu, 0.5), speed=0.0, gravity=(0.0, -g), tangential=1.0, t_end=0.4)
    t, vx = history[:, 0], history[:, 2]
    sliding = (vx > 0.2) & (t > 0.01)
    slope = np.polyfit(t[sliding], vx[sliding], 1)[0]
    assert slope == pytest.approx(-mu * g, rel=0.01)
    stop = 1.0 / (mu * g)
    assert np.all(np.abs(vx[t > stop + 0.02]) < 1e-3) and np.all(vx >= -1e-9)


def _side(x, v, spacing=0.01, law=None):
    x, v = np.atleast_2d(np.asarray(x, float)), np.atleast_2d(np.asarray(v, float))
    n = len(x)
    mass = np.full(n, 1000.0 * spacing ** 2)
    k = np.full(n, 2.0 * 1e7 * spacing ** 2 / spacing ** 2)
    return ContactSide(x, v, mass, k, 0.5 * spacing, law or ContactLaw(1e7, 0.5, 0.5))


def test_pair_forces_are_equal_and_opposite_and_act_only_within_the_contact_distance():
    rng = np.random.default_rng(3)
    xa = rng.uniform(0.0, 0.05, (40, 2))
    xb = xa[rng.permutation(40)] + rng.normal(0.0, 0.006, (40, 2))
    xa = np.vstack([xa, rng.uniform(0.04, 0.08, (10, 2))])   # some of them beyond b's reach
    a, b = _side(xa, rng.normal(0, 1, (50, 2))), _side(xb, rng.normal(0, 1, (40, 2)))
    fa, fb = np.zeros((50, 2)), np.zeros((40, 2))
    largest = pair_forces(a, b, 1e-5, fa, fb)
    assert largest > 0.0 and np.abs(fa).max() > 0.0
    np.testing.assert_allclose(fa.sum(axis=0) + fb.sum(axis=0), 0.0, atol=1e-9 * np.abs(fa).max())
    # a particle of a with no b particle closer than the spacing feels nothing
    far = np.min(np.linalg.norm(xa[:, None] - xb[None], axis=2), axis=1) >= 0.01
    assert far.any() and np.all(fa[far] == 0.0)
    # apart, there is no force and no energy
    fa[:], fb[:] = 0.0, 0.0
    apart = _side(xb + 1.0, b.velocities)
    assert pair_forces(a, apart, 1e-5, fa, fb) == 0.0 and not fa.any() and pair_energy(a, apart) == 0.0


def test_rigid_kick_changes_momentum_by_the_impulse():
    # 3D, all free: M dv = F dt and dL = T dt exactly; 2D (angles held but yaw): I_zz dw = T_z dt
    body = RigidBody(2.0, np.diag([1.0, 2.0, 3.0]), [0.0, 0.0, 0.0], angular_velocity=[0.3, -0.2, 0.1])
    l0, p0 = body.angular_momentum(), body.linear_momentum()
    body.kick(0.01, [1.0, 2.0, -3.0], [0.5, -1.0, 2.0])
    np.testing.assert_allclose(body.linear_momentum() - p0, [0.01, 0.02, -0.03], atol=1e-15)
    np.testing.assert_allclose(body.angular_momentum() - l0, [0.005, -0.01, 0.02], atol=1e-14)
    flat = RigidBody(2.0, 0.5, [0.0, 0.0], angular_velocity=1.0, dofs={"x": "fixed"})
    flat.kick(0.1, [3.0, 4.0], 2.0)
    assert flat.velocity.tolist() == [0.0, pytest.approx(0.2)]          # x held
    assert flat.angular_velocity == pytest.approx(1.0 + 0.1 * 2.0 / 0.5)


def rigid_box(lower, upper, spacing, velocity=(0.0, 0.0), gravity=(0.0, 0.0), restitution=0.5, walls=FLOOR,
              name="box"):
    pos, vol = box(lower, upper, spacing)
    p = ParticleSet.from_positions(pos, vol, 500.0, spacing)
    p.velocities[:] = velocity
    rigid = RigidBody.from_particles(p.mass, p.positions, velocity=list(velocity), gravity=list(gravity))
    return Body(name, "rigid", p, 1.3 * spacing, rigid=rigid,
                contact=ContactLaw(500.0 * RIGID_CONTACT_SPEED ** 2, 0.0, restitution),
                walls=list(walls))


@pytest.mark.parametrize("restitution", [1.0, 0.5])
def test_a_rigid_box_landing_flat_rebounds_with_the_laws_restitution(restitution):
    # every particle of the bottom row touches at once: the body rides the springs as one particle would,
    # the dashpot acting on the body's mass shared among them, so the body's own restitution is the law's,
    # to the one-particle law's discretisation error (test above: 0.044 at e = 0.5; measured 0.480 here)
    body = rigid_box([-0.05, 0.001], [0.05, 0.03], 0.005, velocity=(0.0, -2.0), restitution=restitution)
    for _ in range(40):
        advance_bodies([body], 1e-4)
    assert body.rigid.velocity[1] / 2.0 == pytest.approx(restitution, abs=0.05)
    assert body.rigid.angular_velocity == pytest.approx(0.0, abs=1e-9)
    # a landing at v overlaps by at most v / c_c spacings (the whole body on one particle's spring)
    assert 0.0 < body.contact_summary()["wall_overlap_max_spacings"] <= 2.0 / RIGID_CONTACT_SPEED


def test_an_elastic_ring_and_a_rigid_box_collide_keeping_momentum_and_part():
    m = Material(1010.0, 4.51e8, 0.3975)
    pos, vol = annulus([0.0, 0.0], 0.03, 0.04, 0.0025, stagger=True)
    p = ParticleSet.from_positions(pos, vol, m.density, 0.0025)
    p.velocities[:, 0] = 20.0
    solid = SPHSolid(p, m, artificial_stress=0.3, alpha=0.1, beta=0.1)
    ring = Body("ring", "elastic", p, solid.h, solid=solid, contact=ContactLaw(m.youngs_modulus))
    block = rigid_box([0.043, -0.03], [0.063, 0.03], 0.0025, walls=(), name="block")
    bodies = [ring, block]
    start = p.momentum() + block.rigid.linear_momentum()
    groups_seen = set()
    for _ in range(150):
        groups_seen.add(len(contact_groups(bodies, 2e-5)))
        advance_bodies(bodies, 2e-5)
    assert groups_seen == {1, 2}                               # apart, then together, then apart
    end = p.momentum() + block.rigid.linear_momentum()
    np.testing.assert_allclose(end, start, atol=1e-10 * abs(start[0]))
    assert block.rigid.velocity[0] > 0.0 and np.mean(p.velocities[:, 0]) < block.rigid.velocity[0]
    # the documented bound of a rigid body's contact, v / RIGID_CONTACT_SPEED spacings (measured 0.24)
    assert ring.contact_summary()["body_overlap_max_spacings"] <= 20.0 / RIGID_CONTACT_SPEED


CONTACT_CASE = """
name = "contact-restart"
[domain]
dimension = 2
lower = [0.0, 0.0]
upper = [0.3, 0.2]
[grid]
dx = 0.02
[time]
end = 0.08
max_dt = 0.002
[[bodies]]
name = "stone"
kind = "rigid"
shape = "circle"
center = [0.1, 0.05]
radius = 0.04
spacing = 0.01
density = 2000.0
velocity = [0.6, -0.5]
contact = { friction = 0.3 }
[[bodies]]
name = "ring"
kind = "elastic"
shape = "annulus"
center = [0.21, 0.07]
inner_radius = 0.04
outer_radius = 0.06
spacing = 0.005
material = "gms-rubber"
velocity = [-0.6, -0.5]
[output]
interval = 0.002
figures = false
"""


def test_a_run_stopped_in_contact_resumes_bit_for_bit(tmp_path):
    # a stone and a ring thrown at the floor and at each other (they meet at t = 0.011-0.026 s): stopped at
    # step 8 (t = 0.016 s), while they touch, and resumed, the run's series and fields equal those of the
    # run never stopped
    from hydroelastic.config.loader import loads_case
    from hydroelastic.simulation import Interrupted, run_case
    straight, stopped = tmp_path / "straight", tmp_path / "stopped"
    summary = run_case(loads_case(CONTACT_CASE), straight, progress=False)
    assert all(c["wall_overlap_max_spacings"] > 0 and c["body_overlap_max_spacings"] > 0
               for c in summary["contact"].values()), summary["contact"]
    with pytest.raises(Interrupted):
        run_case(loads_case(CONTACT_CASE), stopped, progress=False, stop_after_steps=8)
    run_case(loads_case(CONTACT_CASE), stopped, progress=False, resume=True)
    assert (straight / "series.csv").read_bytes() == (stopped / "series.csv").read_bytes()
    for f in sorted((straight / "fields").glob("*.vtp")):
        assert f.read_bytes() == (stopped / "fields" / f.name).read_bytes(), f.name


def test_the_case_files_contact_defaults_are_the_solids():
    from hydroelastic.config import bodies as spec
    from hydroelastic.solid import contact
    assert spec.DEFAULT_RESTITUTION == contact.DEFAULT_RESTITUTION
    assert spec.MIN_RESTITUTION == contact.MIN_RESTITUTION
    assert spec.ContactSpec().restitution == contact.ContactLaw(1.0).restitution


def test_a_box_sinking_in_water_lands_on_the_bottom_and_rests_on_it(tmp_path):
    # a rigid box (2500 kg/m^3, 0.08 x 0.04 m) released 5 mm above the floor of a water tank (dx = 10 mm) sinks
    # through the film under it, lands at t = 0.44 s and rests: at the end its centre is H/2 above the floor
    # to 0.1 spacing, it no longer moves, and the floor's contact force and the water's hold its weight
    # (rho V g = 78.48 N/m) to 1 %
    from hydroelastic.config.loader import loads_case
    from hydroelastic.io.series import read_series
    from hydroelastic.simulation import run_case
    text = (Path(__file__).parent / "data" / "sinking-box.toml").read_text()
    summary = run_case(loads_case(text), tmp_path, progress=False)
    data = read_series(tmp_path / "series.csv")
    weight = 2500.0 * 0.08 * 0.04 * 9.81
    assert abs(data["box.y"][-1] - 0.02) <= 0.1 * 0.005
    assert abs(data["box.vy"][-1]) < 1e-3
    assert data["box.fy"][-1] + data["box.fcy"][-1] == pytest.approx(weight, rel=0.01)
    assert data["box.fcy"][-1] > 0.2 * weight                       # the floor carries part of it
    assert 0.0 < summary["contact"]["box"]["wall_overlap_max_spacings"] <= 0.1


def test_in_3d_a_rigid_box_lands_flat_and_an_elastic_cube_bounces_off_the_floor():
    # the same law in 3D: a rigid box landing flat at 2 m/s rebounds at the law's restitution (as in 2D), without
    # turning; an elastic cube (E = 1e7 Pa) thrown at the floor bounces, its surface within 0.1 spacing of it
    floor = box_walls([-1.0, -1.0, 0.0], [1.0, 1.0, 1.0], ["z_low"])
    pos, vol = box([-0.03, -0.03, 0.001], [0.03, 0.03, 0.021], 0.005)
    p = ParticleSet.from_positions(pos, vol, 500.0, 0.005)
    p.velocities[:, 2] = -2.0
    rigid = RigidBody.from_particles(p.mass, p.positions, velocity=[0.0, 0.0, -2.0])
    body = Body("box", "rigid", p, 1.3 * 0.005, rigid=rigid,
                contact=ContactLaw(500.0 * RIGID_CONTACT_SPEED ** 2, 0.0, 0.5), walls=floor)
    for _ in range(20):
        advance_bodies([body], 1e-4)
    assert body.rigid.velocity[2] / 2.0 == pytest.approx(0.5, abs=0.05)
    np.testing.assert_allclose(body.rigid.angular_velocity, 0.0, atol=1e-9)
    m = Material(1000.0, 1e7, 0.3)
    pos, vol = box([-0.01, -0.01, 0.0005], [0.01, 0.01, 0.0205], 0.004)
    q = ParticleSet.from_positions(pos, vol, m.density, 0.004)
    q.velocities[:, 2] = -2.0
    solid = SPHSolid(q, m)
    cube = Body("cube", "elastic", q, solid.h, solid=solid, contact=ContactLaw(m.youngs_modulus), walls=floor)
    for _ in range(40):
        advance_bodies([cube], 1e-4)
    assert np.mean(q.velocities[:, 2]) > 0.5                      # on its way back up
    assert 0.0 < cube.contact_summary()["wall_overlap_max_spacings"] <= 0.1
