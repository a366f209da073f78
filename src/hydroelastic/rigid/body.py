"""Newton–Euler motion of a rigid body with per-DOF constraints (docs/method.md section 5).

Translation ``M dv/dt = F + M g`` and rotation ``I dw/dt + w x I w = T`` (body frame), with
the force ``F`` (N, inertial frame) and the torque ``T`` about the centre of gravity (N m,
inertial frame) held constant over a step, as the coupling hands them over once per solid
sub-step.

Each degree of freedom (3D: x, y, z of the centre of gravity, roll, pitch, yaw as ZYX Euler
angles; 2D: x, y, angle) is free, fixed, or prescribed as a function of time.

- Translation: free components by kick-drift-kick, exact for a constant force; constrained
  components take their prescribed value and rate at the end of the step, exactly.
- Rotation, all three angles free: a Strang splitting, half torque kick on the inertial
  angular momentum, torque-free rotation, half kick. The torque-free part is a registered
  scheme (:data:`ROTATION_SCHEMES`):

  ``"midpoint"`` (default): implicit midpoint on Euler's equations ``dPi/dt = Pi x I^-1 Pi``
  (body angular momentum ``Pi``), which keeps both quadratic invariants, the energy
  ``Pi.I^-1 Pi / 2`` and ``|Pi|^2``, to the Newton tolerance; the orientation is advanced
  by the Cayley transform of ``h w_mid``, which is exactly the rotation that carries
  ``Pi_(n+1)`` back to ``Pi_n``, so the inertial ``L = R Pi`` is kept to round-off.
  (Austin, Krishnaprasad and Wang 1993.)

  ``"splitting"``: the symplectic splitting of Dullweber, Leimkuhler and McLachlan (1997),
  exact rotations about the principal axes in the sequence 1 2 3 2 1; keeps ``L`` to
  round-off and the energy to O(h^2), bounded.

- Rotation with any angle fixed or prescribed: the Euler angles are the generalised
  coordinates. With ``w_b = B(e) de/dt`` the Newton–Euler equation projected on the free
  angles (ideal constraints do no work along them) reads
  ``(B_f^T I B_f) e_f'' = B_f^T (T_b - w_b x I w_b - I dB/dt de/dt - I B_c e_c'')``,
  advanced by classical RK4 (exact for a constant load about a fixed axis). ZYX angles are
  singular at pitch = +-90 degrees with roll and yaw both free; that case raises.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import quaternion as quat
from .inertia import mass_properties, principal_axes

DOF_NAMES = {3: ("x", "y", "z", "roll", "pitch", "yaw"), 2: ("x", "y", "angle")}
_DOF_INDEX_2D = (0, 1, 5)  # 2D x, y, angle are 3D x, y, yaw


@dataclass(frozen=True)
class Fixed:
    """A DOF held at value (m or rad); None: held where it is when the body is built."""

    value: float | None = None

    def position(self, t: float) -> float:
        """The held value (m or rad)."""
        return float(self.value)

    def rate(self, t: float) -> float:
        """Zero (m/s or rad/s)."""
        return 0.0

    def acceleration(self, t: float) -> float:
        """Zero (m/s^2 or rad/s^2)."""
        return 0.0


@dataclass(frozen=True)
class Prescribed:
    """A DOF given as a function of time (s -> m or rad), with optional exact rate and acceleration.

    Missing derivatives come from central differences of step ``fd_step`` (s): about 1e-10
    relative error in the rate and 1e-8 in the acceleration for motions slow on that scale.
    """

    motion: Callable[[float], float]
    velocity: Callable[[float], float] | None = None
    accel: Callable[[float], float] | None = None
    fd_step: float = 1e-4

    @classmethod
    def constant_rate(cls, start: float, rate: float) -> "Prescribed":
        """A DOF moving at ``rate`` (m/s or rad/s) from ``start`` (m or rad) at t = 0, with exact derivatives."""
        start, rate = float(start), float(rate)
        return cls(lambda t: start + rate * t, velocity=lambda t: rate, accel=lambda t: 0.0)

    def position(self, t: float) -> float:
        """Prescribed value at time t (m or rad)."""
        return float(self.motion(t))

    def rate(self, t: float) -> float:
        """Prescribed rate at time t (m/s or rad/s)."""
        if self.velocity is not None:
            return float(self.velocity(t))
        h = 0.1 * self.fd_step  # first differences tolerate a smaller step than second ones
        return (float(self.motion(t + h)) - float(self.motion(t - h))) / (2.0 * h)

    def acceleration(self, t: float) -> float:
        """Prescribed acceleration at time t (m/s^2 or rad/s^2)."""
        if self.accel is not None:
            return float(self.accel(t))
        h = self.fd_step
        if self.velocity is not None:
            return (float(self.velocity(t + h)) - float(self.velocity(t - h))) / (2.0 * h)
        return (float(self.motion(t + h)) - 2.0 * float(self.motion(t)) + float(self.motion(t - h))) / (h * h)


def _as_dof(spec):
    """None for a free DOF, else a Fixed or Prescribed."""
    if spec is None or (isinstance(spec, str) and spec == "free"):
        return None
    if isinstance(spec, str) and spec == "fixed":
        return Fixed()
    if isinstance(spec, (Fixed, Prescribed)):
        return spec
    if callable(spec):
        return Prescribed(spec)
    if isinstance(spec, (int, float, np.floating, np.integer)):
        return Fixed(float(spec))
    raise ValueError(f"a DOF is 'free', 'fixed', a number, a function of time or Prescribed; got {spec!r}")


def euler_rate_matrix(roll: float, pitch: float) -> np.ndarray:
    """B (3, 3) with body angular velocity w_b = B (roll, pitch, yaw)' for ZYX angles (rad -> dimensionless)."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    return np.array([[1.0, 0.0, -sp],
                     [0.0, cr, sr * cp],
                     [0.0, -sr, cr * cp]])


def _euler_rate_matrix_dot(roll, pitch, roll_rate, pitch_rate) -> np.ndarray:
    """dB/dt (1/s) along the motion."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    d_roll = np.array([[0.0, 0.0, 0.0], [0.0, -sr, cr * cp], [0.0, -cr, -sr * cp]])
    d_pitch = np.array([[0.0, 0.0, -cp], [0.0, 0.0, -sr * sp], [0.0, 0.0, -cr * sp]])
    return roll_rate * d_roll + pitch_rate * d_pitch


def _skew(a) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _midpoint(body: "RigidBody", momentum: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Torque-free rotation over h: implicit midpoint on Pi, Cayley update of q. Returns (Pi_new, dq)."""
    w_inv = np.diag(1.0 / body._moments)
    p0 = momentum
    p1 = p0.copy()
    scale = max(float(np.linalg.norm(p0)), np.finfo(float).tiny)
    eye = np.eye(3)
    last = np.inf
    for _ in range(30):
        pm = 0.5 * (p0 + p1)
        wm = w_inv @ pm
        residual = p1 - p0 - h * quat.cross(pm, wm)
        jacobian = eye - 0.5 * h * (_skew(pm) @ w_inv - _skew(wm))
        delta = np.linalg.solve(jacobian, residual)
        p1 = p1 - delta
        size = float(np.linalg.norm(delta))
        # Newton converges quadratically; stop at round-off, or when round-off noise stops it shrinking
        if size <= 1e-16 * scale or size >= last:
            break
        last = size
    wm = w_inv @ (0.5 * (p0 + p1))
    # cay(h [w]x) as a quaternion is (1, h w / 2) normalised
    return p1, quat.normalise(np.concatenate([[1.0], 0.5 * h * wm]))


def _splitting(body: "RigidBody", momentum: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Torque-free rotation over h: DLM 1997 splitting, principal-axis rotations 1 2 3 2 1. Returns (Pi_new, dq)."""
    moments = body._moments
    pi = momentum.copy()
    dq = quat.identity()
    for k, tau in ((0, 0.5 * h), (1, 0.5 * h), (2, h), (1, 0.5 * h), (0, 0.5 * h)):
        angle = tau * pi[k] / moments[k]
        i, j = (k + 1) % 3, (k + 2) % 3
        c, s = np.cos(angle), np.sin(angle)
        # Pi turns by -angle about axis k while the frame turns by +angle: R Pi is unchanged
        pi[i], pi[j] = c * pi[i] + s * pi[j], -s * pi[i] + c * pi[j]
        axis = np.zeros(3)
        axis[k] = 1.0
        dq = quat.multiply(dq, quat.from_axis_angle(axis, angle))
    return pi, quat.normalise(dq)


#: Torque-free rotation schemes by name, in the principal frame (diagonal inertia, ``body._moments``):
#: fn(body, Pi, h) -> (Pi_new, dq), the orientation of the principal frame going to q dq.
ROTATION_SCHEMES: dict[str, Callable] = {"midpoint": _midpoint, "splitting": _splitting}


class RigidBody:
    """A rigid body: mass (kg), inertia about r_g in the body frame (kg m^2), position of r_g (m),
    velocity (m/s), orientation (unit quaternion, body to inertial), angular velocity (rad/s).

    ``dofs`` maps DOF names (3D: x, y, z, roll, pitch, yaw; 2D: x, y, angle) to ``"free"``
    (default), ``"fixed"`` (held where it starts), a number (held there, m or rad), a function
    of time or :class:`Prescribed`. Constrained DOFs take their value at ``time`` on construction.
    2D bodies take 2-vectors, a scalar I_zz, an angle for ``orientation`` and a scalar rate.
    """

    def __init__(self, mass: float, inertia, position, velocity=None, orientation=None, angular_velocity=None,
                 dofs: dict | None = None, gravity=None, time: float = 0.0, rotation_scheme: str = "midpoint"):
        position = np.asarray(position, dtype=float).reshape(-1)
        self.dimension = int(position.shape[0])
        if self.dimension not in (2, 3):
            raise ValueError("position must have 2 or 3 components")
        if mass <= 0.0:
            raise ValueError("mass must be positive")
        if rotation_scheme not in ROTATION_SCHEMES:
            raise ValueError(f"unknown rotation scheme {rotation_scheme!r}; known: {sorted(ROTATION_SCHEMES)}")
        self.mass = float(mass)
        self.rotation_scheme = rotation_scheme
        self.time = float(time)
        if self.dimension == 2:
            izz = float(inertia)
            if izz <= 0.0:
                raise ValueError("I_zz must be positive")
            # only I_zz acts: roll and pitch are held, and w x I w = 0 for w along z
            self._inertia = izz * np.eye(3)
        else:
            self._inertia = 0.5 * (np.asarray(inertia, dtype=float) + np.asarray(inertia, dtype=float).T)
        self._moments, self._axes = principal_axes(self._inertia)
        if self._moments[0] <= 0.0:
            raise ValueError("inertia must be positive definite")
        self._q_axes = quat.from_matrix(self._axes)
        self._axes = quat.to_matrix(self._q_axes)  # the exact matrix of q_axes, so the two frames agree
        self._x = self._pad(position)
        self._v = self._pad(velocity)
        self.gravity = self._pad(gravity)
        if orientation is None:
            self._q = quat.identity()
        elif self.dimension == 2 and np.ndim(orientation) == 0:
            self._q = quat.from_angle_2d(float(orientation))
        else:
            self._q = quat.normalise(orientation)
        if angular_velocity is None:
            w = np.zeros(3)
        elif self.dimension == 2:
            w = np.array([0.0, 0.0, float(angular_velocity)])
        else:
            w = np.asarray(angular_velocity, dtype=float).reshape(3)
        self._wb = quat.rotate(quat.conjugate(self._q), w)
        self._set_dofs(dofs or {})
        #: N, inertial, shape (d,): the mean force that held the constrained translations over the last step
        self.constraint_force = np.zeros(self.dimension)

    # -- construction helpers -------------------------------------------------------------------

    @classmethod
    def from_particles(cls, masses, positions, **kwargs) -> "RigidBody":
        """A body with the particles' mass, r_g and inertia; body frame axes = inertial axes at the start."""
        props = mass_properties(masses, positions)
        return cls(props.mass, props.inertia, props.centre, **kwargs)

    def _pad(self, vector) -> np.ndarray:
        out = np.zeros(3)
        if vector is not None:
            out[:self.dimension] = np.asarray(vector, dtype=float).reshape(self.dimension)
        return out

    def _set_dofs(self, dofs: dict) -> None:
        names = DOF_NAMES[self.dimension]
        unknown = set(dofs) - set(names)
        if unknown:
            raise ValueError(f"unknown DOF names {sorted(unknown)}; a {self.dimension}D body has {names}")
        specs: list = [None] * 6
        if self.dimension == 2:
            specs[2] = specs[3] = specs[4] = Fixed(0.0)  # out of the plane
            for name, index in zip(names, _DOF_INDEX_2D):
                specs[index] = _as_dof(dofs.get(name))
            self._q = quat.from_angle_2d(quat.angle_2d(self._q))
            self._x[2] = self._v[2] = 0.0
        else:
            for index, name in enumerate(names):
                specs[index] = _as_dof(dofs.get(name))
        self._free_rotation = all(s is None for s in specs[3:])
        # the free schemes carry orientation and angular momentum of the principal frame as the state:
        # converting to the body frame and back every step would bias L by round-off (~1e-12 per 2e3 steps)
        self._q_principal = quat.multiply(self._q, self._q_axes)
        self._pi_principal = self._axes.T @ (self._inertia @ self._wb)
        if not self._free_rotation:
            self._euler = np.array(quat.to_euler_zyx(self._q))
            self._euler_rate = np.linalg.solve(euler_rate_matrix(*self._euler[:2]), self._wb)
        start = np.concatenate([self._x, self._euler if not self._free_rotation else np.zeros(3)])
        for index, spec in enumerate(specs):
            if isinstance(spec, Fixed) and spec.value is None:
                specs[index] = Fixed(float(start[index]))
        self._dofs = tuple(specs)
        self._apply_translation_constraints(self.time)
        if not self._free_rotation:
            self._apply_rotation_constraints(self.time)

    def _apply_translation_constraints(self, t: float) -> None:
        for k in range(3):
            spec = self._dofs[k]
            if spec is not None:
                self._x[k] = spec.position(t)
                self._v[k] = spec.rate(t)

    def _apply_rotation_constraints(self, t: float) -> None:
        for k in range(3):
            spec = self._dofs[3 + k]
            if spec is not None:
                self._euler[k] = spec.position(t)
                self._euler_rate[k] = spec.rate(t)
        self._q = quat.normalise(quat.from_euler_zyx(*self._euler))
        self._wb = euler_rate_matrix(*self._euler[:2]) @ self._euler_rate

    # -- state, in the body's own dimension -------------------------------------------------------

    @property
    def position(self) -> np.ndarray:
        """Centre of gravity r_g (m), inertial frame, shape (d,)."""
        return self._x[:self.dimension].copy()

    @property
    def velocity(self) -> np.ndarray:
        """Velocity of r_g (m/s), inertial frame, shape (d,)."""
        return self._v[:self.dimension].copy()

    @property
    def orientation(self) -> np.ndarray:
        """Unit quaternion (w, x, y, z), body to inertial (dimensionless)."""
        return self._q.copy()

    @property
    def rotation_matrix(self) -> np.ndarray:
        """Rotation matrix R (3, 3) body to inertial (2D: the upper-left (2, 2)) (dimensionless)."""
        r = quat.to_matrix(self._q)
        return r[:2, :2].copy() if self.dimension == 2 else r

    @property
    def angular_velocity(self):
        """Angular velocity (rad/s): inertial-frame vector (3,) in 3D, scalar about z in 2D."""
        w = quat.rotate(self._q, self._wb)
        return float(w[2]) if self.dimension == 2 else w

    @property
    def angular_velocity_body(self) -> np.ndarray:
        """Angular velocity in the body frame (rad/s), shape (3,)."""
        return self._wb.copy()

    @property
    def inertia(self):
        """Inertia about r_g in the body frame (kg m^2): (3, 3) in 3D, I_zz in 2D."""
        return float(self._inertia[2, 2]) if self.dimension == 2 else self._inertia.copy()

    @property
    def angle(self) -> float:
        """Planar rotation angle (rad) of a 2D body, in (-pi, pi]."""
        return quat.angle_2d(self._q)

    @property
    def attitude(self) -> np.ndarray:
        """ZYX Euler angles (roll, pitch, yaw) (rad); constrained angles are exactly their prescribed values."""
        return self._euler.copy() if not self._free_rotation else np.array(quat.to_euler_zyx(self._q))

    def dof_values(self) -> np.ndarray:
        """The DOFs in DOF_NAMES order (m, rad); the 2D angle is unwrapped (the integrated yaw)."""
        values = np.concatenate([self._x, self.attitude])
        return values[list(_DOF_INDEX_2D)] if self.dimension == 2 else values

    def dof_kinds(self) -> dict[str, str]:
        """'free', 'fixed' or 'prescribed' for each DOF name."""
        kinds = ["free" if s is None else "fixed" if isinstance(s, Fixed) else "prescribed" for s in self._dofs]
        index = _DOF_INDEX_2D if self.dimension == 2 else range(6)
        return {name: kinds[i] for name, i in zip(DOF_NAMES[self.dimension], index)}

    def kinetic_energy(self) -> float:
        """Kinetic energy M |v|^2 / 2 + w_b . I w_b / 2 (J)."""
        return 0.5 * self.mass * float(self._v @ self._v) + 0.5 * float(self._wb @ self._inertia @ self._wb)

    def linear_momentum(self) -> np.ndarray:
        """Linear momentum M v (kg m/s), inertial frame, shape (d,)."""
        return self.mass * self.velocity

    def angular_momentum(self):
        """Angular momentum about r_g, R I w_b (kg m^2/s): inertial vector (3,) in 3D, L_z in 2D."""
        momentum = quat.rotate(self._q, self._inertia @ self._wb)
        return float(momentum[2]) if self.dimension == 2 else momentum

    # -- body points ---------------------------------------------------------------------------

    def _points3(self, points) -> np.ndarray:
        p = np.atleast_2d(np.asarray(points, dtype=float))
        if self.dimension == 2:
            p = np.column_stack([p, np.zeros(len(p))])
        return p

    def to_inertial(self, points_body) -> np.ndarray:
        """Inertial positions r_g + R p (m) of body-frame points p (m, relative to r_g), shape (N, d)."""
        p = quat.rotate(self._q, self._points3(points_body)) + self._x
        return p[:, :self.dimension]

    def to_body(self, points) -> np.ndarray:
        """Body-frame coordinates R^T (r - r_g) (m) of inertial points r (m), shape (N, d)."""
        p = quat.rotate(quat.conjugate(self._q), self._points3(points) - self._x)
        return p[:, :self.dimension]

    def point_velocities(self, points_body) -> np.ndarray:
        """Velocities v + w x R p (m/s) of body-frame points p (m), inertial frame, shape (N, d)."""
        arm = quat.rotate(self._q, self._points3(points_body))
        w = quat.rotate(self._q, self._wb)
        return (self._v + quat.cross(w, arm))[:, :self.dimension]

    # -- one step ------------------------------------------------------------------------------

    def step(self, dt: float, force=None, torque=None) -> None:
        """Advance by dt (s) under force (N, inertial) and torque about r_g (N m, inertial; scalar in 2D)."""
        dt = float(dt)
        f = self._pad(force)
        if torque is None:
            t = np.zeros(3)
        elif self.dimension == 2:
            t = np.array([0.0, 0.0, float(torque)])
        else:
            t = np.asarray(torque, dtype=float).reshape(3)
        self._step_translation(dt, f)
        if self._free_rotation:
            self._step_free_rotation(dt, t)
        else:
            self._step_constrained_rotation(dt, t)
        self.time += dt

    def kick(self, dt: float, force=None, torque=None) -> None:
        """Change the velocities by the impulse of force (N) and torque about r_g (N m) held over dt (s), in place.

        The half kicks of a force that depends on the position (contact), around :meth:`step` under
        the others: kick(dt/2, F(x_n)), step(dt), kick(dt/2, F(x_n+1)) is kick-drift-kick for it.
        Only free DOFs move: the free translations by F dt / M, the free rotation by its angular
        momentum T dt (all angles free) or, with angles held, its free Euler rates by the impulse
        projected on them, (B_f^T I B_f) de_f = B_f^T R^T T dt.
        """
        dt = float(dt)
        f = self._pad(force)
        free = np.array([s is None for s in self._dofs[:3]])
        self._v[free] += dt * f[free] / self.mass
        if torque is None:
            return
        t = np.array([0.0, 0.0, float(torque)]) if self.dimension == 2 else np.asarray(torque, dtype=float).reshape(3)
        if self._free_rotation:
            self._pi_principal = self._pi_principal + dt * quat.rotate(quat.conjugate(self._q_principal), t)
            self._wb = self._axes @ (self._pi_principal / self._moments)
            return
        angles = np.array([s is None for s in self._dofs[3:]])
        if not angles.any():
            return
        if self.dimension == 2:
            self._euler_rate[2] += dt * t[2] / self._inertia[2, 2]
            self._wb = euler_rate_matrix(*self._euler[:2]) @ self._euler_rate
            return
        b = euler_rate_matrix(*self._euler[:2])
        b_free = b[:, angles]
        impulse = b_free.T @ quat.rotate(quat.conjugate(self._q), t)
        self._euler_rate[angles] += dt * np.linalg.solve(b_free.T @ self._inertia @ b_free, impulse)
        self._wb = b @ self._euler_rate

    def _step_translation(self, dt: float, force: np.ndarray) -> None:
        acceleration = force / self.mass + self.gravity
        v_old = self._v.copy()
        free = np.array([s is None for s in self._dofs[:3]])
        # kick-drift-kick collapsed: exact for a force held over the step
        self._x[free] += dt * self._v[free] + 0.5 * dt * dt * acceleration[free]
        self._v[free] += dt * acceleration[free]
        self._apply_translation_constraints(self.time + dt)
        if dt > 0.0:
            held = self.mass * ((self._v - v_old) / dt - acceleration)
            held[free] = 0.0
            self.constraint_force = held[:self.dimension]

    def _step_free_rotation(self, dt: float, torque: np.ndarray) -> None:
        # half kick on the inertial angular momentum (dL/dt = T), torque-free rotation, half kick
        # the kick dL = T dt/2 is applied in the rotating frame: rotating Pi out to L and back every step
        # would bias |Pi| by round-off (~1e-12 of L after 1e4 steps through a flip)
        pi = self._pi_principal + 0.5 * dt * quat.rotate(quat.conjugate(self._q_principal), torque)
        pi, dq = ROTATION_SCHEMES[self.rotation_scheme](self, pi, dt)
        # renormalised every step so round-off cannot accumulate over long runs
        self._q_principal = quat.normalise(quat.multiply(self._q_principal, dq))
        self._pi_principal = pi + 0.5 * dt * quat.rotate(quat.conjugate(self._q_principal), torque)
        # the body-frame state is derived, never fed back
        self._q = quat.normalise(quat.multiply(self._q_principal, quat.conjugate(self._q_axes)))
        self._wb = self._axes @ (self._pi_principal / self._moments)

    def _euler_acceleration(self, t: float, angles: np.ndarray, rates: np.ndarray, torque: np.ndarray,
                            free: np.ndarray) -> np.ndarray:
        """Second derivatives (rad/s^2) of the free Euler angles, constrained ones taken at time t."""
        angles, rates = angles.copy(), rates.copy()
        constrained_acc = np.zeros(3)
        for k in np.flatnonzero(~free):
            spec = self._dofs[3 + k]
            angles[k], rates[k], constrained_acc[k] = spec.position(t), spec.rate(t), spec.acceleration(t)
        b = euler_rate_matrix(angles[0], angles[1])
        b_dot = _euler_rate_matrix_dot(angles[0], angles[1], rates[0], rates[1])
        w = b @ rates
        inertia = self._inertia
        torque_body = quat.rotate(quat.conjugate(quat.from_euler_zyx(*angles)), torque)
        rhs = torque_body - quat.cross(w, inertia @ w) - inertia @ (b_dot @ rates) - inertia @ (b @ constrained_acc)
        b_free = b[:, free]
        matrix = b_free.T @ inertia @ b_free
        if np.linalg.cond(matrix) > 1e12:
            raise FloatingPointError("ZYX Euler angles singular (pitch near +-90 degrees with roll and yaw free)")
        return np.linalg.solve(matrix, b_free.T @ rhs)

    def _step_constrained_rotation(self, dt: float, torque: np.ndarray) -> None:
        free = np.array([s is None for s in self._dofs[3:]])
        if self.dimension == 2 and free[2]:
            # in the plane (roll = pitch = 0, B = I, w x I w = 0) the equation is I_zz angle'' = T_z: exact
            # for the constant torque as the translation is (RK4 gives the same to round-off, 30 times slower)
            acceleration = torque[2] / self._inertia[2, 2]
            self._euler[2] += dt * self._euler_rate[2] + 0.5 * dt * dt * acceleration
            self._euler_rate[2] += dt * acceleration
        elif free.any():
            t0, e0, r0 = self.time, self._euler.copy(), self._euler_rate.copy()

            def derivative(t, e, r):
                a = np.zeros(3)
                a[free] = self._euler_acceleration(t, e, r, torque, free)
                return r.copy(), a

            k1e, k1r = derivative(t0, e0, r0)
            k2e, k2r = derivative(t0 + 0.5 * dt, e0 + 0.5 * dt * k1e, r0 + 0.5 * dt * k1r)
            k3e, k3r = derivative(t0 + 0.5 * dt, e0 + 0.5 * dt * k2e, r0 + 0.5 * dt * k2r)
            k4e, k4r = derivative(t0 + dt, e0 + dt * k3e, r0 + dt * k3r)
            self._euler[free] = (e0 + dt / 6.0 * (k1e + 2 * k2e + 2 * k3e + k4e))[free]
            self._euler_rate[free] = (r0 + dt / 6.0 * (k1r + 2 * k2r + 2 * k3r + k4r))[free]
        self._apply_rotation_constraints(self.time + dt)


def resultant(positions, forces, centre) -> tuple[np.ndarray, np.ndarray | float]:
    """Net force sum f_i (N) and torque sum (r_i - c) x f_i about centre c (N m; scalar in 2D) of point forces."""
    r = np.asarray(positions, dtype=float)
    f = np.asarray(forces, dtype=float)
    arm = r - np.asarray(centre, dtype=float)
    total = f.sum(axis=0)
    if r.shape[1] == 2:
        return total, float(np.sum(arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0]))
    return total, quat.cross(arm, f).sum(axis=0)
