"""Relaxation zones: regular waves generated at one end of a tank and absorbed at the other.

Inside a zone the computed fields are blended, once per step, towards a target (Mayer, Garapon &
Sorensen 1998; the weight of Jacobsen, Fuhrman & Fredsoe 2012, Int. J. Numer. Meth. Fluids 70,
eq. 6, as waves2Foam uses it):

    f <- (1 - w) f + w f_target,    w(chi) = (exp(chi^3.5) - 1) / (exp(1) - 1),

with chi = 0 at the zone's inner edge (the computed field is left alone) and chi = 1 at the tank's
end (the field is the target's). The blend is applied to the liquid fraction phi and to every
face velocity. The generation zone's target is the wave theory's (:mod:`.theory`), ramped up
smoothly from still water over ``ramp_time``; the absorption zone's is still water at rest on
the current. Both carry the uniform current U along +x.

Targets on the grid: the still-water level is ``z0`` (m) on the vertical axis (y in 2D, z in 3D)
and the waves run along +x, uniform across y in 3D. A cell's target phi is the fraction of its
height below the surface z0 + eta(x_c, t); a face's target velocity is the theory's at the face,
evaluated at min(z, eta) (its analytic continuation above the surface is not used), weighted
by the fraction of the face below the surface; the rest of the face is gas moving with the
current. The change of the liquid volume a blend makes is returned, so the run can account
for what the zones put in and take out (``Model.liquid_relaxed``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fluid.cip import central_gradient
from ..grid.staggered import CENTRE, FACES, StaggeredGrid

#: exponent of the relaxation weight (Jacobsen et al. 2012 eq. 6)
WEIGHT_EXPONENT = 3.5


def relaxation_weight(chi: np.ndarray) -> np.ndarray:
    """Target weight w (1) of a relaxation zone at relative position chi (0: inner edge, 1: tank end)."""
    chi = np.clip(chi, 0.0, 1.0)
    return (np.exp(chi ** WEIGHT_EXPONENT) - 1.0) / (np.e - 1.0)


def wet_fraction(surface, heights, dz: float) -> np.ndarray:
    """Fraction (1) of a cell-tall interval (dz, m) centred at each height (m) below the surface height (m)."""
    return np.clip((surface - (heights - 0.5 * dz)) / dz, 0.0, 1.0)


def ramp(t: float, ramp_time: float) -> float:
    """Smooth start of the generated wave: (1 - cos(pi t / ramp_time)) / 2 up to ramp_time, then 1."""
    if ramp_time <= 0.0 or t >= ramp_time:
        return 1.0
    return 0.5 * (1.0 - np.cos(np.pi * max(t, 0.0) / ramp_time))


@dataclass(frozen=True)
class Zone:
    """One relaxation zone over ``lower <= x <= upper`` (m); ``outer`` is the end at the tank's wall."""

    kind: str  # "generation" (target: the wave) or "absorption" (target: still water on the current)
    lower: float
    upper: float
    outer: str  # "low" or "high": where chi = 1

    def chi(self, x: np.ndarray) -> np.ndarray:
        """Relative position (1) of x in the zone: 0 at the inner edge, 1 at the outer end."""
        s = (np.asarray(x, dtype=float) - self.lower) / (self.upper - self.lower)
        return 1.0 - s if self.outer == "low" else s


class WaveZones:
    """The relaxation zones of a wave tank, and the blend they apply after each step.

    ``wave``: a :mod:`.theory` wave (``elevation(x, t)``, ``velocity(x, z, t)``, ``current``);
    ``z0`` the still-water level (m); ``normal_ranges[c]``: the storage range ``(lo, hi)`` along
    axis c of the faces of component c the momentum equation updates (boundary faces held by the
    boundary conditions are left out).
    """

    def __init__(self, grid: StaggeredGrid, wave, z0: float, zones: list[Zone], ramp_time: float,
                 normal_ranges: list[tuple[int, int]]):
        self.grid, self.wave, self.z0 = grid, wave, float(z0)
        self.zones = list(zones)
        self.ramp_time = float(ramp_time)
        self.current = float(getattr(wave, "current", 0.0))
        self.vertical = grid.dimension - 1
        self._columns = []  # per zone: per location, (storage slice along x, x (m), weight)
        for zone in self.zones:
            per_location = {}
            for location in (CENTRE,) + FACES[:grid.dimension]:
                x = grid.coordinates(location)[0]
                lo, hi = (b[0] for b in grid.bounds(location))
                if location == FACES[0]:
                    lo, hi = normal_ranges[0]
                idx = np.arange(lo, hi)
                inside = idx[(x[lo:hi] >= zone.lower - 1e-12) & (x[lo:hi] <= zone.upper + 1e-12)]
                if inside.size == 0:
                    per_location[location] = None
                    continue
                sl = slice(int(inside[0]), int(inside[-1]) + 1)
                per_location[location] = (sl, x[sl], relaxation_weight(zone.chi(x[sl])))
            self._columns.append(per_location)
        self._vertical_ranges = {}
        for location in (CENTRE,) + FACES[:grid.dimension]:
            lo, hi = (b[self.vertical] for b in grid.bounds(location))
            if location == FACES[self.vertical]:
                lo, hi = normal_ranges[self.vertical]
            self._vertical_ranges[location] = slice(lo, hi)

    # --- targets ---------------------------------------------------------------------------------
    def surface(self, zone: Zone, x: np.ndarray, t: float) -> np.ndarray:
        """Target elevation eta (m) above the still-water level at x (m) and time t (s)."""
        if zone.kind == "absorption":
            return np.zeros_like(x)
        return ramp(t, self.ramp_time) * self.wave.elevation(x, t)

    def _heights(self, location: str) -> np.ndarray:
        """Heights (m) of the storage points along the vertical axis at ``location``."""
        return self.grid.coordinates(location)[self.vertical][self._vertical_ranges[location]]

    def _wet_fraction(self, eta: np.ndarray, centre_heights: np.ndarray) -> np.ndarray:
        """:func:`wet_fraction` below the surface z0 + eta of each column: shape (len(eta), len(heights))."""
        return wet_fraction(self.z0 + eta[:, None], centre_heights[None, :], self.grid.spacing[self.grid.dimension - 1])

    def target_phi(self, zone: Zone, x: np.ndarray, t: float) -> np.ndarray:
        """Target liquid fraction (1) of the cells at x (m) over the interior heights: shape (len(x), nz)."""
        return self._wet_fraction(self.surface(zone, x, t), self._heights(CENTRE))

    def target_velocity(self, zone: Zone, component: int, x: np.ndarray, t: float) -> np.ndarray:
        """Target velocity component (m/s) on the faces at x (m) over their heights: shape (len(x), nz)."""
        heights = self._heights(FACES[component])
        gas = self.current if component == 0 else 0.0
        if zone.kind == "absorption" or component not in (0, self.vertical):
            return np.full((len(x), len(heights)), gas)
        eta = self.surface(zone, x, t)
        wet = self._wet_fraction(eta, heights)
        z = np.minimum(heights[None, :] - self.z0, eta[:, None])
        u, w = self.wave.velocity(x[:, None], z, t)
        r = ramp(t, self.ramp_time)
        liquid = (self.current + r * (u - self.current)) if component == 0 else r * w
        return wet * liquid + (1.0 - wet) * gas

    # --- the blend -------------------------------------------------------------------------------
    def apply(self, velocity: list[np.ndarray], phi: np.ndarray, t: float) -> float:
        """Blend phi and the face velocities in every zone towards their targets at time t (s).

        Returns the change of the liquid volume (m^3; m^2 per unit depth in 2D) the blend made.
        Halos and phi's carried gradient are left to the caller.
        """
        added = 0.0
        for zone, columns in zip(self.zones, self._columns):
            entry = columns[CENTRE]
            if entry is not None:
                view = self._view(phi, entry[0], CENTRE)
                before = view.sum()
                self._blend(view, entry[2], self.target_phi(zone, entry[1], t))
                added += float(view.sum() - before) * self.grid.cell_volume
            for c in range(self.grid.dimension):
                entry = columns[FACES[c]]
                if entry is not None:
                    self._blend(self._view(velocity[c], entry[0], FACES[c]), entry[2],
                                self.target_velocity(zone, c, entry[1], t))
        return added

    def _blend(self, view: np.ndarray, weight: np.ndarray, target: np.ndarray) -> None:
        """view <- view + w (target - view) in place: ``weight`` per x column, ``target`` a (x, vertical) block."""
        goal = self._spread(target)
        view += self._spread(np.broadcast_to(weight[:, None], target.shape)) * (goal - view)

    def _view(self, array: np.ndarray, x_slice: slice, location: str) -> np.ndarray:
        """The zone's block of a storage array: (x, vertical) in 2D, (x, y, z) in 3D."""
        g = self.grid
        vertical = self._vertical_ranges[location]
        if g.dimension == 2:
            return array[x_slice, vertical, :]
        lo, hi = g.bounds(location)
        across = slice(lo[1], hi[1])
        if location == FACES[1]:
            across = slice(lo[1] + 1, hi[1] - 1)  # the side walls' faces stay with the boundary conditions
        return array[x_slice, across, vertical]

    def _spread(self, block: np.ndarray) -> np.ndarray:
        """A (x, vertical) block shaped to broadcast over the zone's view: (x, v, 1) in 2D, (x, 1, v) in 3D."""
        return block[:, :, None] if self.grid.dimension == 2 else block[:, None, :]

    def zone_cells(self, zone_index: int) -> slice | None:
        """Storage slice along x of the cell centres in a zone (None if it holds none)."""
        entry = self._columns[zone_index][CENTRE]
        return None if entry is None else entry[0]

    def reset_phi_gradient(self, phi: np.ndarray, gradient: np.ndarray) -> None:
        """phi's carried CIP gradient (1/m) set to central differences of phi in the zones' cells.

        The blend changes phi there by more than advection does; a carried gradient of the old field
        would steer the next CIP step with a profile that no longer exists.
        """
        g = self.grid
        for index in range(len(self.zones)):
            sl = self.zone_cells(index)
            if sl is None:
                continue
            lo, hi = g.bounds()
            lo, hi = (sl.start,) + tuple(lo[1:]), (sl.stop,) + tuple(hi[1:])
            central_gradient(phi, g.spacing, lo, hi, g.sz, out=gradient)
