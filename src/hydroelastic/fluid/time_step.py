"""The fluid's stable time step (s): the advective CFL limit, the explicit viscous limit and the gravity-wave limit.

CIP needs the departure point in the upwind cell (CFL <= 1); the explicit viscous stress is
stable for dt <= dx^2 / (2 d nu), kept with a margin of 0.8; a gravity wave of one cell
crosses it in about sqrt(dx / g). The advective limit may hold at two numbers: ``cfl`` on the
faces next to a cell at least half liquid or solid, ``gas_cfl`` on the faces of pure gas.
"""
from __future__ import annotations

import math

import numpy as np

from ..grid.staggered import FACES, StaggeredGrid


def _scale(grid: StaggeredGrid, c: int, courant: bool) -> float:
    """h_min / h_c for a Courant speed (exactly 1 on cubic cells), else 1."""
    return grid.min_spacing / grid.spacing[c] if courant else 1.0


def max_face_speed(grid: StaggeredGrid, velocity, courant: bool = False) -> float:
    """Largest face-velocity component magnitude (m/s) in the interior.

    ``courant``: each component times h_min / h_c, the speed whose CFL number on the smallest cell
    side is the component's own on its axis (the same number on cubic cells).
    """
    return max(float(np.max(np.abs(velocity[c][grid.interior(FACES[c])]))) * _scale(grid, c, courant)
               for c in range(grid.dimension))


def dense_face_speed(grid: StaggeredGrid, velocity, phi_gas: np.ndarray, courant: bool = False) -> float:
    """Largest face-velocity magnitude (m/s) on interior faces next to a cell at least half liquid or solid
    (``courant``: as :func:`max_face_speed`)."""
    dense = phi_gas <= 0.5
    best = 0.0
    for c in range(grid.dimension):
        sl = grid.interior(FACES[c])
        low = list(sl)
        low[c] = slice(sl[c].start - 1, sl[c].stop - 1)  # face i lies between cells i - 1 and i
        mask = dense[tuple(low)] | dense[sl]
        if mask.any():
            best = max(best, float(np.max(np.abs(velocity[c][sl][mask]))) * _scale(grid, c, courant))
    return best


#: what can set the step, as :func:`step_limits` names them: the case's time.max_dt, the advective CFL on the
#: faces next to liquid or a body (``cfl``) and on any face (``gas_cfl``: the fastest face is in pure gas),
#: the explicit viscous limit, the gravity-wave limit
LIMITS = ("max_dt", "liquid_cfl", "gas_cfl", "viscous", "gravity_wave")


def step_limits(grid: StaggeredGrid, velocity, phi_gas: np.ndarray, viscosity: np.ndarray, density: np.ndarray,
                gravity, cfl: float, max_dt: float, gas_cfl: float | None = None) -> dict[str, float]:
    """Each limit on the time step (s) by name (:data:`LIMITS`; inf where a limit does not bind at all).

    ``viscosity`` (Pa s) with the eddy viscosity in it, ``density`` (kg/m^3), ``gravity`` (m/s^2). The
    advective limit is ``cfl`` dx / u on the faces next to a cell at least half liquid or solid and
    ``gas_cfl`` (None: ``cfl``) dx / u on every face; with one number for both, the second binds only
    where the fastest face is in pure gas. On box cells each component's CFL number is taken on its
    own axis' spacing, the viscous limit is 0.8 / (2 nu sum_a 1 / h_a^2) and the gravity wave's
    length the smallest side across gravity (:func:`surface_wave_cell`).
    """
    limits = dict.fromkeys(LIMITS, np.inf)
    limits["max_dt"] = max_dt
    h = grid.min_spacing
    umax = max_face_speed(grid, velocity, courant=True)
    udense = dense_face_speed(grid, velocity, phi_gas, courant=True)
    if udense > 0:
        limits["liquid_cfl"] = cfl * h / udense
    if umax > 0 and umax > udense or (gas_cfl is not None and gas_cfl != cfl and umax > 0):
        limits["gas_cfl"] = (cfl if gas_cfl is None else gas_cfl) * h / umax
    sl = grid.interior()
    nu = float(np.max(viscosity[sl] / density[sl]))
    if nu > 0:
        # explicit diffusion is stable for dt <= dx^2 / (2 d nu); keep a margin
        if grid.isotropic:
            limits["viscous"] = 0.8 * h * h / (2 * grid.dimension * nu)
        else:
            limits["viscous"] = 0.8 / (2 * nu * sum(1.0 / (s * s) for s in grid.spacing[:grid.dimension]))
    gmag = float(np.linalg.norm(gravity))
    if gmag > 0:
        limits["gravity_wave"] = cfl * np.sqrt(surface_wave_cell(grid, gravity) / gmag)
    return limits


def surface_wave_cell(grid: StaggeredGrid, gravity) -> float:
    """The length (m) of the shortest gravity wave the grid carries, for the gravity-wave limit.

    A gravity wave runs along the free surface, across gravity: on cubic cells its shortest length is
    the cell size; on box cells it is the smallest side across gravity (h_a over the sine of axis a's
    angle to g, the axes along g left out), so a flume of 0.04 m x 0.01 m cells under vertical gravity
    gets 0.04 m, not the 0.01 m of its vertical side (its vertical motion is held by the CFL limits).
    """
    if grid.isotropic:
        return grid.min_spacing
    g = np.asarray(gravity, dtype=float)[:grid.dimension]
    g2 = float(g @ g)
    best = np.inf
    for a in range(grid.dimension):
        across = 1.0 - g[a] * g[a] / g2  # sin^2 of the angle between axis a and g
        if across > 1e-12:
            best = min(best, grid.spacing[a] / math.sqrt(across))
    return best if math.isfinite(best) else grid.min_spacing


def limiting(limits: dict[str, float]) -> str:
    """The name of the binding limit among those given (the first of :data:`LIMITS` among equals)."""
    return min((name for name in LIMITS if name in limits), key=lambda name: limits[name])


def stable_dt(grid: StaggeredGrid, velocity, phi_gas: np.ndarray, viscosity: np.ndarray, density: np.ndarray,
              gravity, cfl: float, max_dt: float, gas_cfl: float | None = None) -> float:
    """Largest stable time step (s): the least of :func:`step_limits`."""
    return min(step_limits(grid, velocity, phi_gas, viscosity, density, gravity, cfl, max_dt, gas_cfl).values())


class StepHistory:
    """The steps a run took (s), when, and what limited each (a name of :data:`LIMITS`, or ``"end"``)."""

    NAMES = LIMITS + ("end",)

    def __init__(self):
        self.dt: list[float] = []
        self.time: list[float] = []
        self.limit: list[int] = []

    def append(self, time: float, dt: float, limit: str) -> None:
        """A step of dt (s) from ``time`` (s), set by ``limit`` ("end": shortened to land on the end time)."""
        self.time.append(float(time))
        self.dt.append(float(dt))
        self.limit.append(self.NAMES.index(limit))

    def state(self) -> dict[str, np.ndarray]:
        """Arrays for a checkpoint."""
        return {"step_dt": np.asarray(self.dt, dtype=float), "step_time": np.asarray(self.time, dtype=float),
                "step_limit": np.asarray(self.limit, dtype=np.int64)}

    def restore(self, state: dict) -> None:
        """Back to the steps of :meth:`state` (a checkpoint written before these were kept: none)."""
        if "step_dt" in state:
            self.dt = [float(v) for v in np.atleast_1d(state["step_dt"])]
            self.time = [float(v) for v in np.atleast_1d(state["step_time"])]
            self.limit = [int(v) for v in np.atleast_1d(state["step_limit"])]

    def summary(self) -> dict:
        """Smallest (with when and why), median and largest step (s) and how often each limit set it.

        The steps shortened to land on the end time are left out of the three numbers (all of them when
        every step was).
        """
        if not self.dt:
            return {}
        dt, limit = np.asarray(self.dt), np.asarray(self.limit)
        own = limit != self.NAMES.index("end")
        if not own.any():
            own[:] = True
        k = int(np.flatnonzero(own)[np.argmin(dt[own])])
        counts = {name: int(np.count_nonzero(limit == i)) for i, name in enumerate(self.NAMES)}
        return {"smallest_s": float(dt[k]), "smallest_time_s": float(self.time[k]),
                "smallest_limited_by": self.NAMES[limit[k]], "median_s": float(np.median(dt[own])),
                "largest_s": float(np.max(dt[own])), "limited_by": {n: c for n, c in counts.items() if c}}


def describe_steps(summary: dict) -> str:
    """One line for :meth:`StepHistory.summary`: the smallest step (when, what set it), the median, the largest."""
    return (f"smallest {summary['smallest_s']:.3g} s at t = {summary['smallest_time_s']:.4g} s (set by "
            f"{summary['smallest_limited_by'].replace('_', ' ')}), median {summary['median_s']:.3g} s, largest "
            f"{summary['largest_s']:.3g} s")
