"""Verification of the free-surface particles (M2, M6): Zalesak's slotted disk and the single vortex.

Closed forms from the reference list (``shared/reference/README.md``), on the unit square
(1 m) with walls:

* **zalesak**: disk of radius 0.15 m at (0.5, 0.75) m with a slot 0.05 m wide, 0.25 m long,
  open downwards; solid rotation about the centre, one revolution in T = 628 s
  (u = (pi/314)(0.5 - y), v = (pi/314)(x - 0.5)); exact area 0.05822 m^2.
* **single-vortex** (LeVeque 1996, Enright et al. 2002): stream function
  psi = (1/pi) sin^2(pi x) sin^2(pi y) cos(pi t / T), T = 8 s, circle r = 0.15 m at
  (0.5, 0.75) m; the flow reverses, so the circle comes back at t = T.

No Navier-Stokes here: the face velocities come from the stream function at the cell
corners (u = dpsi/dy, v = -dpsi/dx as corner differences, so the discrete divergence is
exactly zero), at t, t + dt/2 and t + dt. The run is the Model's own step in kinematic mode
(``Model.prescribed_flow``, :func:`kinematic_model`), each step (CFL 0.25 on the fastest face):
CIP (M3, ``fluid.cip.ClippedCIP``, clipped to [0, 1], sweep order alternating) on phi with the
mid-step velocity averaged to the centres (``Model.advect_liquid_fraction``); the particles' RK4
step (M6) through the three fields; the correction M2; every ``REDISTRIBUTE_EVERY`` steps the
redistribution (``Model.correct_by_particles``). Initial phi: clamp(1/2 + d/dx, 0, 1) of the
exact signed distance (the cell fraction of a grid-aligned plane; it does as well as cell volume
fractions: docs/notes/zalesak-and-particles.md).

Metrics at t = T against the exact shape, sampled on SUB x SUB points per cell with phi
interpolated bilinearly: area inside phi >= 1/2 and the area of the symmetric difference
between that region and the exact shape (shape error), with and without particles; the
liquid volume sum(phi) dx^2 is in the notes. The initial phi already has a shape error of
0.6 % (Zalesak, 100 x 100) by this measure.

The driver's options (``run_case``): ``sharpen="tangent"`` (the tangent transformation of phi),
``method="kernel"`` (M2 in docs/method.md's kernel form), ``scheme="thinc"`` (THINC/WLIC,
``fluid/thinc.py``; ``numerics.phi_scheme`` in a case), ``conserve`` (M2's volume-neutral variants,
``interface/correction.py``) and ``gas_margin`` (escaped particles kept until that many dx beyond
their radius, a deviation from docs/method.md section 3). The defaults: plain CIP, M2 in the distance
form with ``conserve="enclosed"`` (in a case file ``numerics.particle_conservation = "enclosed"``,
opt-in there: after M2 the volume inside phi = 1/2 is brought back to its value at seeding from the
cells no particle supports), and the particles' shallow refill (new particles only within 0.5 dx of
the surface, ``FreeSurfaceParticles.refill_depth``).

THINC/WLIC is run beside CIP in every run, without particles (metrics ``*_thinc_area_error``, held to
the issue's 2 %, and ``*_thinc_shape_error``, a regression floor of CRITERIA_THINC) and, in the full
runs, with them (notes). The particles are one-sided: M2 only adds liquid, so where CIP puts liquid
in the gas (the rounded inner corners of Zalesak's slot) no particle can take it away; this is why
Zalesak misses the issue's shape-error ratio of 2 (CRITERIA below).

Measured studies: docs/notes/zalesak-and-particles.md (the variants, what limits Zalesak) and
docs/notes/liquid-fraction-schemes.md (CIP against THINC/WLIC).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..backend import FLOAT
from ..fluid.cip import cip_advect
from ..fluid.phases import PhaseProperties
from ..grid.boundary import BoundaryConditions
from ..grid.staggered import CENTRE, StaggeredGrid
from ..grid.interpolation import interpolate_centres
from ..model import Model
from ..numerics import Numerics
from ..post.plotting import pyplot
from .base import Metric, VerificationResult, progress, register

CFL = 0.25                 # docs/method.md section 2: advective CFL <= 0.25
REDISTRIBUTE_EVERY = 10    # steps between redistributions (docs/method.md step 9's K)
SUB = 4                    # sample points per cell and axis for areas
TANGENT_EPS = 0.01         # tangent transformation keeps phi in (eps/2, 1 - eps/2)
INITIAL_PROFILE = "ramp"   # initial phi: clamp(1/2 + d/dx, 0, 1) of the exact distance (see initial_phi)
CONSERVE = "enclosed"      # M2's volume-neutral variant (interface/correction.py): hold the volume inside phi = 1/2


# ----------------------------------------------------------------------------- the two problems
@dataclass(frozen=True)
class Flow:
    """A prescribed 2D flow on the unit square: stream function (m^2/s), period (s), exact shape at t = period."""

    name: str
    stream: Callable[[np.ndarray, np.ndarray, float], np.ndarray]
    period: float
    distance: Callable[[np.ndarray, np.ndarray], np.ndarray]  # signed distance (m), liquid positive
    area: float  # exact area (m^2)

    def shape(self, x, y):
        """Whether the points (m) lie in the exact shape."""
        return self.distance(x, y) >= 0.0


def _circle_distance(x, y):
    """Signed distance (m) to the circle of radius 0.15 m at (0.5, 0.75) m, inside positive."""
    return 0.15 - np.hypot(x - 0.5, y - 0.75)


def _box_distance(x, y, centre, half):
    """Signed distance (m) to an axis-aligned box, outside positive."""
    qx, qy = np.abs(x - centre[0]) - half[0], np.abs(y - centre[1]) - half[1]
    return np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + np.minimum(np.maximum(qx, qy), 0.0)


def slotted_disk_distance(x, y):
    """Signed distance (m) to Zalesak's disk less the slot (0.05 m wide, up to y = 0.85 m), inside positive.

    min(disk, outside of slot): exact on the surface and in most of the band, the usual CSG form.
    """
    slot = _box_distance(x, y, (0.5, 0.675), (0.025, 0.175))  # from below the disk up to 0.85 m
    return np.minimum(_circle_distance(x, y), slot)


_OMEGA = np.pi / 314.0  # rad/s: one revolution in 628 s


def _zalesak_stream(x, y, t):
    return -0.5 * _OMEGA * ((x - 0.5) ** 2 + (y - 0.5) ** 2)


def _vortex_stream(x, y, t):
    return (np.sin(np.pi * x) ** 2 * np.sin(np.pi * y) ** 2) * np.cos(np.pi * t / 8.0) / np.pi


# area of the disk less the slot's part of it (the slot's lower end is cut by the circle)
_SLOT_X = np.linspace(-0.025, 0.025, 20001)
_SLOT_AREA = float(np.trapezoid(0.85 - (0.75 - np.sqrt(0.15 ** 2 - _SLOT_X ** 2)), _SLOT_X))
ZALESAK = Flow("zalesak", _zalesak_stream, 628.0, slotted_disk_distance, np.pi * 0.15 ** 2 - _SLOT_AREA)
VORTEX = Flow("single-vortex", _vortex_stream, 8.0, _circle_distance, np.pi * 0.15 ** 2)


# ----------------------------------------------------------------------------- driver
def face_velocity(grid: StaggeredGrid, flow: Flow, t: float) -> list[np.ndarray]:
    """Face velocities (m/s) on the whole storage arrays (halos too) from corner differences of psi at t (s)."""
    hx, hy = grid.spacing[0], grid.spacing[1]
    xc, yc, _ = grid.coordinates(CENTRE)
    x_lo, y_lo = xc - 0.5 * hx, yc - 0.5 * hy  # cell corners: low corner of each storage cell, plus one
    xn = np.append(x_lo, x_lo[-1] + hx)
    yn = np.append(y_lo, y_lo[-1] + hy)
    psi = flow.stream(xn[:, None], yn[None, :], t)
    u = ((psi[:, 1:] - psi[:, :-1]) / hy)[:, :, None]        # x-faces: (nx + 2g + 1, ny + 2g)
    v = (-(psi[1:, :] - psi[:-1, :]) / hx)[:, :, None]       # y-faces: (nx + 2g, ny + 2g + 1)
    w = grid.zeros("z-face")
    return [np.ascontiguousarray(u, dtype=FLOAT), np.ascontiguousarray(v, dtype=FLOAT), w]


def sample_points(grid: StaggeredGrid, sub: int = SUB) -> tuple[np.ndarray, np.ndarray]:
    """x, y (m) of sub x sub points per interior cell, flattened."""
    n = grid.cells
    xs = grid.origin[0] + (np.arange(n[0] * sub) + 0.5) * grid.spacing[0] / sub
    ys = grid.origin[1] + (np.arange(n[1] * sub) + 0.5) * grid.spacing[1] / sub
    x, y = np.meshgrid(xs, ys, indexing="ij")
    return x.ravel(), y.ravel()


def initial_phi(grid: StaggeredGrid, flow: Flow, profile: str = INITIAL_PROFILE, sub: int = 8) -> np.ndarray:
    """Initial phi (centre array with halos): ``"ramp"`` clamp(1/2 + d/dx, 0, 1) of the exact distance d (m).

    ``"fraction"``: the cell volume fractions instead (sub x sub samples per cell).
    """
    phi = grid.zeros()
    if profile == "ramp":
        x, y, _ = grid.mesh()
        phi[grid.interior()] = np.clip(0.5 + flow.distance(x, y) / grid.dx, 0.0, 1.0)
        return phi
    x, y = sample_points(grid, sub)
    inside = flow.shape(x, y).reshape(grid.cells[0], sub, grid.cells[1], sub)
    phi[grid.interior()] = inside.mean(axis=(1, 3))[:, :, None]
    return phi


def shape_metrics(grid: StaggeredGrid, phi: np.ndarray, flow: Flow) -> tuple[float, float]:
    """Area (m^2) inside phi >= 1/2 and area (m^2) of its symmetric difference with the exact shape."""
    x, y = sample_points(grid)
    pts = np.stack([x, y, np.full_like(x, grid.origin[2] + 0.5 * grid.spacing[2])], axis=1)
    inside = interpolate_centres(grid, phi, pts) >= 0.5
    cell = (grid.dx / SUB) ** 2 if grid.isotropic else (grid.spacing[0] / SUB) * (grid.spacing[1] / SUB)
    return float(np.sum(inside)) * cell, float(np.sum(inside ^ flow.shape(x, y))) * cell


def _tangent_advect(phi, grad, vel, dt, dx, lo, hi, sz, reverse):
    """CIP step of the tangent transform of phi (Yabe & Xiao): F = tan(pi (1 - eps)(phi - 1/2)), then back."""
    a = np.pi * (1.0 - TANGENT_EPS)
    f = np.tan(a * (np.clip(phi, 0.0, 1.0) - 0.5))
    g = grad * (a * (1.0 + f * f))
    cip_advect(f, g, *vel, dt, dx, lo, hi, sz, reverse=reverse)
    phi[...] = np.arctan(f) / a + 0.5
    grad[...] = g / (a * (1.0 + f * f))


class TangentCIP:
    """Study-only phi scheme (``sharpen="tangent"``): CIP on the tangent transform of phi, then back.

    A strategy of the Model's ``phi_scheme`` kind (``fluid.cip.ClippedCIP``), handed to the model by
    :func:`run_case`; no case key. Postcondition of :meth:`advect`: phi in (eps/2, 1 - eps/2) and its
    gradient carried along the characteristics of the cell-centre velocity; halos left to the caller.
    """

    name = "cip-tangent"

    def advect(self, grid, phi, gradient, faces, centres, dt, reverse, fill_halos) -> None:
        """One step dt (s) of phi and ``gradient`` in place in the ``centres`` velocity (m/s); ``faces`` unused."""
        lo, hi = grid.bounds()
        _tangent_advect(phi, gradient, centres, dt, grid.dx, lo, hi, grid.sz, reverse)


def kinematic_model(grid: StaggeredGrid, phi: np.ndarray, flow: Callable, scheme: str = "cip",
                    particles: bool = False, seed: int = 0, conserve: str | None = CONSERVE) -> Model:
    """A Model in kinematic mode on ``grid`` (walls all round), initialised with the liquid fraction ``phi``.

    ``flow(step, dt, at)``: the face velocities at t = (step + at) dt (``Model.prescribed_flow``);
    ``scheme``: ``numerics.phi_scheme``; ``particles``: the free-surface particles seeded with ``seed``,
    M2 with ``conserve`` (None: M2 alone) and redistributed every REDISTRIBUTE_EVERY steps. The phase
    properties play no part (no momentum is solved).
    """
    numerics = Numerics(phi_scheme=scheme, free_surface_particles=particles, seed=seed,
                        redistribute_every=REDISTRIBUTE_EVERY,
                        particle_conservation="none" if conserve is None else conserve)
    model = Model(grid, BoundaryConditions.closed(), PhaseProperties(1.0, 0.0), PhaseProperties(1000.0, 0.0),
                  numerics=numerics)
    model.prescribed_flow = flow
    model.phi_liquid[...] = phi
    model.initialise()
    return model


def run_case(flow: Flow, n: int, particles: bool, sharpen: str | None = None, method: str = "distance",
             seed: int = 0, fraction: float = 1.0, scheme: str = "cip", conserve: str | None = CONSERVE,
             gas_margin: float = 0.0, aspect: int = 1, profile: str | None = None) -> dict:
    """Advect phi (and the particles) over ``fraction`` of a period on n x n cells; returns phi, particles, timings.

    ``aspect``: box cells that many times as wide as tall (n / aspect x n cells; 1: cubes).
    ``profile``: the initial phi (:func:`initial_phi`); by default INITIAL_PROFILE on cubes and
    ``"fraction"`` on box cells (the ramp takes one cell size).

    The Model's step in kinematic mode (:func:`kinematic_model`). ``scheme``: ``"cip"`` (M3, clipped)
    or ``"thinc"`` (THINC/WLIC in flux form, ``fluid.thinc``; grad is then the central gradient of
    phi); ``sharpen="tangent"``: :class:`TangentCIP` instead of CIP. ``method``: M2's form
    (``Model.correction_method``). ``conserve``: the volume-neutral variant of M2
    (``interface.correction``, default ``"enclosed"``; None: M2 alone). ``gas_margin`` (dx): the
    particles' opt-in deletion margin on the gas side (0: docs/method.md's rule).
    """
    if sharpen not in (None, "tangent"):
        raise ValueError(f"unknown sharpen {sharpen!r}; known: None, 'tangent'")
    if aspect == 1:
        grid = StaggeredGrid((n, n, 1), 1.0 / n, dimension=2)
    else:
        grid = StaggeredGrid((n // aspect, n, 1), (1.0 / (n // aspect), 1.0 / n), dimension=2)
    if profile is None:
        profile = INITIAL_PROFILE if grid.isotropic else "fraction"
    # the fastest face speed fixes one dt for the whole run, with a whole number of steps in T
    probe = face_velocity(grid, flow, 0.0)
    speed = max(float(np.max(np.abs(probe[0]))), float(np.max(np.abs(probe[1]))))
    steps = int(np.ceil(flow.period * speed / (CFL * grid.min_spacing)))
    dt = flow.period / steps
    steady = flow is ZALESAK

    def faces(step, dt, at):
        return probe if steady else face_velocity(grid, flow, step * dt + at * dt)

    model = kinematic_model(grid, initial_phi(grid, flow, profile), faces, scheme=scheme, particles=particles, seed=seed,
                            conserve=conserve)
    if sharpen == "tangent" and scheme != "thinc":
        model.phi_scheme = TangentCIP()
    model.correction_method = method
    fp = model.particles
    if fp is not None:
        fp.gas_margin = float(gas_margin)
    seeded = fp.count if fp else 0
    added = 0.0
    counts = []
    label = (f"{flow.name} {n} x {n}, {scheme}{' (' + sharpen + ')' if sharpen else ''}, "
             f"{'with' if particles else 'without'} particles")
    progress(f"{label}: {int(round(fraction * steps))} steps")
    start = time.perf_counter()
    for step in range(int(round(fraction * steps))):
        added += model.step(dt).particle_volume
        if fp is not None and (step + 1) % REDISTRIBUTE_EVERY == 0:
            counts.append(fp.count)  # just redistributed (Model.correct_by_particles)
    seconds = time.perf_counter() - start
    phi = model.phi_liquid
    progress(f"{label}: done")
    area, sym = shape_metrics(grid, phi, flow)
    volume = float(np.sum(phi[grid.interior()])) * grid.cell_volume
    return {"grid": grid, "phi": phi, "particles": fp, "steps": steps, "dt": dt, "seconds": seconds,
            "area": area, "shape_error": sym, "volume": volume, "seeded": seeded, "added": added,
            "count_range": (min(counts), max(counts)) if counts else (seeded, seeded)}


# ----------------------------------------------------------------------------- problems
#: Pass criteria per (problem, n): largest area error with particles, smallest shape-error ratio
#: (without / with particles), largest shape error with particles (fraction of the exact area).
#: The issue asks for area <= 2 % and a ratio >= 2. Measured with this one-sided scheme and
#: conserve="enclosed" and the particles' shallow refill (0.5 dx, interface/particles.py; notes of
#: each run): the area error is at most 2 % everywhere; the single vortex meets the ratio (2.2 at
#: 64, 3.0 at 128), Zalesak does not (1.3-1.5). The criteria below are regression floors a little
#: outside the measured values (the single vortex's at the target ratio itself).
CRITERIA = {
    ("zalesak", 100): (0.02, 1.25, 0.016),       # measured 0.13 %, 1.47, 1.43 %
    ("zalesak", 200): (0.02, 1.15, 0.009),       # measured 0.03 %, 1.28, 0.72 %
    ("single-vortex", 64): (0.02, 2.0, 0.23),    # measured 1.95 %, 2.21, 21.2 %
    ("single-vortex", 128): (0.02, 2.0, 0.07),   # measured 0.19 %, 3.0, 6.1 %
}
#: The issue's targets, reported beside the criteria.
TARGET_AREA, TARGET_RATIO = 0.02, 2.0
#: THINC/WLIC without particles (fluid/thinc.py), per (problem, n): largest shape error (fraction of the
#: exact area), a regression floor a little outside the measured value; its area error is held to the
#: issue's TARGET_AREA directly (measured 0.07-1.1 %); WLIC normals from Youngs' stencil.
CRITERIA_THINC = {
    ("zalesak", 100): 0.042,        # measured 3.86 %
    ("zalesak", 200): 0.016,        # measured 1.42 %
    ("single-vortex", 64): 0.18,    # measured 15.8 %
    ("single-vortex", 128): 0.033,  # measured 2.91 %
}


def _compare(result: VerificationResult, flow: Flow, n: int, sharpen: str | None = None,
             thinc_particles: bool = False) -> None:
    """Run with and without particles on n x n cells and record the metrics against CRITERIA.

    Then THINC/WLIC without particles (and, with ``thinc_particles``, with them, for the notes).
    """
    plain = run_case(flow, n, particles=False, sharpen=sharpen)
    with_p = run_case(flow, n, particles=True, sharpen=sharpen)
    tag = f"{n}" + ("_tangent" if sharpen else "")
    area_err = abs(with_p["area"] - flow.area) / flow.area
    plain_err = abs(plain["area"] - flow.area) / flow.area
    ratio = plain["shape_error"] / max(with_p["shape_error"], 1e-300)
    tol_area, tol_ratio, tol_shape = CRITERIA[(flow.name, n)]
    # the targets, so that `hydroelastic verify` says plainly where they are not met;
    # the regression floors of CRITERIA are kept in result.data and held by tests/test_interface.py
    result.metrics[f"{tag}_area_error_particles"] = Metric(
        area_err, 0.0, TARGET_AREA, kind="max", note="|A - A_exact| / A_exact, A inside phi >= 1/2, with particles")
    result.metrics[f"{tag}_shape_error_ratio"] = Metric(
        ratio, None, TARGET_RATIO, kind="min", note="symmetric difference without / with particles")
    result.data.setdefault("floors", {})[tag] = {"area_error_particles": (area_err, tol_area),
                                                 "shape_error_ratio": (ratio, tol_ratio)}
    result.metrics[f"{tag}_shape_error_particles"] = Metric(
        with_p["shape_error"] / flow.area, 0.0, tol_shape, kind="max", note="symmetric difference / A_exact")
    met = area_err <= TARGET_AREA and ratio >= TARGET_RATIO
    result.notes.append(
        f"{flow.name} {n}x{n}{' tangent' if sharpen else ''}, {with_p['steps']} steps (CFL {CFL}): area error "
        f"{plain_err:.4f} without / {area_err:.4f} with particles; shape error {plain['shape_error'] / flow.area:.4f}"
        f" / {with_p['shape_error'] / flow.area:.4f} of A (ratio {ratio:.2f}); volume sum(phi) "
        f"{plain['volume'] / flow.area - 1:+.4f} / {with_p['volume'] / flow.area - 1:+.4f}; particles seeded "
        f"{with_p['seeded']}, after redistributions {with_p['count_range'][0]}-{with_p['count_range'][1]}; "
        f"{plain['seconds']:.1f} s / {with_p['seconds']:.1f} s; issue targets (area <= {TARGET_AREA}, ratio >= "
        f"{TARGET_RATIO}) {'met' if met else 'NOT met'}")
    thinc = run_case(flow, n, particles=False, scheme="thinc")
    t_area = abs(thinc["area"] - flow.area) / flow.area
    t_shape = thinc["shape_error"] / flow.area
    result.metrics[f"{tag}_thinc_area_error"] = Metric(
        t_area, 0.0, TARGET_AREA, kind="max", note="THINC/WLIC, no particles: |A - A_exact| / A_exact")
    result.metrics[f"{tag}_thinc_shape_error"] = Metric(
        t_shape, 0.0, CRITERIA_THINC[(flow.name, n)], kind="max", note="THINC/WLIC, no particles: symmetric "
        "difference / A_exact (regression floor)")
    note = (f"{flow.name} {n}x{n} THINC/WLIC: area error {(thinc['area'] - flow.area) / flow.area:+.4f}, shape "
            f"error {t_shape:.4f} of A, sum(phi) {thinc['volume'] / flow.area - 1:+.5f}, {thinc['seconds']:.1f} s")
    if thinc_particles:
        tp = run_case(flow, n, particles=True, scheme="thinc")
        note += (f"; with particles: area error {(tp['area'] - flow.area) / flow.area:+.4f}, shape error "
                 f"{tp['shape_error'] / flow.area:.4f} (the one-sided M2 only adds liquid, the conservative "
                 f"scheme never takes it back)")
    result.notes.append(note)
    result.data.setdefault("runs", []).append({"flow": flow.name, "n": n, "sharpen": sharpen,
                                               "plain": _plot_data(plain), "particles": _plot_data(with_p),
                                               "thinc": _plot_data(thinc)})


def _plot_data(run: dict) -> dict:
    """What the figure needs from a run: phi on the interior and the particle positions."""
    g = run["grid"]
    fp = run["particles"]
    return {"phi": run["phi"][g.interior()][:, :, 0].copy(), "dx": g.dx,
            "positions": None if fp is None else fp.positions[:, :2].copy()}


def plot_interface(result: VerificationResult, path: str) -> None:
    """phi = 1/2 contours with and without particles against the exact shape, one panel per run."""
    plt = pyplot()
    runs = result.data["runs"]
    fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 4.4), squeeze=False)
    flow = ZALESAK if runs[0]["flow"] == "zalesak" else VORTEX
    for ax, run in zip(axes[0], runs):
        for key, colour, label in (("plain", "tab:red", "CIP"), ("particles", "tab:blue", "CIP + particles"),
                                   ("thinc", "tab:green", "THINC/WLIC")):
            if key not in run:
                continue
            d = run[key]
            n = d["phi"].shape[0]
            c = (np.arange(n) + 0.5) * d["dx"]
            ax.contour(c, c, d["phi"].T, levels=[0.5], colors=colour, linewidths=1.2)
            ax.plot([], [], color=colour, label=label)
        fine = np.linspace(0, 1, 801)
        fx, fy = np.meshgrid(fine, fine, indexing="ij")
        ax.contour(fine, fine, flow.shape(fx, fy).T.astype(float), levels=[0.5], colors="k", linestyles="--",
                   linewidths=1.0)
        ax.plot([], [], "k--", label="exact")
        pos = run["particles"]["positions"]
        if pos is not None:
            ax.plot(pos[:, 0], pos[:, 1], ".", ms=0.6, color="tab:cyan", alpha=0.5)
        ax.set_aspect("equal")
        ax.set_xlim(0.3, 0.7)
        ax.set_ylim(0.55, 0.95)
        ax.set_title(f"{run['flow']} {run['n']}x{run['n']}{' tangent' if run['sharpen'] else ''}, t = T",
                     fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@register("zalesak", "slotted disk, one revolution: area and shape error with and without free-surface particles",
          plot=plot_interface)
def zalesak(quick: bool) -> VerificationResult:
    """Zalesak's disk at t = T against the exact shape; targets on 100 x 100 (area <= 2 %, shape error halved)."""
    result = VerificationResult("zalesak")
    for n in ([100] if quick else [100, 200]):
        _compare(result, ZALESAK, n, thinc_particles=not quick)
    return result


@register("single-vortex", "LeVeque/Enright vortex, T = 8 s: area and shape error with and without particles",
          plot=plot_interface)
def single_vortex(quick: bool) -> VerificationResult:
    """Single vortex at t = T against the initial circle; area <= 2 % and shape error halved with particles."""
    result = VerificationResult("single-vortex")
    _compare(result, VORTEX, 64 if quick else 128, thinc_particles=not quick)
    return result
