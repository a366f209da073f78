"""Strain output: small strain in the body frame from the deformation gradient (docs/method.md section 4).

The deformation gradient against the initial configuration X (reference positions,
reference volumes V0, neighbours found once in X) is the kernel-corrected SPH gradient

    F_a = [sum_b V0_b (x_b - x_a) (x) grad_X W(X_a - X_b)] B0_a,
    B0_a = [sum_b V0_b (X_b - X_a) (x) grad_X W(X_a - X_b)]^-1,

exact for any affine motion x = A X + c, also at free surfaces. The polar decomposition
F = R U (by the SVD F = P Sigma Q^T: R = P Q^T, U = Q Sigma Q^T) removes the rigid
rotation R; the small strain in the body frame is the Biot strain U - I, expressed in
the reference axes. A rigid motion gives U = I to round-off, a uniform stretch U its
exact strain.

Gauges read the strain component n . (U - I) . n along a direction n given in the
reference frame, at the particle nearest to each gauge point in the reference
configuration (the paper's gauges sit on the ring's inner face: the nearest particle
is the one half a spacing inside it).
"""
from __future__ import annotations

import math

import numpy as np

from ..backend import FLOAT, loop_driver, loop_index, particle_kernel, prange
from .kernels import NO_MASK, SUPPORT, _dwdr, _w, corrected_gradient, dimension_token
from .neighbours import neighbour_list
from .particles import ParticleSet


def reference_neighbours(particles: ParticleSet, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Neighbours (CSR) within the kernel support 2h (m) in the reference configuration."""
    return neighbour_list(particles.reference_positions, SUPPORT * h)


def deformation_gradient(particles: ParticleSet, h: float, neighbours=None, mask=None) -> np.ndarray:
    """Kernel-corrected deformation gradient F = dx/dX (N, d, d), dimensionless, smoothing length h (m).

    ``mask`` (aligned with the reference neighbours' indices) drops the pairs where it is 0: the
    broken bonds of a fractured body, so that F sees only the material still attached.
    """
    neighbours = reference_neighbours(particles, h) if neighbours is None else neighbours
    # F is the corrected gradient of the current positions with respect to the reference ones
    F, _ = corrected_gradient(particles.reference_positions, particles.positions, particles.reference_volumes,
                              neighbours, h, corrected=True, mask=mask)
    return F


@particle_kernel
def _bond_terms_particle(a, X, vol0, offsets, nbrs, h, coefficient, gradient, vector, penalty, dims):
    # per bond s of a, from the reference configuration only, each written as the pair loops that
    # use it would compute it (so the cached terms give their results bit for bit):
    # gradient[s] = V0_b grad_a W(X_ab) as in the corrected gradient; vector[s] = X_b - X_a;
    # penalty[s] = -alpha_hg E V0_a V0_b W(|X_ab|) / |X_ab|^2 / 2 of the hourglass force (0: skip the pair)
    d = len(dims)
    r_max2 = (SUPPORT * h) ** 2
    for s in range(offsets[a], offsets[a + 1]):
        b = nbrs[s]
        for k in range(3):
            gradient[s, k] = 0.0
            vector[s, k] = 0.0
        penalty[s] = 0.0
        for k in range(d):
            vector[s, k] = X[b, k] - X[a, k]
        dx0, dx1, dx2 = vector[s, 0], vector[s, 1], vector[s, 2]
        r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2
        if r2 == 0.0:
            continue
        penalty[s] = -0.5 * coefficient * vol0[a] * vol0[b] * _w(math.sqrt(r2), h, d) / r2
        if r2 >= r_max2:
            continue
        r = math.sqrt(r2)
        f = -vol0[b] * _dwdr(r, h, d) / r
        gradient[s, 0], gradient[s, 1], gradient[s, 2] = f * dx0, f * dx1, f * dx2


@loop_driver
def _bond_terms(X, vol0, offsets, nbrs, h, coefficient, gradient, vector, penalty, dims):
    for a in prange(X.shape[0]):
        _bond_terms_particle(loop_index(a), X, vol0, offsets, nbrs, h, coefficient, gradient, vector, penalty, dims)


@particle_kernel
def _deformation_particle(a, x, offsets, nbrs, mask, gradient, B0, F, dims):
    # F_a = [sum_b (x_b - x_a) (x) V0_b grad W(X_ab)] B0_a over the unmasked bonds (the module docstring)
    d = len(dims)
    masked = mask.shape[0] > 0
    l00 = l01 = l02 = l10 = l11 = l12 = l20 = l21 = l22 = 0.0
    for s in range(offsets[a], offsets[a + 1]):
        if masked and mask[s] == 0:
            continue
        b = nbrs[s]
        g0, g1, g2 = gradient[s, 0], gradient[s, 1], gradient[s, 2]
        dv0 = x[b, 0] - x[a, 0]
        dv1 = x[b, 1] - x[a, 1]
        l00 += dv0 * g0
        l01 += dv0 * g1
        l10 += dv1 * g0
        l11 += dv1 * g1
        if d == 3:
            dv2 = x[b, 2] - x[a, 2]
            l02 += dv0 * g2
            l12 += dv1 * g2
            l20 += dv2 * g0
            l21 += dv2 * g1
            l22 += dv2 * g2
    lt = ((l00, l01, l02), (l10, l11, l12), (l20, l21, l22))
    for i in range(d):
        for j in range(d):
            acc = 0.0
            for k in range(d):
                acc += lt[i][k] * B0[a, k, j]
            F[a, i, j] = acc


@loop_driver
def _deformation_gradients(x, offsets, nbrs, mask, gradient, B0, F, dims):
    for a in prange(x.shape[0]):
        _deformation_particle(loop_index(a), x, offsets, nbrs, mask, gradient, B0, F, dims)


class BondGeometry:
    """The reference-configuration terms of a body's bonds, computed once: the deformation gradient
    (and the hourglass penalty) then cost one pass over the bonds without kernel evaluations.

    ``bonds`` (offsets, indices) in the reference configuration, ``h`` m, ``coefficient`` the
    hourglass alpha_hg E in Pa. Per bond: ``gradient`` V0_b grad W(X_ab) (1/m, padded to 3
    columns), ``vector`` X_b - X_a (m), ``penalty`` (see ``_bond_terms_particle``); and per
    particle the correction B0 of the unmasked bonds, rebuilt when the mask changes.
    :meth:`deformation_gradient` equals :func:`deformation_gradient` bit for bit.
    """

    def __init__(self, particles: ParticleSet, h: float, bonds, coefficient: float = 0.0):
        """Evaluate the bond terms of ``particles`` in their reference configuration."""
        self.particles, self.h, self.bonds, self.coefficient = particles, float(h), bonds, float(coefficient)
        nb = len(bonds[1])
        self.dims = dimension_token(particles.dimension)
        self.gradient = np.zeros((nb, 3), dtype=FLOAT)
        self.vector = np.zeros((nb, 3), dtype=FLOAT)
        self.penalty = np.zeros(nb, dtype=FLOAT)
        _bond_terms(np.ascontiguousarray(particles.reference_positions, dtype=FLOAT),
                    np.ascontiguousarray(particles.reference_volumes, dtype=FLOAT), bonds[0], bonds[1], self.h,
                    float(coefficient), self.gradient, self.vector, self.penalty, self.dims)
        self._correction, self._mask_key = None, None

    def correction(self, mask=NO_MASK, key=None) -> np.ndarray:
        """B0 (N, d, d) of the bonds that ``mask`` keeps (1/1); ``key`` names the mask for reuse (None: recompute)."""
        if self._correction is None or key is None or key != self._mask_key:
            X = self.particles.reference_positions
            _, self._correction = corrected_gradient(X, X, self.particles.reference_volumes, self.bonds, self.h,
                                                     corrected=True, mask=mask)
            self._mask_key = key
        return self._correction

    def deformation_gradient(self, mask=NO_MASK, key=None) -> np.ndarray:
        """F = dx/dX (N, d, d), dimensionless, at the particles' current positions over the bonds ``mask`` keeps."""
        p = self.particles
        F = np.empty((p.n, p.dimension, p.dimension), dtype=FLOAT)
        _deformation_gradients(np.ascontiguousarray(p.positions, dtype=FLOAT), self.bonds[0], self.bonds[1],
                               np.ascontiguousarray(mask, dtype=np.uint8), self.gradient, self.correction(mask, key),
                               F, self.dims)
        return F


def polar_decomposition(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F = R U for (N, d, d) tensors: rotation R and right stretch U (symmetric positive definite)."""
    P, sigma, Qt = np.linalg.svd(F)
    R = P @ Qt
    # a reflection (det < 0) is not a deformation: flip the weakest direction so R is a rotation
    flip = np.linalg.det(R) < 0.0
    if np.any(flip):
        P[flip, :, -1] *= -1.0
        sigma[flip, -1] *= -1.0
        R = P @ Qt
    U = np.einsum("nki,nk,nkj->nij", Qt, sigma, Qt)
    return R, U


def small_strain(particles: ParticleSet, h: float, neighbours=None, mask=None) -> np.ndarray:
    """Body-frame small strain U - I (N, d, d), dimensionless: rigid motion removed by polar decomposition."""
    F = deformation_gradient(particles, h, neighbours, mask)
    _, U = polar_decomposition(F)
    return U - np.eye(particles.dimension)


def principal_strains(strain: np.ndarray) -> np.ndarray:
    """Principal values (N, d) of symmetric strain tensors (N, d, d), ascending."""
    return np.linalg.eigvalsh(0.5 * (strain + np.swapaxes(strain, 1, 2)))


def directional_strain(strain: np.ndarray, directions) -> np.ndarray:
    """Normal strain n . eps . n (N,) along unit directions n (N, d) or (d,) in the reference frame."""
    n = np.asarray(directions, dtype=FLOAT)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.broadcast_to(n, strain.shape[:2])
    return np.einsum("ni,nij,nj->n", n, strain, n)


class StrainGauges:
    """Strain gauges at reference points (G, d) m along reference directions (G, d): the nearest particle."""

    def __init__(self, particles: ParticleSet, points, directions):
        """Attach each gauge to the particle nearest to its point in the reference configuration."""
        self.points = np.atleast_2d(np.asarray(points, dtype=FLOAT))
        self.directions = np.broadcast_to(np.asarray(directions, dtype=FLOAT), self.points.shape).copy()
        self.directions /= np.linalg.norm(self.directions, axis=1, keepdims=True)
        X = particles.reference_positions
        self.particle = np.array([int(np.argmin(np.sum((X - p) ** 2, axis=1))) for p in self.points])

    def read(self, strain: np.ndarray) -> np.ndarray:
        """Gauge readings (G,), dimensionless, from the body-frame strain tensors (N, d, d)."""
        return directional_strain(strain[self.particle], self.directions)


def ring_gauges(particles: ParticleSet, centre, radius: float, count: int, start_angle: float = -0.5 * math.pi):
    """``count`` hoop-strain gauges equally spaced on a circle of ``radius`` (m) about ``centre`` (2D)."""
    theta = start_angle + 2.0 * math.pi * np.arange(count) / count
    centre = np.asarray(centre, dtype=FLOAT)
    points = centre + radius * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    hoop = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    return StrainGauges(particles, points, hoop)
