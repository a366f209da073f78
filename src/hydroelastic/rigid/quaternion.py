"""Unit quaternion algebra for the orientation of a rigid body (docs/method.md section 5).

Conventions, used everywhere in ``hydroelastic.rigid``:

- ``q = (w, x, y, z)``, scalar first, Hamilton product.
- A unit ``q`` is the orientation of the body: it rotates body-frame vectors into the inertial
  frame, ``v_inertial = q v_body q*``, which is ``to_matrix(q) @ v_body``.
- Euler angles are ZYX (yaw ``psi`` about z, then pitch ``theta`` about the new y, then roll
  ``phi`` about the newest x): ``R = Rz(psi) Ry(theta) Rx(phi)``, radians. The ship convention.
- In 2D the body turns about z only; its angle is the yaw.

Functions accept one quaternion ``(4,)`` or a stack ``(..., 4)`` where that is cheap to allow.
"""
from __future__ import annotations

import numpy as np


def identity() -> np.ndarray:
    """The identity rotation (1, 0, 0, 0) (dimensionless)."""
    return np.array([1.0, 0.0, 0.0, 0.0])


def multiply(p, q) -> np.ndarray:
    """Hamilton product p q (dimensionless): the rotation q followed by the rotation p."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw], axis=-1)


def conjugate(q) -> np.ndarray:
    """Conjugate q* = (w, -x, -y, -z) (dimensionless): the inverse rotation of a unit q."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def norm(q) -> np.ndarray | float:
    """Euclidean norm |q| (dimensionless); 1 for a rotation."""
    return np.linalg.norm(np.asarray(q, dtype=float), axis=-1)


def normalise(q) -> np.ndarray:
    """q / |q| (dimensionless), with the sign chosen so that w >= 0 (q and -q are the same rotation)."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise ValueError("cannot normalise a zero quaternion")
    sign = np.where(q[..., :1] < 0.0, -1.0, 1.0)
    return sign * q / n


def cross(a, b) -> np.ndarray:
    """Cross product a x b of 3-vectors or stacks (..., 3) (product of the units); np.cross is ~10x slower here."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def rotate(q, v) -> np.ndarray:
    """The vector(s) v (any unit) rotated by the unit quaternion q: q v q*, same unit as v."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    w = q[..., :1]
    u = q[..., 1:]
    # v + 2 w (u x v) + 2 u x (u x v): two cross products instead of two quaternion products
    t = 2.0 * cross(u, v)
    return v + w * t + cross(u, t)


def to_matrix(q) -> np.ndarray:
    """Rotation matrix R (3, 3) of the unit quaternion q (body to inertial, dimensionless)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r = np.empty(q.shape[:-1] + (3, 3))
    r[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[..., 0, 1] = 2.0 * (x * y - w * z)
    r[..., 0, 2] = 2.0 * (x * z + w * y)
    r[..., 1, 0] = 2.0 * (x * y + w * z)
    r[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[..., 1, 2] = 2.0 * (y * z - w * x)
    r[..., 2, 0] = 2.0 * (x * z - w * y)
    r[..., 2, 1] = 2.0 * (y * z + w * x)
    r[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return r


def from_matrix(matrix) -> np.ndarray:
    """Unit quaternion (w >= 0) of a rotation matrix (3, 3) (Shepperd's method, dimensionless)."""
    r = np.asarray(matrix, dtype=float)
    if r.shape != (3, 3):
        return np.stack([from_matrix(m) for m in r.reshape(-1, 3, 3)]).reshape(r.shape[:-2] + (4,))
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    # divide by the largest of the four candidate components, so no cancellation near 180 degrees
    k = int(np.argmax([trace, r[0, 0], r[1, 1], r[2, 2]]))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 - r[0, 0] + r[1, 1] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 - r[0, 0] - r[1, 1] + r[2, 2])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    return normalise(np.array(q))


def from_axis_angle(axis, angle: float) -> np.ndarray:
    """Unit quaternion of a rotation by angle (rad) about axis (any length, not zero)."""
    axis = np.asarray(axis, dtype=float)
    length = np.linalg.norm(axis)
    if length == 0.0:
        raise ValueError("rotation axis must not be zero")
    half = 0.5 * float(angle)
    return np.concatenate([[np.cos(half)], np.sin(half) * axis / length])


def to_axis_angle(q) -> tuple[np.ndarray, float]:
    """Unit axis and angle in [0, pi] (rad) of the unit quaternion q; axis (1, 0, 0) for no rotation."""
    q = normalise(q)
    s = np.linalg.norm(q[1:])
    if s == 0.0:
        return np.array([1.0, 0.0, 0.0]), 0.0
    # atan2 keeps full precision for small and for near-pi angles, where acos would not
    return q[1:] / s, 2.0 * float(np.arctan2(s, q[0]))


def from_rotation_vector(vector) -> np.ndarray:
    """Unit quaternion exp(v / 2) of the rotation vector v (axis times angle, rad)."""
    v = np.asarray(vector, dtype=float)
    angle = np.linalg.norm(v)
    half = 0.5 * angle
    # sin(a/2)/a by its series where a is tiny, so v -> 0 is smooth
    factor = 0.5 - angle * angle / 48.0 if angle < 1e-4 else np.sin(half) / angle
    return np.concatenate([[np.cos(half)], factor * v])


def from_euler_zyx(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Unit quaternion of ZYX Euler angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    cy, sy = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    return np.array([cy * cp * cr + sy * sp * sr,
                     cy * cp * sr - sy * sp * cr,
                     cy * sp * cr + sy * cp * sr,
                     sy * cp * cr - cy * sp * sr])


def to_euler_zyx(q) -> tuple[float, float, float]:
    """ZYX Euler angles (roll, pitch, yaw) in rad of the unit quaternion q; pitch in [-pi/2, pi/2]."""
    w, x, y, z = (float(c) for c in np.asarray(q, dtype=float))
    r21 = 2.0 * (y * z + w * x)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    r20 = 2.0 * (x * z - w * y)
    r10 = 2.0 * (x * y + w * z)
    r00 = 1.0 - 2.0 * (y * y + z * z)
    roll = np.arctan2(r21, r22)
    # atan2 with cos(pitch) = |(R21, R22)| rather than asin(-R20): full precision near +-90 degrees
    pitch = np.arctan2(-r20, np.hypot(r21, r22))
    yaw = np.arctan2(r10, r00)
    return float(roll), float(pitch), float(yaw)


def from_angle_2d(angle: float) -> np.ndarray:
    """Unit quaternion of a planar rotation by angle (rad) about z."""
    return np.array([np.cos(0.5 * angle), 0.0, 0.0, np.sin(0.5 * angle)])


def angle_2d(q) -> float:
    """Planar rotation angle (rad) in (-pi, pi] of a unit quaternion that turns about z only."""
    q = np.asarray(q, dtype=float)
    angle = 2.0 * float(np.arctan2(q[3], q[0]))
    return angle - 2.0 * np.pi if angle > np.pi else angle + 2.0 * np.pi if angle <= -np.pi else angle
