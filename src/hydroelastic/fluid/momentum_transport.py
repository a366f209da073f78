"""Mass-momentum consistent transport of the face velocities where the density jumps (M3 near the interface).

CIP (M3) carries each velocity component as a non-conservative scalar: across a liquid-gas
interface nothing ties the momentum a face gains to the mass that arrives with it, and at
water/air's density ratio of about 830 a heavy parcel's velocity handed to a light face becomes
a spurious gas jet (the stalls of violent flows: docs/notes/momentum-transport.md). The remedy
at large density ratios (Rudman 1998, Int. J. Numer. Meth. Fluids 28; Raessi & Pitsch 2012,
Comput. Fluids 63; Fuster & Popinet 2018, J. Comput. Phys. 374) is to carry the momentum with
the same fluxes as the mass. On the staggered grid that is done on each face's control volume:

    d rho_f / dt + div(rho_f a) = 0,        d (rho_f u) / dt + div(rho_f u a) = 0

with ``rho_f`` the face density (the arithmetic mean of the two cells', as the pressure equation
M5 takes it), ``a`` the start-of-step velocity at the control volume's faces (the mean of the two
nearest face velocities of each component) and, at each control-volume face, the mass flux
F = rho_f(upwind) a and the momentum flux F u(upwind): first-order upwind, one sweep per axis in
the order of the CIP sweeps. The new velocity is u = (rho_f u)* / rho_f*. Because both
equations use one flux F, a uniform velocity stays uniform whatever the density does, and a
face can only gain the momentum of the mass it gains. Upwinding keeps rho_f* positive while the
outflow Courant numbers of a control volume sum to at most 1 (CFL <= 1/2 per sweep; the step's CFL
next to the liquid is 0.25 by default); a face where it is not keeps CIP's velocity.

The first-order scheme diffuses, so it replaces CIP only on the faces whose CIP stencil (two
faces either way along each axis) sees a density ratio above :data:`DENSITY_RATIO`; in the bulk
of each phase CIP's low dissipation stays. There the CIP gradients are reset to central
differences of the new velocity, the profile CIP continues from.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..backend import FLOAT, loop_driver, prange
from ..grid.staggered import FACES
from ..operators.staggered_ops import centres_to_faces_average

#: The consistent transport is used where the largest face density within the CIP stencil is
#: more than this many times the smallest. A light face next to a heavy one amplifies a
#: velocity error of the heavy side by up to their density ratio; below 2 that amplification
#: is of the order of the error itself and CIP's third-order transport is kept.
DENSITY_RATIO = 2.0

#: Reach (faces, along each axis) of the CIP stencil: one upwind cell for the cubic, two for the
#: transverse shift (fluid/cip.py).
STENCIL = 2


@loop_driver
def _sweep(rho, mom, rho_out, mom_out, u, v, w, c, d, i0, i1, j0, j1, k0, k1, lam):
    """One upwind sweep along axis d of the face-c density rho and momentum mom; lam = dt / h_d (s/m)."""
    ci, cj, ck = int(c == 0), int(c == 1), int(c == 2)
    di, dj, dk = int(d == 0), int(d == 1), int(d == 2)
    vel = u if d == 0 else (v if d == 1 else w)
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                if c == d:
                    a_lo = 0.5 * (vel[i - di, j - dj, k - dk] + vel[i, j, k])
                    a_hi = 0.5 * (vel[i, j, k] + vel[i + di, j + dj, k + dk])
                else:
                    a_lo = 0.5 * (vel[i - ci, j - cj, k - ck] + vel[i, j, k])
                    a_hi = 0.5 * (vel[i - ci + di, j - cj + dj, k - ck + dk] + vel[i + di, j + dj, k + dk])
                if a_lo > 0.0:
                    r_lo, m_lo = rho[i - di, j - dj, k - dk], mom[i - di, j - dj, k - dk]
                else:
                    r_lo, m_lo = rho[i, j, k], mom[i, j, k]
                if a_hi > 0.0:
                    r_hi, m_hi = rho[i, j, k], mom[i, j, k]
                else:
                    r_hi, m_hi = rho[i + di, j + dj, k + dk], mom[i + di, j + dj, k + dk]
                rho_out[i, j, k] = rho[i, j, k] - lam * (a_hi * r_hi - a_lo * r_lo)
                mom_out[i, j, k] = mom[i, j, k] - lam * (a_hi * m_hi - a_lo * m_lo)


def face_density(grid, density: np.ndarray, c: int) -> np.ndarray:
    """The density (kg/m^3) on the faces normal to axis ``c``: the mean of the two cells', storage array."""
    out = grid.zeros(FACES[c])
    shape = out.shape
    lo = [0, 0, 0]
    hi = list(shape)
    lo[c], hi[c] = 1, shape[c] - 1
    return centres_to_faces_average(density, c, tuple(lo), tuple(hi), out)


def transport(grid, rho_face: np.ndarray, velocity: list[np.ndarray], c: int, dt: float,
              reverse: bool) -> tuple[np.ndarray, np.ndarray]:
    """(rho_f*, u*) of component ``c`` after dt (s) of the consistent upwind transport in ``velocity`` (m/s).

    ``rho_face`` (kg/m^3) and ``velocity`` (the three start-of-step face arrays, halos filled)
    are read only. Each sweep updates all but the outermost storage layer of every swept axis,
    so the interior is exact and the halos are left to the caller.
    """
    dims = grid.dimension
    vel_c = velocity[c]
    rho = np.array(rho_face, dtype=FLOAT, order="C")
    mom = rho * vel_c
    # the sweeps leave the outermost layer of their buffers as it was: the start values, read
    # only by the halo's own results
    rho_out, mom_out = rho.copy(), mom.copy()
    shape = vel_c.shape
    box = []
    for d in range(3):
        box += [1, shape[d] - 1] if d < dims else [0, shape[d]]
    axes = tuple(range(dims))
    if reverse:
        axes = axes[::-1]
    for d in axes:
        lam = float(dt) / float(grid.spacing[d])
        _sweep(rho, mom, rho_out, mom_out, velocity[0], velocity[1], velocity[2], c, d, *box, lam)
        rho, rho_out = rho_out, rho
        mom, mom_out = mom_out, mom
    u = vel_c.copy()
    np.divide(mom, rho, out=u, where=rho > 0.0)
    return rho, u


def interface_faces(grid, rho_face: np.ndarray) -> np.ndarray:
    """Mask of the faces whose CIP stencil sees a density ratio above :data:`DENSITY_RATIO`."""
    size = tuple(2 * STENCIL + 1 if d < grid.dimension else 1 for d in range(3))
    high = ndimage.maximum_filter(rho_face, size=size, mode="nearest")
    low = ndimage.minimum_filter(rho_face, size=size, mode="nearest")
    return high > DENSITY_RATIO * low


#: Cells the transport's box reaches beyond the faces it serves: one for the sweeps' own box
#: (they leave the outermost layer alone) and one per axis for the upwind neighbour, plus one spare.
MARGIN = 3


def _region(mask: np.ndarray, dims: int) -> tuple[slice, ...]:
    """The storage box around the True entries of ``mask``, MARGIN wider on each swept axis (clipped)."""
    region = []
    for d in range(3):
        if d >= dims:
            region.append(slice(None))
            continue
        hit = np.flatnonzero(mask.any(axis=tuple(a for a in range(3) if a != d)))
        region.append(slice(max(int(hit[0]) - MARGIN, 0), int(hit[-1]) + MARGIN + 1))
    return tuple(region)


def consistent_velocity(grid, density: np.ndarray, start: list[np.ndarray], velocity: list[np.ndarray],
                        gradients: list[np.ndarray], ranges, dt: float, reverse: bool) -> int:
    """Overwrite CIP's velocity on the interface faces with the mass-momentum consistent one; returns their count.

    ``density`` (kg/m^3): the cells' at the start of the step; ``start``: the face velocities
    (m/s) at the start of the step, halos filled, that CIP advected ``velocity`` from;
    ``gradients``: the CIP gradients of ``velocity``, reset to central differences on those faces;
    ``ranges``: per component, the storage range [lo, hi) the momentum equation updates.
    Postcondition: off the interface faces ``velocity`` and ``gradients`` are CIP's, untouched.
    The transport runs only over the box that holds the interface faces (:func:`_region`): its
    result there is the whole grid's, bit for bit.
    """
    count = 0
    inv2 = [0.5 / h for h in grid.spacing]
    for c in range(grid.dimension):
        rho_f = face_density(grid, density, c)
        mask = np.zeros(rho_f.shape, dtype=bool)
        lo, hi = ranges[c]
        inside = tuple(slice(a, b) for a, b in zip(lo, hi))
        mask[inside] = interface_faces(grid, rho_f)[inside]
        if not mask.any():
            continue
        region = _region(mask, grid.dimension)
        sub_start = [np.ascontiguousarray(v[region]) for v in start]
        rho, u = transport(grid, rho_f[region], sub_start, c, dt, reverse)
        sub_mask = mask[region] & (rho > 0.0)
        count += int(np.count_nonzero(sub_mask))
        target = velocity[c][region]  # a view: the writes below land in velocity[c]
        target[sub_mask] = u[sub_mask]
        # Yabe's profile restarts from the new values: central differences, as cip.central_gradient
        i, j, k = (n + (r.start or 0) for n, r in zip(np.nonzero(sub_mask), region))
        f = velocity[c]
        sz = grid.sz
        grad = gradients[c]
        grad[0, i, j, k] = (f[i + 1, j, k] - f[i - 1, j, k]) * inv2[0]
        grad[1, i, j, k] = (f[i, j + 1, k] - f[i, j - 1, k]) * inv2[1]
        grad[2, i, j, k] = (f[i, j, k + sz] - f[i, j, k - sz]) * inv2[2]
    return count
