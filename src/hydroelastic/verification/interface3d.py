"""3D verification of the liquid-fraction advection: LeVeque's deformation of a sphere, and a 3D dam break.

* **deformation-3d** (LeVeque 1996, section 9.5; Enright et al. 2002, section 6.4): on the
  unit cube, a sphere of radius 0.15 m at (0.35, 0.35, 0.35) m in the flow (m/s)::

      u =  2 sin^2(pi x) sin(2 pi y) sin(2 pi z) cos(pi t / T)
      v = -  sin(2 pi x) sin^2(pi y) sin(2 pi z) cos(pi t / T)
      w = -  sin(2 pi x) sin(2 pi y) sin^2(pi z) cos(pi t / T)

  with T = 3 s: stretched into a thin sheet at t = T/2, back to the sphere at t = T. The face
  velocities are the exact averages of u over each face (the field is a product of one
  function per axis, so the face average is a product of 1D cell averages): by the
  divergence theorem their discrete divergence is zero to rounding, as a conservative scheme
  needs. Metrics at t = T: volume inside phi >= 1/2 (trilinear phi on SUB^3 points per cell)
  against 4/3 pi r^3 (target <= 5 %), and the symmetric difference with the exact sphere
  (shape error); the change of sum(phi) dx^3 is in the notes. Full: 64^3 with T = 3 s,
  THINC/WLIC and CIP with the free-surface particles held to the 5 %, CIP alone reported;
  quick: 32^3 with T = 1 s (a milder deformation; the same flow), THINC/WLIC, held to a
  regression floor (4.8 cells per radius is too coarse for 5 %) and to sum(phi) conserved to
  1e-12. With particles sum(phi) grows: the volume-neutral M2 holds the volume inside
  phi = 1/2, and CIP's smeared tails grow. Measured studies: docs/notes/liquid-fraction-schemes.md.
* **dam-break-3d**: the built-in 2D dam break (Martin & Moyce column, ``verification/
  dam_break.py``) extruded over a few cells in y (z up) between free-slip walls, a coarse 3D run of
  the whole fluid step (3D multigrid, 3D sweeps, 3D probes). The flow stays 2D, so the front
  must agree with the 2D run at the same dx to the Poisson tolerance accumulated over the run
  (FRONT_TOL) at T = t sqrt(2 g / a) = 1.5 .. 3: a check of the 3D code path on a planar flow,
  not of 3D physics.
  Quick and full: a / 10, 4 cells deep (the 2D run is a / 10 too).
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ..backend import FLOAT
from ..grid.staggered import CENTRE, StaggeredGrid
from ..grid.interpolation import interpolate_centres
from .base import Metric, VerificationResult, progress, register
from .interface import REDISTRIBUTE_EVERY, kinematic_model

CFL = 0.25             # docs/method.md section 2
SUB = 2                # sample points per cell and axis for volumes
RADIUS, CENTRE_XYZ = 0.15, (0.35, 0.35, 0.35)
VOLUME_TARGET = 0.05   # the target for the volume error at t = T
QUICK_FLOOR = 0.075    # quick run (32^3, T = 1 s): measured 6.58 % with THINC/WLIC
#: the extruded 3D front against the 2D front at the same dx. The flow has no y-dependence, so the 3D step
#: reduces to the 2D one but for the pressure solve, which stops at the same relative residual (poisson_rtol
#: 1e-8) on another hierarchy: each step may leave the two velocities apart by about that much, and the
#: front, a sum over the run's few hundred steps, by a few 1e-6. 1e-5 holds that; a 3D-only error in the
#: x or z sweeps, the 3D operators or the 3D probes moves the front by far more than that.
FRONT_TOL = 1e-5


# ----------------------------------------------------------------------------- deformation-3d
def _mean_sin2(a, b):
    """Mean of sin^2(pi x) over [a, b] (a < b, m)."""
    return 0.5 - (np.sin(2 * np.pi * b) - np.sin(2 * np.pi * a)) / (4 * np.pi * (b - a))


def _mean_sin_2(a, b):
    """Mean of sin(2 pi x) over [a, b]."""
    return (np.cos(2 * np.pi * a) - np.cos(2 * np.pi * b)) / (2 * np.pi * (b - a))


def deformation_faces(grid: StaggeredGrid) -> list[np.ndarray]:
    """Face-averaged LeVeque velocities (m/s) at cos(pi t / T) = 1, whole storage arrays (halos too)."""
    dx = grid.dx
    xc = grid.coordinates(CENTRE)  # centres along each axis; cell spans [c - dx/2, c + dx/2]
    lo = [c - 0.5 * dx for c in xc]
    hi = [c + 0.5 * dx for c in xc]
    node = [np.append(lo[a], hi[a][-1]) for a in range(3)]  # face positions along each axis
    s2 = [_mean_sin2(lo[a], hi[a]) for a in range(3)]        # cell means along a transverse axis
    s1 = [_mean_sin_2(lo[a], hi[a]) for a in range(3)]
    p2 = [np.sin(np.pi * node[a]) ** 2 for a in range(3)]    # point values at the faces along the normal
    p1 = [np.sin(2 * np.pi * node[a]) for a in range(3)]
    u = 2.0 * p2[0][:, None, None] * s1[1][None, :, None] * s1[2][None, None, :]
    v = -s1[0][:, None, None] * p2[1][None, :, None] * s1[2][None, None, :]
    w = -s1[0][:, None, None] * s1[1][None, :, None] * p2[2][None, None, :]
    return [np.ascontiguousarray(a, dtype=FLOAT) for a in (u, v, w)]


def _sphere_distance(x, y, z):
    return RADIUS - np.sqrt((x - CENTRE_XYZ[0]) ** 2 + (y - CENTRE_XYZ[1]) ** 2 + (z - CENTRE_XYZ[2]) ** 2)


def run_deformation(n: int, period: float, scheme: str, particles: bool = False) -> dict:
    """Advect the sphere over one period (s) on n^3 cells with ``scheme``; volume and shape metrics at t = T.

    The Model's step in kinematic mode (``verification.interface.kinematic_model``): phi in the
    mid-step velocity; with ``particles`` the free-surface particles too (RK4 through the face
    velocities at t, t + dt/2, t + dt; M2 with ``conserve="enclosed"`` after every step;
    redistribution every REDISTRIBUTE_EVERY steps), as the 2D driver of ``verification/interface.py``
    runs them.
    """
    grid = StaggeredGrid((n, n, n), 1.0 / n, dimension=3)
    x, y, z = grid.mesh()
    phi = grid.zeros()
    phi[grid.interior()] = np.clip(0.5 + _sphere_distance(x, y, z) / grid.dx, 0.0, 1.0)
    unit = deformation_faces(grid)
    speed = max(float(np.max(np.abs(a))) for a in unit)
    steps = int(np.ceil(period * speed / (CFL * grid.dx)))
    dt = period / steps

    def faces(step, dt, at):  # the field at t = (step + at) dt: unit times cos(pi t / T)
        factor = np.cos(np.pi * (step + at) * dt / period)
        return [a * factor for a in unit]

    model = kinematic_model(grid, phi, faces, scheme=scheme, particles=particles, seed=0, conserve="enclosed")
    phi = model.phi_liquid
    sum0 = float(np.sum(phi[grid.interior()]))
    fp = model.particles
    counts = []
    label = f"sphere {n}^3, {scheme}, {'with' if particles else 'without'} particles"
    progress(f"{label}: {steps} steps")
    start = time.perf_counter()
    for step in range(steps):
        model.step(dt)
        if fp is not None and (step + 1) % REDISTRIBUTE_EVERY == 0:
            counts.append(fp.count)  # just redistributed (Model.correct_by_particles)
    seconds = time.perf_counter() - start
    progress(f"{label}: done")
    # sample SUB^3 points per cell
    m = n * SUB
    s = (np.arange(m) + 0.5) * grid.dx / SUB
    exact_volume = 4.0 / 3.0 * np.pi * RADIUS ** 3
    inside_count, sym_count = 0, 0
    for i0 in range(0, m, 16):  # in slabs to bound the memory
        X, Y, Z = np.meshgrid(s[i0:i0 + 16], s, s, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
        inside = interpolate_centres(grid, phi, pts) >= 0.5
        exact = _sphere_distance(X.ravel(), Y.ravel(), Z.ravel()) >= 0.0
        inside_count += int(np.sum(inside))
        sym_count += int(np.sum(inside ^ exact))
    cell = (grid.dx / SUB) ** 3
    return {"volume": inside_count * cell, "shape_error": sym_count * cell, "exact": exact_volume,
            "sum_change": float(np.sum(phi[grid.interior()])) / sum0 - 1.0, "steps": steps, "seconds": seconds,
            "min": float(phi.min()), "max": float(phi.max()), "seeded": fp.count if fp else 0,
            "count_range": (min(counts), max(counts)) if counts else (0, 0)}


@register("deformation-3d", "LeVeque 3D deformation of a sphere, T = 3 s: volume inside phi >= 1/2 at t = T")
def deformation_3d(quick: bool) -> VerificationResult:
    """Volume error of the sphere at t = T within 5 % (64^3, T = 3 s; quick: 32^3, T = 1 s, a regression floor).

    Full: THINC/WLIC and CIP with the free-surface particles (the two liquid-fraction schemes a case
    runs) are held to the 5 %; CIP without particles is run beside them and reported in the notes.
    """
    result = VerificationResult("deformation-3d")
    # (cells, period s, scheme, particles, held to a tolerance)
    plan = [(32, 1.0, "thinc", False, True)] if quick else [
        (64, 3.0, "thinc", False, True), (64, 3.0, "cip", True, True), (64, 3.0, "cip", False, False)]
    for n, period, scheme, particles, held in plan:
        r = run_deformation(n, period, scheme, particles=particles)
        err = abs(r["volume"] - r["exact"]) / r["exact"]
        label = scheme + (" + particles" if particles else "")
        tag = f"{scheme}{'_particles' if particles else ''}_{n}_T{period:g}"
        tol = QUICK_FLOOR if quick else VOLUME_TARGET
        if held:
            result.metrics[f"{tag}_volume_error"] = Metric(
                err, 0.0, tol, kind="max", note="|V - V_exact| / V_exact, V inside phi >= 1/2" +
                (" (32^3: 4.8 cells per radius; regression floor, the 5 % target is for 64^3)" if quick else ""))
        if scheme == "thinc":
            result.metrics[f"{tag}_sum_phi_change"] = Metric(
                abs(r["sum_change"]), 0.0, 1e-12, kind="max", note="|sum(phi)(T) / sum(phi)(0) - 1|, flux form")
        result.data.setdefault("runs", []).append({"scheme": scheme, "particles": particles, "n": n,
                                                   "period": period, **r})
        extra = (f", particles seeded {r['seeded']}, after redistributions {r['count_range'][0]}-"
                 f"{r['count_range'][1]}" if particles else "") + ("" if held else " (reported, not held)")
        result.notes.append(
            f"{label} {n}^3, T = {period:g} s, {r['steps']} steps (CFL {CFL}): volume error "
            f"{(r['volume'] - r['exact']) / r['exact']:+.4f}, shape error {r['shape_error'] / r['exact']:.4f} of V, "
            f"sum(phi) change {r['sum_change']:+.2e}, phi in [{r['min']:.2e}, {r['max']:.6f}], "
            f"{r['seconds']:.1f} s{extra}")
    return result


# ----------------------------------------------------------------------------- dam-break-3d
def dam_break_3d_case(cells_across: int, depth_cells: int, t_end: float, scheme: str | None = None):
    """The built-in dam-break case extruded over ``depth_cells`` cells (free-slip walls), as a Case.

    3D convention of the probes: z is up, so the 2D case's (x, y) become (x, z) and the depth is y.
    """
    import tomllib

    from ..config.loader import builtin_case_text, validate_case
    from .dam_break import A

    data = tomllib.loads(builtin_case_text("dam-break"))
    dx = A / cells_across
    depth = depth_cells * dx
    def extrude(xy, y):  # (x, z-up) of the 2D case -> (x, y, z) with depth along y (3D probes: z is up)
        return [xy[0], y, xy[1]]

    dom = data["domain"]
    dom.update(dimension=3, lower=extrude(dom["lower"], 0.0), upper=extrude(dom["upper"], depth),
               gravity=extrude(dom["gravity"], 0.0))
    data["grid"]["dx"] = dx
    data["time"]["end"] = t_end
    for region in data["regions"]:
        region["lower"] = extrude(region["lower"], 0.0)
        region["upper"] = extrude(region["upper"], depth)
    b = data["boundaries"]
    b["z_low"], b["z_high"] = b.pop("y_low"), b.pop("y_high")
    b["y_low"] = b["y_high"] = {"type": "wall", "slip": True}
    for probe in data["probes"]:
        if "point" in probe:
            probe["point"] = extrude(probe["point"], 0.5 * depth)
    data["output"].update(interval=0.002, fields_interval=0, figures=False)
    if scheme is not None:
        data.setdefault("numerics", {})["phi_scheme"] = scheme
        if scheme == "thinc" and data["time"].get("gas_cfl", 0.0) > 0.5:
            data["time"]["gas_cfl"] = 0.5  # THINC's bound
    return validate_case(data, label="dam-break-3d")


def run_dam_break_3d(cells_across: int, depth_cells: int, t_end: float, scheme: str | None = None) -> dict:
    """series.csv columns of the extruded dam break."""
    from ..io.series import read_series
    from ..simulation import run_case

    case = dam_break_3d_case(cells_across, depth_cells, t_end, scheme)
    with tempfile.TemporaryDirectory() as tmp:
        run_case(case, Path(tmp), progress=False)
        return read_series(Path(tmp) / "series.csv")


@register("dam-break-3d", "coarse 3D dam break (2D column extruded in y): front equal to the 2D run's to 1e-5")
def dam_break_3d(quick: bool) -> VerificationResult:
    """Front of the extruded 3D dam break against the 2D run at the same dx (a / 10), T = 1.5 .. 3."""
    from .dam_break import A, G, TIMES, _run

    result = VerificationResult("dam-break-3d")
    scale = np.sqrt(2 * G / A)
    cells, depth, t_max = 10, 4, 3.05
    two = _run(cells, t_max / scale, False)
    three = run_dam_break_3d(cells, depth, t_max / scale)
    for tt in TIMES:
        z2 = float(np.interp(tt, two["time"] * scale, two["front"] / A))
        z3 = float(np.interp(tt, three["time"] * scale, three["front"] / A))
        result.metrics[f"{cells}_per_a_front_T{tt:g}_3d_vs_2d"] = Metric(
            z3 / z2 - 1.0, 0.0, FRONT_TOL, kind="abs", note="(Z_3D - Z_2D) / Z_2D, same dx")
    vol = three["liquid_volume"]
    result.notes.append(f"3D a/{cells}, {depth} cells deep: liquid volume change "
                        f"{float(np.max(np.abs(vol - vol[0])) / vol[0]):.2e}")
    return result
