"""Liquid volume held through the clipped CIP step of phi (``numerics.phi_volume_correction``).

M3 advects phi_liquid in non-conservative form and clips it to [0, 1]; in a closed domain the
exact flow keeps the liquid volume sum(phi) dV, but each clip and the smearing of thin
structures change it (the 2D dam break at a / 40: 0.59 % by T = 6). After each CIP step of
phi this puts the step's change back on the interface cells, in proportion to phi (1 - phi),
the weight of a global mass correction (as level-set codes use it): pure cells keep their
value, phi stays in [0, 1], and the correction per cell is second order in the change.
Through open faces (inflow, outflow) the volume moves for real: the step's target is the volume
before it plus what :func:`boundary_inflow` brings in through the domain's faces (first-order
upwind flux of phi at each boundary face; zero through walls, and net zero across a periodic
pair), so only the scheme's own change is put back.
"""
from __future__ import annotations

import numpy as np

from ..grid.staggered import FACES


def interface_shift(values: np.ndarray, change: float) -> np.ndarray:
    """The shift delta * phi (1 - phi) (1) of the liquid fractions ``values`` that changes their sum by ``change``.

    |delta| is at most 1, which keeps phi in [0, 1]; a change too large for that is given only in part.
    """
    weight = values * (1.0 - values)
    total = float(np.sum(weight))
    if total <= 0.0 or change == 0.0:
        return np.zeros_like(values)
    return max(-1.0, min(1.0, change / total)) * weight


def boundary_inflow(grid, phi: np.ndarray, faces, dt: float) -> float:
    """Liquid (in cells: sum of phi) the flow brings into the domain over dt (s) through its faces.

    At each boundary face the upwind liquid fraction (the halo cell's where the flow enters, the
    interior cell's where it leaves) times the inward normal velocity (m/s) times dt / h_c (h_c the cell size along the face's normal). ``phi``
    with its halos filled; ``faces`` the face velocities (m/s, with halos).
    """
    cells = grid.interior()
    total = 0.0
    for c in range(grid.dimension):
        face_slice = grid.interior(FACES[c])
        for low in (True, False):
            face = face_slice[c].start if low else face_slice[c].stop - 1
            at = list(face_slice)
            at[c] = face
            inward = faces[c][tuple(at)] if low else -faces[c][tuple(at)]
            inner, outer = list(cells), list(cells)
            inner[c], outer[c] = (face, face - 1) if low else (face - 1, face)
            upwind = np.where(inward > 0.0, phi[tuple(outer)], phi[tuple(inner)])
            if grid.isotropic:
                total += float(np.sum(upwind * inward))
            else:  # a face of axis c moves dt / h_c of its cell's volume per unit speed
                total += float(np.sum(upwind * inward)) / grid.spacing[c] * grid.min_spacing
    return total * dt / grid.min_spacing


def restore_liquid_volume(phi: np.ndarray, interior: tuple, target: float) -> float:
    """Shift phi (1) on the interface cells of ``interior`` so that sum(phi) there equals target (1 * cells).

    Returns the change of sum(phi) applied (cells); :func:`interface_shift` gives the shift.
    """
    inner = phi[interior]
    shift = interface_shift(inner, target - float(np.sum(inner)))
    inner += shift
    return float(np.sum(shift))
