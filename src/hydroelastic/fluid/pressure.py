"""The variable-density pressure equation (docs/method.md M5) and the projection of the velocity.

    div( grad p / rho ) = div u* / dt  [ + (p - p^n) / (rho c^2 dt^2) ]      (M5)
    u = u* - dt grad p / rho

Written as the SPD system ``A p = b`` with ``A p = -div(beta grad p) + kappa p``,
``beta = 1 / rho`` at the faces (arithmetic mean of the two cell densities) and
``kappa`` the compressible-gas term. Postcondition of :func:`project`: the
discrete divergence of the face velocity is zero to the solver tolerance.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grid.boundary import BoundaryConditions, Outflow
from ..grid.staggered import StaggeredGrid
from ..operators.staggered_ops import divergence_faces_to_centres


@dataclass
class ProjectionInfo:
    """What one pressure solve did: iterations, relative residual, seconds, and max |div u| after (1/s)."""

    iterations: int
    residual: float
    converged: bool
    seconds: float
    max_divergence: float


def reference_pressure(bcs: BoundaryConditions) -> float:
    """The pressure (Pa) held on the open faces; all open faces must share it."""
    values = {bc.pressure for row in bcs.faces for bc in row if isinstance(bc, Outflow)}
    if len(values) > 1:
        raise ValueError("all outflow faces must have the same pressure")
    return values.pop() if values else 0.0


def face_coefficients(grid: StaggeredGrid, rho: np.ndarray) -> list[np.ndarray]:
    """beta = 1 / rho (m^3/kg) on every interior-or-boundary face, arrays without halos (Poisson layout)."""
    g = grid.halo
    nx, ny, nz = grid.cells
    core = rho[g[0] - 1:g[0] + nx + 1, g[1] - 1:g[1] + ny + 1, max(g[2] - 1, 0):g[2] + nz + (1 if g[2] else 0)]
    c = core
    betas = []
    sx = slice(1, -1)
    szs = slice(1, -1) if grid.dimension == 3 else slice(None)
    betas.append(2.0 / (c[:-1, sx, szs] + c[1:, sx, szs]))
    betas.append(2.0 / (c[sx, :-1, szs] + c[sx, 1:, szs]))
    if grid.dimension == 3:
        betas.append(2.0 / (c[sx, sx, :-1] + c[sx, sx, 1:]))
    else:
        betas.append(np.zeros((nx, ny, 2)))
    return betas


def _ghosted(grid: StaggeredGrid, bc_kinds, p: np.ndarray, p_ref: float) -> np.ndarray:
    """Interior pressure padded by one ghost cell per coupled axis, ghosts set by the pressure BC."""
    pad = [(1, 1) if a < grid.dimension else (0, 0) for a in range(3)]
    q = np.pad(p, pad, mode="edge")  # neumann ghosts: zero gradient
    for a in range(grid.dimension):
        lo, hi = bc_kinds[a]
        sl = lambda idx: tuple(idx if d == a else slice(None) for d in range(3))
        if lo == "periodic":
            q[sl(0)] = q[sl(-2)]
            q[sl(-1)] = q[sl(1)]
            continue
        if lo == "dirichlet":
            q[sl(0)] = 2.0 * p_ref - q[sl(1)]
        if hi == "dirichlet":
            q[sl(-1)] = 2.0 * p_ref - q[sl(-2)]
    return q


def _subtract_gradient(grid: StaggeredGrid, bcs: BoundaryConditions, vel, betas, q, dt) -> None:
    """u -= dt beta grad q on the faces the momentum equation owns (q: interior pressure with ghosts).

    The gradient on the faces normal to axis a is the difference of the two cells over spacing[a].
    """
    g = grid.halo
    for a in range(grid.dimension):
        sl_hi = tuple(slice(1, None) if d == a else (slice(1, -1) if d < grid.dimension else slice(None))
                      for d in range(3))
        sl_lo = tuple(slice(None, -1) if d == a else (slice(1, -1) if d < grid.dimension else slice(None))
                      for d in range(3))
        grad = (q[sl_hi] - q[sl_lo]) / grid.spacing[a]  # all faces 0..n of axis a
        f_lo, f_hi = bcs.normal_face_range(grid, a)
        arr = vel[a]
        sel = [slice(g[d], g[d] + grid.cells[d]) for d in range(3)]
        sel[a] = slice(f_lo, f_hi)
        gsel = [slice(None)] * 3
        gsel[a] = slice(f_lo - g[a], f_hi - g[a])
        arr[tuple(sel)] -= dt * betas[a][tuple(gsel)] * grad[tuple(gsel)]
        if bcs.periodic(a):
            dst = [slice(g[d], g[d] + grid.cells[d]) for d in range(3)]
            src = list(dst)
            dst[a] = g[a] + grid.cells[a]
            src[a] = g[a]
            arr[tuple(dst)] = arr[tuple(src)]


def subtract_pressure_gradient(grid: StaggeredGrid, bcs: BoundaryConditions, vel, rho, p, dt) -> None:
    """u -= dt grad p / rho (m/s) with the pressure p (Pa) and its boundary conditions, in place.

    The first half of the incremental projection: what is left to project is the pressure
    increment (:func:`project` with ``increment=True``).
    """
    q = _ghosted(grid, bcs.pressure_bc(grid.dimension), p[grid.interior()], reference_pressure(bcs))
    _subtract_gradient(grid, bcs, vel, face_coefficients(grid, rho), q, dt)


#: the most solves :func:`project` makes to meet its ``divergence_target``
DIVERGENCE_ATTEMPTS = 3


def project(grid: StaggeredGrid, bcs: BoundaryConditions, vel, rho, p, dt, solver, kappa=None,
            rtol: float = 1e-8, maxiter: int = 200, gauge_weight=None, increment: bool = False,
            divergence_target: float | None = None) -> ProjectionInfo:
    """Solve M5 for the pressure (Pa, written into ``p``) and make the face velocity divergence-free.

    In a closed domain with an incompressible gas the pressure is fixed only up to a constant;
    it is then shifted so that its ``gauge_weight``-weighted mean over the cells is zero (the
    model passes the gas fraction: gauge pressure relative to the mean gas pressure).

    ``increment``: ``vel`` already holds u* - dt grad p^n / rho (:func:`subtract_pressure_gradient`);
    the solve is for the increment dp = p^(n+1) - p^n (zero on open faces, and the
    compressible term of M5 is kappa dp), which is added to ``p``.

    ``divergence_target`` (1/s; None or 0: none) is the stopping rule on max |div u| after the
    projection: a 2-norm residual bounds the largest cell only loosely, so while a converged
    solve leaves more than the target, ``rtol`` is tightened by the shortfall,
    ``rtol * 0.5 * target / max|div u|`` (not below 1e-15), and the projection is made again
    from u* (and, for the increment, from p^n; otherwise the last pressure is the warm start),
    at most :data:`DIVERGENCE_ATTEMPTS` solves. The info returned is the last solve's, with the
    iterations and seconds of all of them.
    """
    saved = [vc.copy() for vc in vel[:grid.dimension]] if divergence_target else None
    saved_pressure = p.copy() if divergence_target and increment else None
    iterations, seconds = 0, 0.0
    for _attempt in range(DIVERGENCE_ATTEMPTS):
        info = _project_once(grid, bcs, vel, rho, p, dt, solver, kappa, rtol, maxiter, gauge_weight, increment)
        iterations += info.iterations
        seconds += info.seconds
        if not divergence_target or info.max_divergence <= divergence_target or not info.converged:
            break
        rtol = max(rtol * 0.5 * divergence_target / info.max_divergence, 1e-15)
        for c in range(grid.dimension):
            vel[c][...] = saved[c]
        if saved_pressure is not None:
            p[...] = saved_pressure
    info.iterations, info.seconds = iterations, seconds
    return info


def _project_once(grid: StaggeredGrid, bcs: BoundaryConditions, vel, rho, p, dt, solver, kappa, rtol: float,
                  maxiter: int, gauge_weight, increment: bool) -> ProjectionInfo:
    """One solve of M5 at ``rtol`` and the projection with its pressure (:func:`project`'s arguments)."""
    lo, hi = grid.bounds()
    interior = grid.interior()
    u, v, w = vel
    div = divergence_faces_to_centres(u, v, w, grid.spacing, lo, hi, grid.sz)
    bc_kinds = bcs.pressure_bc(grid.dimension)
    p_ref = 0.0 if increment else reference_pressure(bcs)
    p_old = np.zeros(grid.cells) if increment else p[interior] - p_ref
    b = -div[interior] / dt
    if kappa is not None:
        kappa = np.ascontiguousarray(kappa[interior])
        b = b + kappa * p_old
    betas = face_coefficients(grid, rho)
    info = solver.solve(betas[0], betas[1], betas[2], np.ascontiguousarray(b), grid.spacing, bc_kinds,
                        kappa=kappa, x0=np.ascontiguousarray(p_old), rtol=rtol, maxiter=maxiter)
    singular = kappa is None and not any("dirichlet" in sides for sides in bc_kinds)
    if singular and gauge_weight is not None:
        weight = gauge_weight[interior]  # not `w`: that name holds the z face velocity
        if float(np.sum(weight)) > 0.0:
            info.p -= float(np.sum(weight * info.p) / np.sum(weight))
    q = _ghosted(grid, bc_kinds, info.p, p_ref)
    if increment:
        p[interior] += info.p
    else:
        p[interior] = info.p + p_ref
    # u = u* - dt beta grad p on the faces the momentum equation owns (walls and inflow keep theirs)
    _subtract_gradient(grid, bcs, vel, betas, q, dt)
    div = divergence_faces_to_centres(u, v, w, grid.spacing, lo, hi, grid.sz, out=div)
    return ProjectionInfo(iterations=info.iterations, residual=info.residual, converged=info.converged,
                          seconds=info.setup_seconds + info.solve_seconds,
                          max_divergence=float(np.max(np.abs(div[interior]))))
