"""The rigid part of a particle set's motion, and what is left: the deformation (docs/method.md section 5).

Given reference positions ``X`` and current positions ``x`` of particles with masses ``m``,
the best rigid fit ``x ~ c + R (X - C)`` minimises ``sum m |x - c - R (X - C)|^2``:

- ``C`` and ``c`` are the reference and current centres of gravity (the mean displacement,
  the paper's eq. 18-20);
- ``R`` is the rotation of the polar decomposition of the mass-weighted covariance
  ``H = sum m (X - C)(x - c)^T`` (Kabsch 1976): ``H = U S V^T``, ``R = V diag(1, .., det(V U^T)) U^T``.
  In 2D this is closed form, ``angle = atan2(sum m (a x b), sum m (a . b))``. Exact for any
  angle, unlike the small-rotation form of the paper's eq. 21-24.

The remainder ``x - c - R (X - C)`` is the deformation. Mapping the current positions back
with ``R^T`` gives them in the body frame, where strain from the deformation gradient against
the reference configuration contains no rigid rotation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import quaternion as quat
from .inertia import _check, centre_of_gravity, inertia_tensor


@dataclass(frozen=True)
class RigidFit:
    """Best-fit rigid motion: reference centre C (m), current centre c (m), rotation R (d, d)."""

    reference_centre: np.ndarray
    centre: np.ndarray
    rotation: np.ndarray

    @property
    def dimension(self) -> int:
        """2 or 3."""
        return int(self.centre.shape[0])

    @property
    def translation(self) -> np.ndarray:
        """Displacement of the centre of gravity c - C (m)."""
        return self.centre - self.reference_centre

    @property
    def angle(self) -> float:
        """Rotation angle (rad) in (-pi, pi] of a 2D fit."""
        return float(np.arctan2(self.rotation[1, 0], self.rotation[0, 0]))

    @property
    def quaternion(self) -> np.ndarray:
        """The rotation as a unit quaternion (w >= 0) (dimensionless); a 2D fit turns about z."""
        if self.dimension == 2:
            return quat.normalise(quat.from_angle_2d(self.angle))
        return quat.from_matrix(self.rotation)

    def rigid_positions(self, reference) -> np.ndarray:
        """Positions c + R (X - C) (m) the reference points X (m) would have under the rigid motion alone."""
        return self.centre + (np.asarray(reference, dtype=float) - self.reference_centre) @ self.rotation.T

    def deformation(self, reference, current) -> np.ndarray:
        """Deformation remainder x - c - R (X - C) (m), inertial frame, shape (N, d)."""
        return np.asarray(current, dtype=float) - self.rigid_positions(reference)

    def to_body_frame(self, current) -> np.ndarray:
        """Current positions mapped back by the rigid motion, C + R^T (x - c) (m): the body frame for strain."""
        return self.reference_centre + (np.asarray(current, dtype=float) - self.centre) @ self.rotation

    def vectors_to_body_frame(self, vectors) -> np.ndarray:
        """Vectors (N, d) (any unit) expressed in the body frame, R^T v."""
        return np.asarray(vectors, dtype=float) @ self.rotation

    def tensors_to_body_frame(self, tensors) -> np.ndarray:
        """Tensors (N, d, d) (any unit) expressed in the body frame, R^T T R."""
        r = self.rotation
        return np.einsum("ji,njk,kl->nil", r, np.asarray(tensors, dtype=float), r)


def rigid_fit(masses, reference, current) -> RigidFit:
    """Mass-weighted best rigid motion (translation m, rotation) from reference to current positions (m)."""
    m, x_ref = _check(masses, reference)
    _, x_cur = _check(masses, current)
    if x_ref.shape != x_cur.shape:
        raise ValueError("reference and current positions differ in shape")
    c_ref = centre_of_gravity(m, x_ref)
    c_cur = centre_of_gravity(m, x_cur)
    a = x_ref - c_ref
    b = x_cur - c_cur
    if x_ref.shape[1] == 2:
        cross = float(np.sum(m * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])))
        dot = float(np.sum(m * np.einsum("ij,ij->i", a, b)))
        angle = np.arctan2(cross, dot)
        c, s = np.cos(angle), np.sin(angle)
        return RigidFit(c_ref, c_cur, np.array([[c, -s], [s, c]]))
    covariance = np.einsum("i,ij,ik->jk", m, a, b)
    u, _, vt = np.linalg.svd(covariance)
    # the sign correction keeps R a rotation (det +1) when the best orthogonal fit is a reflection
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    rotation = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return RigidFit(c_ref, c_cur, rotation)


def rigid_velocity(masses, positions, velocities) -> tuple[np.ndarray, np.ndarray | float]:
    """Rigid part of a velocity field: v_g (m/s) and w = I^-1 sum m (r - r_g) x (v - v_g) (rad/s; 2D scalar)."""
    m, r = _check(masses, positions)
    v = np.asarray(velocities, dtype=float)
    centre = centre_of_gravity(m, r)
    v_g = (m @ v) / np.sum(m)
    arm, rel = r - centre, v - v_g
    inertia = inertia_tensor(m, r, centre)
    if r.shape[1] == 2:
        return v_g, float(np.sum(m * (arm[:, 0] * rel[:, 1] - arm[:, 1] * rel[:, 0]))) / inertia
    momentum = np.einsum("i,ij->j", m, np.cross(arm, rel))
    return v_g, np.linalg.solve(inertia, momentum)
