"""Probes: point samples of the fields and integral quantities, one column each of ``series.csv``."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grid.staggered import CENTRE, FACES, StaggeredGrid

POINT_QUANTITIES = ("pressure", "velocity_x", "velocity_y", "velocity_z", "speed", "phi_liquid", "density")
LINE_QUANTITIES = ("liquid_front", "liquid_height", "surface_elevation")
GLOBAL_QUANTITIES = ("liquid_volume", "kinetic_energy", "max_speed", "max_divergence")

UNITS = {"pressure": "Pa", "velocity_x": "m/s", "velocity_y": "m/s", "velocity_z": "m/s", "speed": "m/s",
         "phi_liquid": "1", "density": "kg/m^3", "liquid_front": "m", "liquid_height": "m", "surface_elevation": "m",
         "liquid_volume": "m^3 (2D: m^2 per unit depth)", "kinetic_energy": "J (2D: J/m)", "max_speed": "m/s",
         "max_divergence": "1/s"}


def sample(grid: StaggeredGrid, array: np.ndarray, location: str, point) -> float:
    """Trilinear (2D: bilinear) interpolation of a storage array at ``location`` to ``point`` (m)."""
    xs = grid.coordinates(location)
    idx, wts = [], []
    for a in range(3):
        if a >= grid.dimension:
            idx.append((grid.halo[a], grid.halo[a]))
            wts.append(0.0)
            continue
        x = xs[a]
        s = (point[a] - x[0]) / grid.spacing[a]
        i = int(np.clip(np.floor(s), 0, len(x) - 2))
        idx.append((i, i + 1))
        wts.append(float(np.clip(s - i, 0.0, 1.0)))
    value = 0.0
    for di in (0, 1):
        for dj in (0, 1):
            for dk in (0, 1):
                wgt = ((wts[0] if di else 1 - wts[0]) * (wts[1] if dj else 1 - wts[1])
                       * (wts[2] if dk else 1 - wts[2]))
                if wgt:
                    value += wgt * array[idx[0][di], idx[1][dj], idx[2][dk]]
    return float(value)


def _crossing(values: np.ndarray, coords: np.ndarray, start: float) -> float:
    """First coordinate beyond ``start`` where a liquid fraction profile falls below 0.5 (m)."""
    begin = int(np.searchsorted(coords, start))
    begin = max(begin - 1, 0)
    for n in range(begin, len(values) - 1):
        if values[n] >= 0.5 > values[n + 1]:
            f = (values[n] - 0.5) / (values[n] - values[n + 1])
            return float(coords[n] + f * (coords[n + 1] - coords[n]))
    if values[-1] >= 0.5:
        return float(coords[-1] + 0.5 * (coords[1] - coords[0]))
    return float(coords[begin] - 0.5 * (coords[1] - coords[0])) if values[begin] < 0.5 else float(coords[begin])


def surface_elevation(grid: StaggeredGrid, phi: np.ndarray, point) -> float:
    """A wave gauge: the liquid column's height (m) at the point's horizontal position above the point's height.

    The column height is sum(phi) dz up the vertical axis (the last one) from the floor, the liquid a
    resistance gauge wets; between columns of cell centres it is interpolated linearly (bilinearly
    in 3D). It equals the free surface's elevation above the point where the column holds no gas
    below the surface.
    """
    vertical = grid.dimension - 1
    columns = phi[grid.interior()].sum(axis=vertical) * grid.spacing[vertical]
    columns = columns if grid.dimension == 3 else columns[:, 0]  # (x, y) in 3D, (x,) in 2D
    weights = []
    for a in range(vertical):
        s = (point[a] - grid.origin[a]) / grid.spacing[a] - 0.5
        i = int(np.clip(np.floor(s), 0, max(grid.cells[a] - 2, 0)))
        f = float(np.clip(s - i, 0.0, 1.0)) if grid.cells[a] > 1 else 0.0
        weights.append(((i, 1.0 - f), (min(i + 1, grid.cells[a] - 1), f)))
    if vertical == 1:
        height = sum(w * columns[i] for i, w in weights[0])
    else:
        height = sum(wi * wj * columns[i, j] for i, wi in weights[0] for j, wj in weights[1])
    return float(height + grid.origin[vertical] - point[vertical])


@dataclass(frozen=True)
class Probe:
    """A named probe: a quantity sampled at a point, along a line from a point, or over the domain."""

    name: str
    quantity: str
    point: tuple[float, ...] | None = None

    def measure(self, model) -> float:
        """The probe's current value in the unit of :data:`UNITS` for its quantity."""
        g = model.grid
        q = self.quantity
        pt = None if self.point is None else tuple(self.point) + (g.origin[2] + 0.5 * g.spacing[2],) * (3 - len(self.point))
        if q in ("pressure", "phi_liquid", "density"):
            arr = {"pressure": model.pressure, "phi_liquid": model.phi_liquid, "density": model.density}[q]
            return sample(g, arr, CENTRE, pt)
        if q.startswith("velocity_"):
            c = "xyz".index(q[-1])
            return sample(g, model.velocity[c], FACES[c], pt) if c < g.dimension else 0.0
        if q == "speed":
            return float(np.sqrt(sum(sample(g, model.velocity[c], FACES[c], pt) ** 2 for c in range(g.dimension))))
        if q == "surface_elevation":
            return surface_elevation(g, model.phi_liquid, pt)
        if q in LINE_QUANTITIES:
            axis = 0 if q == "liquid_front" else g.dimension - 1  # height: up the last axis (y in 2D, z in 3D)
            i, j, k = g.cell_index(pt)
            sl = [i, j, k]
            sl[axis] = g.interior()[axis]
            values = model.phi_liquid[tuple(sl)]
            coords = g.coordinates(CENTRE)[axis][g.interior()[axis]]
            return _crossing(values, coords, pt[axis])
        if q == "liquid_volume":
            return model.liquid_volume()
        if q == "kinetic_energy":
            uc = model.centre_velocity()
            rho = model.density[g.interior()]
            return float(0.5 * np.sum(rho * np.sum(uc ** 2, axis=0)) * g.cell_volume)
        if q == "max_speed":
            return model.max_speed()
        if q == "max_divergence":
            rep = model.report.projection
            return 0.0 if rep is None else rep.max_divergence
        raise ValueError(f"unknown probe quantity {q!r}")
