"""Rigid motion (docs/method.md section 5): quaternions, mass properties, Newton–Euler with DOF constraints,
rigid-part extraction, and the quick rigid verification problems.

Tolerances are round-off bounds (a few eps on O(1) numbers, or steps x eps where round-off
accumulates) unless a discretisation error is stated beside them.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import quick_result
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from hydroelastic.rigid import (Fixed, Prescribed, RigidBody, centre_of_gravity, euler_rate_matrix, inertia_tensor,
                                mass_properties, parallel_axis, principal_axes, quaternion as quat, resultant,
                                rigid_fit, rigid_velocity, total_mass)
from hydroelastic.verification import PROBLEMS

EPS = np.finfo(float).eps

finite = st.floats(-1.0, 1.0, allow_nan=False)
quaternions = (st.tuples(finite, finite, finite, finite).map(np.array)
               .filter(lambda q: np.linalg.norm(q) > 0.1).map(quat.normalise))
vectors = st.tuples(*(st.floats(-10.0, 10.0, allow_nan=False),) * 3).map(np.array)
angles = st.floats(-math.pi + 1e-6, math.pi, allow_nan=False)


def _rz(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])


def _ry(a):
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1.0, 0], [-np.sin(a), 0, np.cos(a)]])


def _rx(a):
    return np.array([[1.0, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


# --- quaternions ----------------------------------------------------------------------------------

@given(quaternions)
def test_product_with_conjugate_is_identity(q):
    assert np.allclose(quat.multiply(q, quat.conjugate(q)), quat.identity(), rtol=0, atol=4 * EPS)
    assert np.allclose(quat.multiply(quat.conjugate(q), q), quat.identity(), rtol=0, atol=4 * EPS)


@given(quaternions)
def test_matrix_is_a_proper_rotation(q):
    r = quat.to_matrix(q)
    assert np.allclose(r.T @ r, np.eye(3), rtol=0, atol=1e-14)
    assert abs(np.linalg.det(r) - 1.0) < 1e-14


@given(quaternions, vectors)
def test_rotate_matches_matrix_and_keeps_length(q, v):
    out = quat.rotate(q, v)
    assert np.allclose(out, quat.to_matrix(q) @ v, rtol=0, atol=1e-14 * (1 + np.linalg.norm(v)))
    assert abs(np.linalg.norm(out) - np.linalg.norm(v)) <= 1e-14 * (1 + np.linalg.norm(v))


@given(quaternions, quaternions)
def test_product_composes_rotations(p, q):
    assert np.allclose(quat.to_matrix(quat.multiply(p, q)), quat.to_matrix(p) @ quat.to_matrix(q), rtol=0, atol=1e-14)


@given(quaternions)
def test_matrix_round_trip(q):
    back = quat.from_matrix(quat.to_matrix(q))
    # q and -q are one rotation; from_matrix returns w >= 0 as normalise does
    assert np.allclose(back, quat.normalise(q), rtol=0, atol=1e-14) or np.allclose(back, -quat.normalise(q), atol=1e-14)


@given(angles, st.floats(-1.5, 1.5), angles)
def test_euler_round_trip_and_convention(roll, pitch, yaw):
    q = quat.from_euler_zyx(roll, pitch, yaw)
    assert np.allclose(quat.to_matrix(q), _rz(yaw) @ _ry(pitch) @ _rx(roll), rtol=0, atol=1e-14)
    # away from pitch = +-90 degrees the ZYX chart is well conditioned (1 / cos 1.5 = 14)
    back = quat.to_euler_zyx(q)
    assert np.allclose(np.angle(np.exp(1j * (np.array(back) - (roll, pitch, yaw)))), 0.0, atol=1e-12)


@given(vectors.filter(lambda a: np.linalg.norm(a) > 1e-3), st.floats(1e-3, math.pi - 1e-3))
def test_axis_angle(axis, angle):
    q = quat.from_axis_angle(axis, angle)
    assert abs(quat.norm(q) - 1.0) < 4 * EPS
    assert np.allclose(quat.rotate(q, axis), axis, rtol=0, atol=1e-13 * np.linalg.norm(axis))
    back_axis, back_angle = quat.to_axis_angle(q)
    assert abs(back_angle - angle) < 1e-13
    assert np.allclose(back_axis, axis / np.linalg.norm(axis), atol=1e-13)
    assert np.allclose(quat.from_rotation_vector(axis / np.linalg.norm(axis) * angle), q, atol=1e-15)


@given(angles)
def test_angle_2d_round_trip(angle):
    assert abs(quat.angle_2d(quat.from_angle_2d(angle)) - angle) < 1e-14


def test_conventions_on_known_rotations():
    quarter_z = quat.from_axis_angle([0, 0, 1], math.pi / 2)
    assert np.allclose(quat.rotate(quarter_z, [1.0, 0, 0]), [0, 1.0, 0], atol=4 * EPS)  # active, right-handed
    assert np.allclose(quat.to_euler_zyx(quarter_z), (0.0, 0.0, math.pi / 2), atol=1e-15)
    nose_down = quat.from_euler_zyx(0.0, 0.3, 0.0)  # positive pitch about +y turns x towards -z
    assert quat.rotate(nose_down, [1.0, 0, 0])[2] < 0
    # 180 degrees, where from_matrix must not divide by the vanishing w
    half_turn = quat.from_axis_angle([1.0, 1.0, 0.0], math.pi)
    assert np.allclose(quat.to_matrix(quat.from_matrix(quat.to_matrix(half_turn))), quat.to_matrix(half_turn),
                       atol=1e-15)
    assert np.allclose(quat.from_rotation_vector([1e-9, 0, 0]), [1.0, 5e-10, 0, 0], atol=1e-18)
    with pytest.raises(ValueError):
        quat.normalise(np.zeros(4))


def test_euler_rate_matrix_against_finite_differences():
    rng = np.random.default_rng(3)
    for _ in range(5):
        e, rate = rng.uniform(-1.2, 1.2, 3), rng.standard_normal(3)
        h = 1e-6  # central differences: error ~ h^2 + eps / h ~ 1e-10
        r_plus = quat.to_matrix(quat.from_euler_zyx(*(e + h * rate)))
        r_minus = quat.to_matrix(quat.from_euler_zyx(*(e - h * rate)))
        spin = quat.to_matrix(quat.from_euler_zyx(*e)).T @ (r_plus - r_minus) / (2 * h)  # [w_b]x = R^T dR/dt
        w_body = np.array([spin[2, 1], spin[0, 2], spin[1, 0]])
        assert np.allclose(euler_rate_matrix(e[0], e[1]) @ rate, w_body, atol=1e-8)


# --- mass properties ------------------------------------------------------------------------------

def _box(n, size, centre, density=1.0):
    axes = [(np.arange(k) + 0.5) * s / k - s / 2 + c for k, s, c in zip(n, size, centre)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    cell = np.prod(np.asarray(size) / np.asarray(n))
    return np.full(len(grid), density * cell), grid


def test_box_inertia_against_analytic():
    n, size, centre = (10, 12, 14), np.array([1.0, 2.0, 3.0]), np.array([5.0, -4.0, 2.0])
    m, r = _box(n, size, centre, density=7.0)
    mass = total_mass(m)
    assert abs(mass - 7.0 * np.prod(size)) < 1e-12 * mass
    assert np.allclose(centre_of_gravity(m, r), centre, atol=1e-13)
    inertia = inertia_tensor(m, r)
    # a cell-centred lattice of k points has second moment (s^2 / 12)(1 - 1 / k^2): exact, to round-off
    second = mass * size ** 2 / 12 * (1 - 1 / np.square(n))
    lattice = np.diag([second[1] + second[2], second[0] + second[2], second[0] + second[1]])
    assert np.allclose(inertia, lattice, rtol=0, atol=1e-12 * np.abs(lattice).max())
    continuum = mass / 12 * np.diag([size[1] ** 2 + size[2] ** 2, size[0] ** 2 + size[2] ** 2,
                                     size[0] ** 2 + size[1] ** 2])
    relative = np.abs(np.diag(inertia) - np.diag(continuum)) / np.diag(continuum)
    # the lattice misses each cell's own moment: at most 1 / min(k)^2 = 1 %, and it is not zero
    assert np.all(relative <= 1 / min(n) ** 2) and np.all(relative > 0.1 / max(n) ** 2)


def test_disk_inertia_against_analytic():
    radius, n = 1.0, 40
    dx = radius / n
    s = (np.arange(-n, n) + 0.5) * dx
    x, y = np.meshgrid(s, s)
    inside = np.hypot(x, y) <= radius
    m, r = np.full(inside.sum(), 2.0 * dx * dx), np.column_stack([x[inside], y[inside]])
    props = mass_properties(m, r)
    assert props.dimension == 2 and np.allclose(props.centre, 0.0, atol=1e-15)
    # against the disk of the same mass (same area), which takes out the staircase's area error: what is
    # left is the missing in-cell moment, partly cancelled at the boundary; |error| (R/dx)^2 measured
    # <= 0.061 for R/dx = 10..160, allowed 0.1
    same_area = props.mass / (2.0 * math.pi)
    exact = 0.5 * props.mass * same_area
    assert abs(props.inertia - exact) <= 0.1 * (dx / radius) ** 2 * exact
    # the 2D scalar is the zz component of the 3D tensor of the same particles at z = 0
    tensor = inertia_tensor(m, np.column_stack([r, np.zeros(len(r))]))
    assert abs(tensor[2, 2] - props.inertia) < 1e-13 * props.inertia
    assert abs(tensor[0, 0] + tensor[1, 1] - tensor[2, 2]) < 1e-13 * props.inertia  # perpendicular axes


def test_parallel_axis_theorem():
    rng = np.random.default_rng(7)
    m, r = rng.uniform(0.5, 2.0, 200), rng.normal(size=(200, 3)) + [3.0, -1.0, 2.0]
    props = mass_properties(m, r)
    for point in rng.normal(size=(5, 3)) * 4:
        about = inertia_tensor(m, r, origin=point)
        shifted = parallel_axis(props.inertia, props.mass, props.centre - point)
        assert np.allclose(about, shifted, rtol=0, atol=1e-12 * np.abs(about).max())
    m2, r2 = m[:50], r[:50, :2]
    props2 = mass_properties(m2, r2)
    assert abs(inertia_tensor(m2, r2, origin=[1.0, 2.0]) -
               parallel_axis(props2.inertia, props2.mass, props2.centre - [1.0, 2.0])) < 1e-12 * props2.inertia


def test_principal_axes():
    rng = np.random.default_rng(2)
    m, r = rng.uniform(0.5, 2.0, 100), rng.normal(size=(100, 3)) * [1.0, 2.0, 3.0]
    inertia = inertia_tensor(m, r)
    moments, axes = principal_axes(inertia)
    assert np.all(np.diff(moments) >= 0) and abs(np.linalg.det(axes) - 1) < 1e-13
    assert np.allclose(axes @ np.diag(moments) @ axes.T, inertia, atol=1e-12 * moments.max())


def test_bad_particle_sets_raise():
    with pytest.raises(ValueError):
        centre_of_gravity([1.0, 1.0], np.zeros((3, 3)))
    with pytest.raises(ValueError):
        inertia_tensor([0.0], np.zeros((1, 3)))


# --- Newton–Euler ---------------------------------------------------------------------------------

@pytest.mark.parametrize("dimension", [2, 3])
def test_constant_force_gives_exact_velocity(dimension):
    force = np.array([3.0, -4.0, 1.5])[:dimension]
    x0, v0 = np.array([1.0, 2.0, 3.0])[:dimension], np.array([-0.5, 0.25, 2.0])[:dimension]
    inertia = 0.7 if dimension == 2 else np.diag([1.0, 2.0, 3.0])
    body = RigidBody(2.5, inertia, x0, velocity=v0, angular_velocity=0.3 if dimension == 2 else [0.1, 0.2, 0.3])
    steps, dt = 1000, 1e-3
    for _ in range(steps):
        body.step(dt, force=force)
    t = steps * dt
    exact_v, exact_x = v0 + force * t / 2.5, x0 + v0 * t + 0.5 * force / 2.5 * t * t
    # kick-drift-kick is exact for a constant force: only steps x eps of accumulated round-off
    assert np.allclose(body.velocity, exact_v, rtol=0, atol=steps * EPS * np.abs(exact_v).max())
    assert np.allclose(body.position, exact_x, rtol=0, atol=steps * EPS * np.abs(exact_x).max())
    assert np.allclose(body.linear_momentum(), 2.5 * exact_v, atol=1e-12)


def _random_body(seed, scheme="midpoint"):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(3, 3))
    inertia = a @ a.T + 0.5 * np.eye(3)  # symmetric positive definite, with products of inertia
    return RigidBody(3.0, inertia, rng.normal(size=3), orientation=quat.normalise(rng.normal(size=4)),
                     angular_velocity=rng.normal(size=3), rotation_scheme=scheme)


@pytest.mark.parametrize("scheme", ["midpoint", "splitting"])
def test_torque_free_invariants(scheme):
    body = _random_body(11, scheme)
    momentum0, energy0 = body.angular_momentum(), body.kinetic_energy()
    for _ in range(2000):
        body.step(0.01)
    momentum_error = np.linalg.norm(body.angular_momentum() - momentum0) / np.linalg.norm(momentum0)
    energy_error = abs(body.kinetic_energy() - energy0) / energy0
    assert momentum_error < 1e-12  # both keep L = R Pi to round-off
    assert abs(quat.norm(body.orientation) - 1) < 1e-15
    if scheme == "midpoint":
        assert energy_error < 1e-12  # a quadratic invariant of the midpoint rule
    else:
        assert 1e-12 < energy_error < 1e-3  # O(dt^2) and bounded: not conserved, only kept close


@pytest.mark.parametrize("scheme", ["midpoint", "splitting"])
def test_constant_torque_gives_exact_angular_impulse(scheme):
    body = _random_body(5, scheme)
    torque = np.array([0.4, -1.0, 0.7])
    momentum0 = body.angular_momentum()
    for _ in range(500):
        body.step(0.01, torque=torque)
    # the half kicks add T dt exactly to the inertial L; the torque-free part keeps it
    assert np.allclose(body.angular_momentum(), momentum0 + torque * 5.0, rtol=0, atol=1e-12)


def _reference_rotation(inertia, q0, w_body0, torque, t_end):
    """Newton–Euler with a quaternion by DOP853 at rtol 1e-12: the reference trajectory."""
    inverse = np.linalg.inv(inertia)

    def rhs(t, y):
        q, w = y[:4], y[4:]
        tau = quat.rotate(quat.conjugate(q / np.linalg.norm(q)), torque)
        dq = 0.5 * quat.multiply(q, np.concatenate([[0.0], w]))
        return np.concatenate([dq, inverse @ (tau - np.cross(w, inertia @ w))])

    return solve_ivp(rhs, (0.0, t_end), np.concatenate([q0, w_body0]), method="DOP853", rtol=1e-12, atol=1e-12,
                     dense_output=True)


@pytest.mark.parametrize("scheme", ["midpoint", "splitting"])
def test_rotation_under_torque_converges_at_second_order(scheme):
    torque, t_end = np.array([0.5, -0.3, 0.8]), 2.0
    start = _random_body(9, scheme)
    reference = _reference_rotation(start._inertia, start.orientation, start.angular_velocity_body, torque, t_end)
    q_exact = quat.normalise(reference.y[:4, -1])
    errors = []
    for dt in (0.02, 0.01):
        body = _random_body(9, scheme)
        for _ in range(int(round(t_end / dt))):
            body.step(dt, torque=torque)
        errors.append(quat.to_axis_angle(quat.multiply(body.orientation, quat.conjugate(q_exact)))[1])
    assert errors[1] < 1e-3
    # Strang splitting of kick and free rotation: second order, error ratio 4 on halving dt
    assert 3.0 < errors[0] / errors[1] < 5.0


def test_dof_constraints_respected_exactly():
    rng = np.random.default_rng(4)
    inertia = np.array([[2.0, 0.3, -0.2], [0.3, 3.0, 0.4], [-0.2, 0.4, 4.0]])
    dofs = {"x": 0.3, "y": Fixed(), "roll": 0.1, "yaw": Fixed(-0.2)}
    body = RigidBody(4.0, inertia, [0.0, 1.7, 0.0], angular_velocity=[0.0, 0.5, 0.0], dofs=dofs,
                     gravity=[0.0, 0.0, -9.81])
    assert body.dof_kinds() == {"x": "fixed", "y": "fixed", "z": "free", "roll": "fixed", "pitch": "free",
                                "yaw": "fixed"}
    axis = _rz(-0.2) @ [0.0, 1.0, 0.0]  # roll and yaw held: the body can only turn about Rz(yaw) e_y
    z_moved = pitch_moved = 0.0
    for _ in range(300):
        body.step(0.01, force=rng.normal(size=3) * 10, torque=rng.normal(size=3))
        values = body.dof_values()
        assert values[0] == 0.3 and values[1] == 1.7 and values[3] == 0.1 and values[5] == -0.2  # bit for bit
        assert np.all(body.velocity[:2] == 0.0)
        roll, _, yaw = quat.to_euler_zyx(body.orientation)
        assert abs(roll - 0.1) < 1e-15 and abs(yaw + 0.2) < 1e-15  # the quaternion agrees, to round-off
        assert np.linalg.norm(np.cross(body.angular_velocity, axis)) < 1e-15
        z_moved, pitch_moved = max(z_moved, abs(values[2])), max(pitch_moved, abs(values[4]))
    assert z_moved > 1.0 and pitch_moved > 0.1  # the free DOFs did move


def test_fixed_axis_rotation_matches_exact_parabola_in_2d():
    body = RigidBody(2.0, 0.4, [0.0, 0.0], orientation=0.3, angular_velocity=-0.5,
                     dofs={"x": lambda t: 0.2 * t})
    for _ in range(400):
        body.step(0.005, force=[1.0, 2.0], torque=0.12)
    t = 2.0
    # RK4 integrates a quadratic in time exactly: round-off only
    assert abs(body.dof_values()[2] - (0.3 - 0.5 * t + 0.5 * 0.12 / 0.4 * t * t)) < 1e-13
    assert abs(body.angular_velocity - (-0.5 + 0.12 / 0.4 * t)) < 1e-13
    assert abs(body.angle - body.dof_values()[2]) < 1e-13
    assert abs(body.position[1] - 0.5 * 2.0 / 2.0 * t * t) < 1e-13
    assert abs(body.angular_momentum() - 0.4 * body.angular_velocity) < 1e-15


def test_prescribed_motion_followed_exactly():
    surge = Prescribed(lambda t: 0.5 * np.sin(2.0 * t), velocity=lambda t: np.cos(2.0 * t))
    pitch = Prescribed(lambda t: 0.1 * np.sin(3.0 * t), velocity=lambda t: 0.3 * np.cos(3.0 * t))
    yaw = Prescribed(lambda t: 0.2 * t)  # rate by central differences
    body = RigidBody(3.0, np.diag([1.0, 2.0, 3.0]), [0.0, 0.0, 0.0], time=0.1,
                     dofs={"x": surge, "roll": "fixed", "pitch": pitch, "yaw": yaw})
    assert body.position[0] == surge.position(0.1) and body.attitude[1] == pitch.position(0.1)
    for _ in range(200):
        body.step(0.01, force=[5.0, 1.0, 0.0], torque=[1.0, 2.0, 3.0])
        t = body.time
        assert body.position[0] == surge.position(t) and body.velocity[0] == surge.rate(t)
        assert body.attitude[1] == pitch.position(t) and body.attitude[2] == yaw.position(t)
        assert np.allclose(quat.to_euler_zyx(body.orientation), (0.0, pitch.position(t), yaw.position(t)),
                           atol=1e-15)
        expected_w = euler_rate_matrix(0.0, pitch.position(t)) @ [0.0, pitch.rate(t), 0.2]
        assert np.allclose(body.angular_velocity_body, expected_w, atol=1e-9)  # fd rate: ~1e-10
    # the hold that tows it: the mass times the prescribed acceleration minus the applied force
    t = body.time
    mean_acc = (surge.rate(t) - surge.rate(t - 0.01)) / 0.01
    assert abs(body.constraint_force[0] - (3.0 * mean_acc - 5.0)) < 1e-9
    assert body.constraint_force[1] == 0.0


def test_constrained_pitch_follows_the_free_body_when_roll_and_yaw_follow_it():
    # prescribe roll(t), yaw(t) of a free tumbling body: no constraint torque is needed, so the free pitch
    # of the constrained body must be the free body's pitch. Exercises B, dB/dt and the prescribed e''
    inertia, torque = np.array([[2.0, 0.1, 0.0], [0.1, 3.0, -0.2], [0.0, -0.2, 4.0]]), np.array([0.3, -0.2, 0.5])
    e0 = np.array([0.1, -0.2, 0.3])
    w0 = euler_rate_matrix(*e0[:2]) @ [0.4, 0.3, -0.5]
    reference = _reference_rotation(inertia, quat.from_euler_zyx(*e0), w0, torque, 1.2)

    def angle(k):
        return lambda t: quat.to_euler_zyx(quat.normalise(reference.sol(t)[:4]))[k]

    body = RigidBody(1.0, inertia, [0.0, 0.0, 0.0], orientation=quat.from_euler_zyx(*e0),
                     angular_velocity=quat.rotate(quat.from_euler_zyx(*e0), w0),
                     dofs={"roll": Prescribed(angle(0), fd_step=1e-3), "yaw": Prescribed(angle(2), fd_step=1e-3)})
    for _ in range(100):
        body.step(0.01, torque=torque)
    # RK4 at dt = 0.01 s (~1e-10) and difference derivatives of the dense output (~1e-7 in e'')
    assert abs(body.attitude[1] - angle(1)(1.0)) < 1e-6
    assert abs(body.attitude[1] - e0[1]) > 0.05  # and pitch did move


def test_body_points_and_rigid_velocity():
    body = _random_body(13)
    body.step(0.05, force=[1.0, 0.0, 0.0], torque=[0.0, 1.0, 0.0])
    rng = np.random.default_rng(0)
    points_body = rng.normal(size=(30, 3))
    inertial = body.to_inertial(points_body)
    assert np.allclose(body.to_body(inertial), points_body, atol=1e-14)
    masses = rng.uniform(0.5, 1.5, 30)
    velocities = body.point_velocities(points_body)
    v_g, omega = rigid_velocity(masses, inertial, velocities)
    # a rigid velocity field gives back v of its centre of gravity and w exactly
    centre = centre_of_gravity(masses, inertial)
    v_centre = body.velocity + np.cross(body.angular_velocity, centre - body.position)
    assert np.allclose(v_g, v_centre, atol=1e-13) and np.allclose(omega, body.angular_velocity, atol=1e-13)
    force, moment = resultant(inertial, np.tile([0.0, 0.0, 1.0], (30, 1)), body.position)
    assert np.allclose(force, [0, 0, 30.0]) and np.allclose(moment, np.cross(inertial - body.position,
                                                                               [0, 0, 1.0]).sum(axis=0))


def test_from_particles_and_bad_arguments():
    m, r = _box((4, 4, 4), [1.0, 1.0, 2.0], [0.0, 0.0, 1.0])
    body = RigidBody.from_particles(m, r)
    assert abs(body.mass - 2.0) < 1e-14 and np.allclose(body.position, [0, 0, 1.0])
    assert np.allclose(body.inertia, inertia_tensor(m, r))
    with pytest.raises(ValueError):
        RigidBody(1.0, np.eye(3), np.zeros(3), dofs={"heave": "fixed"})
    with pytest.raises(ValueError):
        RigidBody(1.0, np.eye(3), np.zeros(3), rotation_scheme="euler")
    with pytest.raises(ValueError):
        RigidBody(1.0, -np.eye(3), np.zeros(3))


# --- rigid part of a particle set's motion --------------------------------------------------------

@settings(max_examples=50)
@given(quaternions, vectors, st.integers(0, 2 ** 16))
def test_kabsch_recovers_random_rigid_motions(q, shift, seed):
    rng = np.random.default_rng(seed)
    reference = rng.uniform(-1.0, 1.0, size=(40, 3))
    masses = rng.uniform(0.5, 2.0, 40)
    rotation = quat.to_matrix(q)
    current = reference @ rotation.T + shift
    fit = rigid_fit(masses, reference, current)
    assert np.abs(fit.rotation - rotation).max() < 1e-12
    assert np.abs(fit.translation - (centre_of_gravity(masses, current) - centre_of_gravity(masses, reference))
                  ).max() < 1e-12
    assert np.abs(fit.deformation(reference, current)).max() < 1e-12
    assert np.abs(fit.to_body_frame(current) - reference).max() < 1e-12


@settings(max_examples=50)
@given(angles, vectors, st.integers(0, 2 ** 16))
def test_rigid_fit_2d(angle, shift, seed):
    rng = np.random.default_rng(seed)
    reference, masses = rng.uniform(-1.0, 1.0, size=(25, 2)), rng.uniform(0.5, 2.0, 25)
    c, s = np.cos(angle), np.sin(angle)
    current = reference @ np.array([[c, -s], [s, c]]).T + shift[:2]
    fit = rigid_fit(masses, reference, current)
    assert abs(np.angle(np.exp(1j * (fit.angle - angle)))) < 1e-12
    assert np.abs(fit.deformation(reference, current)).max() < 1e-12
    assert abs(quat.angle_2d(fit.quaternion) - fit.angle) < 1e-14


def test_rigid_fit_planar_set_half_turn_and_reflection():
    rng = np.random.default_rng(8)
    flat = np.column_stack([rng.uniform(-1, 1, (30, 2)), np.zeros(30)])  # rank-2 covariance
    masses = np.ones(30)
    rotation = quat.to_matrix(quat.from_axis_angle([1.0, 2.0, 0.5], math.pi))
    fit = rigid_fit(masses, flat, flat @ rotation.T)
    assert np.abs(fit.rotation - rotation).max() < 1e-12
    mirrored = flat * [1.0, 1.0, -1.0] + rng.normal(size=(30, 3)) * [0, 0, 0.1]
    assert abs(np.linalg.det(rigid_fit(masses, flat, mirrored).rotation) - 1.0) < 1e-12  # never a reflection


def test_deformation_remainder_carries_no_net_translation_or_moment():
    rng = np.random.default_rng(6)
    reference, masses = rng.normal(size=(60, 3)), rng.uniform(0.5, 2.0, 60)
    rotation = quat.to_matrix(quat.normalise(rng.normal(size=4)))
    current = (reference + 0.05 * rng.normal(size=(60, 3))) @ rotation.T + [1.0, 2.0, 3.0]
    fit = rigid_fit(masses, reference, current)
    remainder = fit.deformation(reference, current)
    arm = fit.rigid_positions(reference) - fit.centre
    # stationarity of the least-squares fit: the remainder has zero mass-weighted mean and moment
    assert np.abs(masses @ remainder).max() < 1e-12
    assert np.abs(np.einsum("i,ij->j", masses, np.cross(arm, remainder))).max() < 1e-12
    tensors = rng.normal(size=(60, 3, 3))
    rotated = np.einsum("ij,njk,lk->nil", fit.rotation, tensors, fit.rotation)
    assert np.allclose(fit.tensors_to_body_frame(rotated), tensors, atol=1e-13)
    assert np.allclose(fit.vectors_to_body_frame(remainder), remainder @ fit.rotation)


# --- the quick verification problems -------------------------------------------------------------

@pytest.mark.parametrize("name", ["rigid-body", "rigid-frame"])
def test_quick_rigid_verification_passes(name, tmp_path):
    result = quick_result(name)
    assert len(result.metrics) >= 9
    failed = {k: (m.value, m.tolerance) for k, m in result.metrics.items() if not m.passed}
    assert not failed, f"{name}: {failed}"
    png = tmp_path / f"{name}.png"
    PROBLEMS[name].plot(result, str(png))
    assert png.stat().st_size > 10_000
