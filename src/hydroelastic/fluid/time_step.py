"""The fluid's stable time step (s): the advective CFL limit, the explicit viscous limit and the gravity-wave limit.

CIP needs the departure point in the upwind cell (CFL <= 1); the explicit viscous stress is
stable for dt <= dx^2 / (2 d nu), kept with a margin of 0.8; a gravity wave of one cell
crosses it in about sqrt(dx / g). The advective limit may hold at two numbers: ``cfl`` on the
faces next to a cell at least half liquid or solid, ``gas_cfl`` on the faces of pure gas.
"""
from __future__ import annotations

import numpy as np

from ..grid.staggered import FACES, StaggeredGrid


def max_face_speed(grid: StaggeredGrid, velocity) -> float:
    """Largest face-velocity component magnitude (m/s) in the interior."""
    return max(float(np.max(np.abs(velocity[c][grid.interior(FACES[c])]))) for c in range(grid.dimension))


def dense_face_speed(grid: StaggeredGrid, velocity, phi_gas: np.ndarray) -> float:
    """Largest face-velocity magnitude (m/s) on interior faces next to a cell at least half liquid or solid."""
    dense = phi_gas <= 0.5
    best = 0.0
    for c in range(grid.dimension):
        sl = grid.interior(FACES[c])
        low = list(sl)
        low[c] = slice(sl[c].start - 1, sl[c].stop - 1)  # face i lies between cells i - 1 and i
        mask = dense[tuple(low)] | dense[sl]
        if mask.any():
            best = max(best, float(np.max(np.abs(velocity[c][sl][mask]))))
    return best


def stable_dt(grid: StaggeredGrid, velocity, phi_gas: np.ndarray, viscosity: np.ndarray, density: np.ndarray,
              gravity, cfl: float, max_dt: float, gas_cfl: float | None = None) -> float:
    """Largest stable time step (s): advective CFL, explicit viscous limit, gravity-wave limit, max_dt.

    ``viscosity`` (Pa s) with the eddy viscosity in it, ``density`` (kg/m^3), ``gravity`` (m/s^2).
    """
    dt = max_dt
    umax = max_face_speed(grid, velocity)
    if gas_cfl is None or gas_cfl == cfl:
        if umax > 0:
            dt = min(dt, cfl * grid.dx / umax)
    else:
        udense = dense_face_speed(grid, velocity, phi_gas)
        if umax > 0:
            dt = min(dt, gas_cfl * grid.dx / umax)
        if udense > 0:
            dt = min(dt, cfl * grid.dx / udense)
    sl = grid.interior()
    nu = float(np.max(viscosity[sl] / density[sl]))
    if nu > 0:
        # explicit diffusion is stable for dt <= dx^2 / (2 d nu); keep a margin
        dt = min(dt, 0.8 * grid.dx * grid.dx / (2 * grid.dimension * nu))
    gmag = float(np.linalg.norm(gravity))
    if gmag > 0:
        dt = min(dt, cfl * np.sqrt(grid.dx / gmag))
    return dt
