"""Verification of the two-way coupling (docs/method.md steps 2, 4, 6-8; M2, M4, M12; section 7).

- ``buoyancy``: a rigid body held at rest, submerged in still water: the net M12 force equals
  the buoyancy rho g V (Archimedes) within 1 % in 2D and 3D, and equals the surface integral
  of the grid pressure, - integral P n dS, within 1 %.
- ``floating-box``: a free box of density 500 kg/m^3 released in water settles at the
  Archimedes draft T = (rho_b / rho_w) H within 2 % (2D; 3D in the full version).
- ``cylinder-slamming``: a rigid circular cylinder (D = 0.1 m) driven into still water at a
  constant 2.8 m/s; the slamming coefficient C_s = F / (rho R V^2) (buoyancy removed)
  against the penetration s follows Campbell & Weynberg (1980, DNV-RP-C205) within 25 % for
  0.1 <= s/R <= 0.4 and falls with s; the early peak is reported beside von Karman (pi)
  and Wagner (2 pi).
- ``elastic-ring-wet``: the free elastic ring in its n = 2 mode, submerged (water inside and
  outside): its frequency over the in-vacuo one against the potential-flow added-mass ratio.

Cylinder slamming, what the metrics hold and why. Campbell & Weynberg's curve is a fit to
experiments; 2D theory, the modified Logvinovich model (Korobkin 2004;
``coupling_setup.mlm_slamming_coefficient``: Wagner's wetted width, the full Bernoulli pressure), lies
22-37 % above it at s/R = 0.1-0.25, so a 2D solver that reproduced the theory would miss the issue's
25 % band there. The run is therefore also held to the model, over 0.1 <= s/R <= 0.25
(``*_mlm_max_deviation``; the model holds until Wagner's contact point nears the equator at s/R =
0.36), and its added mass, the integral of C_s over s/R (von Karman: F = V^2 dm_a/ds at constant
speed), to the model's at s/R = 0.3 (``*_added_mass_mlm_deviation``, ADDED_MASS_TOLERANCE). The
binned C_s stays above Campbell & Weynberg beyond s/R = 0.25: the computed bottom pressure does not
fall as the flow nears separation.

Wet ring: both versions run with the elastic predictor (``numerics.elastic_predictor``: the ring
enters M4 with the velocity its own stresses give it over the step); without it the grid lags the
wall's elastic motion and under-counts the water's added mass.

Measured studies: docs/notes/cylinder-slamming.md (the slamming runs, the gas, the set-up) and
docs/notes/ring-coupling.md (the rings in air and water).
"""
from __future__ import annotations

import math

import numpy as np

from ..coupling.fsi import surface_pressure_force
from ..coupling.grid_transfer import pressure_at_points
from ..post.figures import pyplot
from ..model import Numerics
from ..solid import shapes
from .base import Metric, VerificationResult, progress, register
from .coupling_setup import (G, added_mass_of_series, campbell_weynberg, campbell_weynberg_added_mass, mlm_added_mass,
                             mlm_slamming_coefficient, prescribed_body, rigid_body, segment_area, tank)

# --- buoyancy ------------------------------------------------------------------------------------


def held_body_forces(dimension: int, cells_across: int, steps: int) -> dict:
    """A held rigid disk (2D) or sphere (3D) of radius 0.25 L / 2 submerged in a tank of side L: forces (N or N/m)."""
    length = 0.4 if dimension == 2 else 0.3
    dx = length / cells_across
    radius = 0.05 if dimension == 2 else 0.08
    centre = [0.5 * length] * (dimension - 1) + [0.4 * length]
    model = tank([length] * dimension, dx, water_level=0.8 * length)
    spacing = (0.6 if dimension == 2 else 0.8) * dx
    if dimension == 2:
        pos, vol = shapes.circle(centre, radius, spacing)
        fixed = {"x": "fixed", "y": "fixed", "angle": "fixed"}
    else:
        pos, vol = shapes.sphere(centre, radius, spacing)
        fixed = {k: "fixed" for k in ("x", "y", "z", "roll", "pitch", "yaw")}
    body = rigid_body("ball", pos, vol, 800.0, spacing, dofs=fixed)
    model.add_body(body)
    model.initialise()
    for _ in range(steps):
        model.step(1e-3)
    force, _ = body.fluid_force()
    volume = float(np.sum(body.volumes()))
    buoyancy = 1000.0 * G * volume
    # the lattice body's own volume sets the radius of the surface that bounds it (a cubic lattice
    # sphere holds ~1 % more than 4/3 pi R^3 at these spacings)
    r_eq = math.sqrt(volume / math.pi) if dimension == 2 else (3.0 * volume / (4.0 * math.pi)) ** (1.0 / 3.0)
    surface = surface_pressure_force(lambda p: pressure_at_points(model.grid, model.pressure, p), centre, r_eq,
                                     dimension)
    from ..coupling.fsi import pressure_forces
    p = body.particles
    raw = pressure_forces(p.positions, p.volumes(), pressure_at_points(model.grid, model.pressure, p.positions),
                          body.neighbours(), body.smoothing_length, form="raw").sum(axis=0)
    return {"dimension": dimension, "cells": cells_across, "force": force, "buoyancy": buoyancy,
            "surface": surface, "raw": raw, "particles": p.n, "max_speed": model.max_speed()}


def plot_buoyancy(result: VerificationResult, path: str) -> None:
    """Vertical force over rho g V: M12 (corrected), surface integral, raw M12, per case."""
    plt = pyplot()
    runs = result.data["runs"]
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    labels = [f"{r['dimension']}D, {r['cells']} cells" for r in runs]
    x = np.arange(len(runs))
    for k, (key, name) in enumerate((("force", "M12 (corrected, default)"), ("surface", "- integral P n dS"),
                                     ("raw", "M12 as written (raw)"))):
        ax.bar(x + (k - 1) * 0.27, [r[key][-1] / r["buoyancy"] for r in runs], 0.27, label=name)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhspan(0.99, 1.01, color="g", alpha=0.15, label="1 % band")
    ax.set_xticks(x, labels)
    ax.set_ylabel("vertical force / (rho g V)")
    ax.set_title("held submerged body: fluid force vs Archimedes")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@register("buoyancy", "held submerged body (2D disk, 3D sphere): M12 force vs rho g V and vs the pressure's "
                      "surface integral", plot=plot_buoyancy)
def buoyancy(quick: bool) -> VerificationResult:
    """Net M12 force within 1 % of rho g V and of - integral P n dS, in 2D and 3D."""
    result = VerificationResult("buoyancy")
    # R / dx = 10 (2D) and 6.4, 10.7 (3D); the force settles within ~10 steps of the start
    runs = [held_body_forces(2, 80 if quick else 160, 20 if quick else 40),
            held_body_forces(3, 24 if quick else 40, 15 if quick else 30)]
    for r in runs:
        tag = f"{r['dimension']}d"
        up = r["force"][-1]
        result.metrics[f"{tag}_force_over_buoyancy"] = Metric(up / r["buoyancy"], 1.0, 0.01, kind="rel")
        result.metrics[f"{tag}_force_over_surface_integral"] = Metric(up / r["surface"][-1], 1.0, 0.01, kind="rel")
        result.notes.append(f"{tag}: {r['particles']} particles, {r['cells']} cells across; raw M12 gives "
                            f"{r['raw'][-1] / r['buoyancy']:.3f} of rho g V; spurious speed {r['max_speed']:.2e} m/s")
    result.data["runs"] = runs
    return result


# --- floating box ----------------------------------------------------------------------------------


def float_box(dimension: int, dx: float, duration: float, density: float = 500.0) -> dict:
    """A free box (height H = 0.1 m) released at 80 % of its Archimedes draft; draft history (m) and theory."""
    height, width = 0.1, 0.2
    tank_width, depth = (1.0, 0.3) if dimension == 2 else (0.6, 0.25)
    lengths = [tank_width] * (dimension - 1) + [depth + 0.2]
    model = tank(lengths, dx, water_level=depth)
    draft_theory = density / 1000.0 * height
    bottom = depth - 0.8 * draft_theory
    mid = 0.5 * tank_width
    lower = [mid - 0.5 * width] * (dimension - 1) + [bottom]
    upper = [mid + 0.5 * width] * (dimension - 1) + [bottom + height]
    spacing = 0.6 * dx
    pos, vol = shapes.box(lower, upper, spacing)
    gravity = [0.0] * (dimension - 1) + [-G]
    body = rigid_body("box", pos, vol, density, spacing, gravity=gravity)
    model.add_body(body)
    model.initialise()
    # the level rises as the box sinks: read it where the box does not reach, a box width from the
    # walls on both sides (symmetric, so the first sloshing mode cancels); the liquid-volume
    # estimate would count the liquid the smeared solid edge hides (measured +2 % on the draft)
    from ..io.probes import Probe
    far = [0.1 * tank_width, 0.9 * tank_width]
    if dimension == 2:
        probes = [Probe(f"h{k}", "liquid_height", (x, 0.0)) for k, x in enumerate(far)]
    else:
        probes = [Probe(f"h{k}", "liquid_height", (x, y, 0.0)) for k, (x, y) in
                  enumerate([(far[0], far[0]), (far[1], far[0]), (far[0], far[1]), (far[1], far[1])])]
    times, drafts = [], []
    while model.time < duration - 1e-12:
        model.step(min(model.stable_dt(0.25, 2e-3), duration - model.time))
        y_bottom = body.centre_of_gravity[-1] - 0.5 * height
        level = float(np.mean([p.measure(model) for p in probes]))
        times.append(model.time)
        drafts.append(level - y_bottom)
    t, draft = np.array(times), np.array(drafts)
    return {"dimension": dimension, "t": t, "draft": draft, "theory": draft_theory,
            "mean_draft": equilibrium(t, draft), "particles": body.particles.n,
            "angle": body.motion().get("angle", 0.0)}


def equilibrium(t: np.ndarray, x: np.ndarray) -> float:
    """The level a damped oscillation x(t) settles at: c of a fit c + a exp(-b t) cos(w t + p) (units of x).

    The heave of a floating box is lightly damped (radiation only): a plain time average over
    a run of a few periods is biased by the part period it ends on, so a fit that does not converge,
    or settles outside the range the oscillation swept, raises RuntimeError instead of falling back to it.
    """
    from scipy.optimize import curve_fit
    mean = float(np.mean(x))
    signs = np.nonzero(np.diff(np.sign(x - mean)))[0]
    w0 = np.pi / float(np.mean(np.diff(t[signs]))) if len(signs) > 1 else 2 * np.pi / (t[-1] - t[0])
    amp = 0.5 * float(np.ptp(x))

    def model(tt, c, a, b, w, p):
        return c + a * np.exp(-b * tt) * np.cos(w * tt + p)

    try:
        params, _ = curve_fit(model, t, x, p0=[mean, -amp, 0.1, w0, 0.0], maxfev=20000)
    except RuntimeError as exc:
        raise RuntimeError(f"the fit of the damped oscillation did not converge ({exc}); the plain mean "
                           f"{mean:.6g} would be biased by the part period the run ends on") from exc
    level = float(params[0])
    if not np.min(x) <= level <= np.max(x):
        raise RuntimeError(f"the fitted equilibrium {level:.6g} lies outside the range the oscillation swept "
                           f"[{np.min(x):.6g}, {np.max(x):.6g}]: the fit failed")
    return level


def plot_floating(result: VerificationResult, path: str) -> None:
    """Draft against time, with the Archimedes draft."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for r in result.data["runs"]:
        ax.plot(r["t"], r["draft"] / r["theory"], label=f"{r['dimension']}D")
    ax.axhline(1.0, color="k", lw=0.8, label="Archimedes")
    ax.axhspan(0.98, 1.02, color="g", alpha=0.15, label="2 % band")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("draft / (rho_b / rho_w) H")
    ax.set_title("free box of density 500 kg/m^3 released at 80 % of its draft")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@register("floating-box", "free box of density 500 kg/m^3 in water settles at the Archimedes draft",
          plot=plot_floating)
def floating_box(quick: bool) -> VerificationResult:
    """Mean draft over the second half of the run within 2 % of (rho_b / rho_w) H (2D; 3D in the full version)."""
    result = VerificationResult("floating-box")
    runs = [float_box(2, 0.02 if quick else 0.01, 1.5 if quick else 3.0)]
    if not quick:
        runs.append(float_box(3, 0.025, 2.0))
    for r in runs:
        result.metrics[f"{r['dimension']}d_draft"] = Metric(r["mean_draft"], r["theory"], 0.02, kind="rel", unit="m")
        result.notes.append(f"{r['dimension']}D: {r['particles']} particles, final heel {r['angle']:.2e} rad")
    result.data["runs"] = runs
    return result


# --- cylinder slamming ------------------------------------------------------------------------------

SLAM_SPEED = 2.8      # m/s
SLAM_DIAMETER = 0.1   # m
#: (m) water depth, tank width and height: 12 R deep, 24 R wide, the cylinder's top 0.05 m - dx below the
#: open top. The side walls still add to the late force at 12 R; twice as wide changes it by under 1 %
#: (the tank study: docs/notes/cylinder-slamming.md)
SLAM_TANK = (0.6, 1.2, 0.75)


#: (dx) particle spacing of the bodies the slamming problems drive into the water
DRIVEN_SPACING = 0.6


def driven_body(name: str, positions, volumes, dx: float, tank_size: tuple[float, float, float] = SLAM_TANK,
                compressible: bool = True, density: float = 1000.0):
    """The initialised Model of the slamming tank at cell size dx (m) and its Body, driven down at SLAM_SPEED.

    ``positions`` (N, 2) m and ``volumes`` (N,) m^2: the body's particles, at DRIVEN_SPACING dx;
    ``tank_size``: water depth, width and height (m), open at the top; ``density`` (kg/m^3): the
    body's, which its footprint carries on the grid.
    """
    depth, width, height = tank_size
    model = tank([width, height], dx, water_level=depth, compressible=compressible, open_top=True)
    body = prescribed_body(name, positions, volumes, density, DRIVEN_SPACING * dx, [0.0, -SLAM_SPEED])
    model.add_body(body)
    model.initialise()
    return model, body


def driven_forces(model, body, t_end: float, cfl: float = 0.25):
    """Step ``model`` to t_end (s) at CFL ``cfl``; yield the body's vertical fluid force (N/m) after each step."""
    while model.time < t_end - 1e-12:
        model.step(min(model.stable_dt(cfl, 1e-4), t_end - model.time))
        yield body.fluid_force()[0][1]


def slam(cells_per_radius: int, compressible: bool = True, s_end: float = 0.5,
         tank_size: tuple[float, float, float] = SLAM_TANK, density: float = 1000.0, cfl: float = 0.25) -> dict:
    """Rigid cylinder driven down at 2.8 m/s from one cell above still water; C_s against s / R.

    ``tank_size``: water depth, width and height (m); ``density`` (kg/m^3): the body's, which its
    footprint carries on the grid; ``cfl``: the advective CFL number of the steps.
    """
    radius = 0.5 * SLAM_DIAMETER
    dx = radius / cells_per_radius
    depth, width, _ = tank_size
    pos, vol = shapes.circle([0.5 * width, depth + dx + radius], radius, DRIVEN_SPACING * dx)
    model, body = driven_body("cylinder", pos, vol, dx, tank_size, compressible, density)
    t_end = (dx + s_end * radius) / SLAM_SPEED
    rho, v = 1000.0, SLAM_SPEED
    s_r, cs = [], []
    label = f"R/dx = {cells_per_radius}, {'compressible' if compressible else 'incompressible'} gas"
    progress(f"{label}: {' x '.join(map(str, model.grid.cells[:2]))} cells, to s/R = {s_end:g}")
    report_at = 0.1
    for f in driven_forces(model, body, t_end, cfl):
        bottom = body.centre_of_gravity[1] - radius
        s = depth - bottom
        # buoyancy removed: the hydrostatic force on the submerged segment
        f_hydro = f - rho * G * segment_area(radius, s)
        s_r.append(s / radius)
        cs.append(f_hydro / (rho * radius * v * v))
        if s_r[-1] >= report_at - 1e-9 and s_r[-1] < s_end - 1e-9:
            progress(f"{label}: s/R = {s_r[-1]:.2f}, step {model.step_count}")
            report_at += 0.1
    progress(f"{label}: done, {model.step_count} steps")
    return {"cells_per_radius": cells_per_radius, "compressible": compressible, "s_over_r": np.array(s_r),
            "cs": np.array(cs), "steps": model.step_count}


#: the added mass (the integral of C_s) against 2D theory: reported at ADDED_MASS_AT, held to
#: ADDED_MASS_TOLERANCE at the last of them (s/R = 0.3, Wagner's contact at 72 degrees, near the end
#: of the model's range). A regression bound a little outside the measured runs
#: (docs/notes/cylinder-slamming.md); at s/R = 0.1 and 0.2 they lag the model (the early wetting).
ADDED_MASS_AT = (0.1, 0.2, 0.3)
ADDED_MASS_TOLERANCE = 0.10


def binned(s_over_r: np.ndarray, cs: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean C_s in bins of s / R.

    The force ripples each time the surface crosses a row of cells under the body (period
    dx / V, i.e. dx / R in s / R, measured): bins one cell wide average that out.
    """
    centres, means = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (s_over_r >= lo) & (s_over_r < hi)
        if sel.any():
            centres.append(float(np.mean(s_over_r[sel])))
            means.append(float(np.mean(cs[sel])))
    return np.array(centres), np.array(means)


def plot_slamming_references(ax, s_max: float) -> np.ndarray:
    """Campbell & Weynberg's C_s and the modified Logvinovich model's on ``ax`` up to s/R = s_max; the s/R drawn."""
    s = np.linspace(0.02, s_max, 100)
    ax.plot(s, campbell_weynberg(s), "k-", lw=1.5, label="Campbell & Weynberg (1980)")
    sm = np.linspace(0.02, min(s_max, 0.36), 60)
    ax.plot(sm, mlm_slamming_coefficient(sm), "k--", lw=1.2, label="2D theory: modified Logvinovich (Korobkin 2004)")
    return s


def plot_slamming(result: VerificationResult, path: str) -> None:
    """C_s against s / R for each run, with Campbell & Weynberg and von Karman / Wagner; beside it, its integral."""
    plt = pyplot()
    fig, (ax, am) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.5, 1]})
    for k, r in enumerate(result.data["runs"]):
        gas = "compressible air" if r["compressible"] else "incompressible air"
        ax.plot(r["s_over_r"], r["cs"], "-", color=f"C{k}", lw=0.5, alpha=0.5)
        c, m = binned(r["s_over_r"], r["cs"], _cell_bins(r["cells_per_radius"], 0.0, 0.5))
        label = f"R/dx = {r['cells_per_radius']}, {gas}"
        ax.plot(c, m, "o-", color=f"C{k}", ms=4, label=label + " (cell-wide bins)")
        am.plot(r["s_over_r"], added_mass_of_series(r["s_over_r"], r["cs"]), "-", color=f"C{k}", lw=1.2, label=label)
    s = plot_slamming_references(ax, 0.5)
    ax.fill_between(s, 0.75 * campbell_weynberg(s), 1.25 * campbell_weynberg(s), color="k", alpha=0.1,
                    label="+-25 %")
    ax.axhline(math.pi, color="C3", ls=":", label="von Karman, pi")
    ax.axhline(2 * math.pi, color="C4", ls=":", label="Wagner, 2 pi")
    ax.axvspan(0.1, 0.4, color="g", alpha=0.05)
    ax.set_xlabel("penetration s / R")
    ax.set_ylabel("C_s = F / (rho R V^2)")
    ax.set_ylim(0, 8)
    ax.set_title("rigid cylinder entering at 2.8 m/s (buoyancy removed)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    s = np.linspace(0.0, 0.5, 101)
    am.plot(s, campbell_weynberg_added_mass(s), "k-", lw=1.5, label="Campbell & Weynberg, integrated")
    sm = np.linspace(0.0, 0.36, 37)
    am.plot(sm, mlm_added_mass(sm), "k--", lw=1.2, label="modified Logvinovich, integrated")
    am.set_xlabel("penetration s / R")
    am.set_ylabel("added mass m_a / (rho R^2) = integral of C_s d(s/R)")
    am.set_xlim(right=0.5)
    am.set_title("momentum given to the water (F = V^2 dm_a/ds)")
    am.grid(alpha=0.3)
    am.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _cell_bins(cells_per_radius: int, lo: float, hi: float) -> np.ndarray:
    """Bin edges in s / R from lo to hi, one cell (dx / R) wide."""
    width = 1.0 / cells_per_radius
    return np.arange(lo, hi + 0.5 * width, width)


@register("cylinder-slamming", "rigid cylinder (D = 0.1 m) at 2.8 m/s into still water: C_s(s/R) vs "
                               "Campbell & Weynberg", plot=plot_slamming)
def cylinder_slamming(quick: bool) -> VerificationResult:
    """Binned C_s within 25 % of Campbell & Weynberg for 0.1 <= s/R <= 0.4, and falling with s."""
    result = VerificationResult("cylinder-slamming")
    if quick:
        runs = [slam(10, True, s_end=0.42)]
    else:
        # two resolutions, each with the gas compressible and incompressible (the report)
        runs = [slam(20, True), slam(20, False), slam(40, True), slam(40, False)]
    theory_at = dict(zip(ADDED_MASS_AT, mlm_added_mass(ADDED_MASS_AT)))   # a quadrature of quadratures: once
    for r in runs:
        tag = f"R{r['cells_per_radius']}_{'compressible' if r['compressible'] else 'incompressible'}"
        c, m = binned(r["s_over_r"], r["cs"], _cell_bins(r["cells_per_radius"], 0.1, 0.4))
        deviation = np.abs(m / campbell_weynberg(c) - 1.0)
        result.metrics[f"{tag}_max_deviation"] = Metric(float(np.max(deviation)), None, 0.25, kind="max")
        result.metrics[f"{tag}_falls"] = Metric(float(m[-1] - m[0]), None, 0.0, kind="max",
                                                note="C_s(0.4) - C_s(0.1) must be negative")
        # 2D potential-flow theory where it holds (before Wagner's contact point nears the equator)
        valid = (c >= 0.1) & (c <= 0.25)
        if valid.any():
            mlm = mlm_slamming_coefficient(c[valid])
            result.metrics[f"{tag}_mlm_max_deviation"] = Metric(
                float(np.max(np.abs(m[valid] / mlm - 1.0))), None, 0.25, kind="max",
                note="against the modified Logvinovich model, 0.1 <= s/R <= 0.25 (2D theory, not the issue's target)")
        # the integral of C_s: the added mass the body has given the water (F = V^2 dm_a/ds)
        m_a = added_mass_of_series(r["s_over_r"], r["cs"])
        at = np.array([a for a in ADDED_MASS_AT if a <= r["s_over_r"][-1]])
        ours = np.interp(at, r["s_over_r"], m_a)
        theory = np.array([theory_at[a] for a in at])
        result.metrics[f"{tag}_added_mass_mlm_deviation"] = Metric(
            float(abs(ours[-1] / theory[-1] - 1.0)), None, ADDED_MASS_TOLERANCE, kind="max",
            note=f"m_a / (rho R^2) = int C_s d(s/R) at s/R = {at[-1]:g} against the modified Logvinovich "
                 "model's (2D theory, not the issue's target)")
        result.notes.append(f"{tag}: added mass m_a / (rho R^2) = int C_s d(s/R) "
                            + ", ".join(f"s/R {a:g}: {b:.3f} (MLM {c:.3f}, CW {d:.3f})"
                                        for a, b, c, d in zip(at, ours, theory, campbell_weynberg_added_mass(at))))
        early = r["s_over_r"] <= 0.1
        peak = float(np.max(r["cs"][early])) if early.any() else float("nan")
        result.notes.append(f"{tag}: early peak C_s {peak:.2f} (von Karman pi = 3.14, Wagner 2 pi = 6.28); "
                            + ", ".join(f"s/R {a:.2f}: {b:.2f} (CW {campbell_weynberg(a):.2f}, "
                                        f"MLM {mlm_slamming_coefficient(a)[0]:.2f})" for a, b in zip(c, m)))
    result.data["runs"] = runs
    return result


# --- elastic ring, wet ---------------------------------------------------------------------------------

RING_R, RING_E, RING_NU, RING_RHO = 0.1, 2.0e6, 0.3975, 1000.0


def wet_ratio_theory(radius: float, thickness: float, n: int = 2, rho_s: float = RING_RHO,
                     rho_f: float = 1000.0, sides: int = 2) -> float:
    """omega_wet / omega_dry of a thin ring's mode n with water on ``sides`` sides (potential flow).

    ../shared/reference/README.md gives one side: [1 + rho_f R n / (rho_s h (n^2 + 1))]^(-1/2); the
    interior and the exterior potential each add rho_f R / n per unit length to the mode's
    radial mass, so water on both sides doubles the added term.
    """
    return (1.0 + sides * rho_f * radius * n / (rho_s * thickness * (n * n + 1))) ** -0.5


def _ring_in_its_mode(radius: float, thickness: float, rho: float, spacing: float, middle: float, speed: float):
    """SPH ring (mid-wall radius, wall in m) centred at (middle, middle) m with the n = 2 mode's velocity (m/s).

    Radial speed ``speed`` cos 2 theta and the hoop component that keeps the mode inextensional.
    Returns the particles and their n = 2 modal displacement (m): a function of their current positions,
    the mass-weighted cos 2 theta projection of the change of radius about the centre of mass.
    """
    from ..solid import ParticleSet
    centre = np.array([middle, middle])
    pos, vol = shapes.annulus(centre, radius - 0.5 * thickness, radius + 0.5 * thickness, spacing)
    particles = ParticleSet.from_positions(pos, vol, rho, spacing)
    rel = pos - centre
    theta = np.arctan2(rel[:, 1], rel[:, 0])
    radial = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    hoop = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    particles.velocities[:] = speed * (np.cos(2 * theta)[:, None] * radial - np.sin(2 * theta)[:, None] * hoop / 2)
    weight = particles.mass * np.cos(2 * theta)
    norm = np.sum(weight * np.cos(2 * theta))
    r0 = np.linalg.norm(rel, axis=1)

    def modal() -> float:
        now = particles.positions - particles.centre_of_mass()
        return float(np.sum(weight * (np.linalg.norm(now, axis=1) - r0)) / norm)

    return particles, modal


def _modal_history(clock, advance, t_end: float, modal_displacement) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and modal displacements (m) from rest at t = 0, calling ``advance()`` until clock.time >= t_end."""
    times, modal = [0.0], [0.0]
    while clock.time < t_end - 1e-12:
        advance()
        times.append(clock.time)
        modal.append(modal_displacement())
    return np.array(times), np.array(modal)


def _zero_crossings(t: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Times (s) where the sampled signal a(t) changes sign, linearly interpolated."""
    s = np.nonzero(a[:-1] * a[1:] < 0.0)[0]
    return t[s] - a[s] * (t[s + 1] - t[s]) / (a[s + 1] - a[s])


def ring_mode(thickness: float, layers: int, wet: bool, dx: float, periods: float, speed: float = 0.02) -> dict:
    """n = 2 ring (R = 0.1 m) started in its ovalling mode, dry (solid alone) or wet; its frequency (Hz)."""
    from ..coupling.bodies import Body
    from ..solid import Material, SPHSolid
    material = Material(RING_RHO, RING_E, RING_NU)
    spacing = thickness / layers
    length = 6.0 * RING_R
    particles, modal_displacement = _ring_in_its_mode(RING_R, thickness, RING_RHO, spacing, 0.5 * length, speed)
    solid = SPHSolid(particles, material)
    # in vacuo: thin-ring (Hoppe) estimate, plane strain, to size the run
    e_plane = RING_E / (1 - RING_NU ** 2)
    f_dry = math.sqrt(e_plane * thickness ** 3 / 12 * 36 / (RING_RHO * thickness * RING_R ** 4 * 5)) / (2 * math.pi)
    f_guess = f_dry * (wet_ratio_theory(RING_R, thickness) if wet else 1.0)
    model = None
    if wet:
        model = tank([length, length], dx, water_level=None, gravity=False)
        model.add_body(Body("ring", "elastic", particles, solid.h, solid=solid))
        model.initialise()
    sample = 1.0 / (f_guess * 100.0)

    def advance():
        if wet:
            target = model.time + sample
            while model.time < target - 1e-12:
                model.step(min(model.stable_dt(0.25, sample), target - model.time))
        else:
            solid.advance(sample)

    label = f"ring h = {thickness:g} m, {'wet' if wet else 'dry'}"
    progress(f"{label}: {periods:g} periods of about {1e3 / f_guess:.3g} ms"
             + (f" on {' x '.join(map(str, model.grid.cells[:2]))} cells" if wet else ""))
    t, a = _modal_history(model if wet else solid, advance, periods / f_guess, modal_displacement)
    progress(f"{label}: done")
    crossings = _zero_crossings(t, a)
    # started at zero displacement with the mode's velocity: it returns through zero every half period
    period = float(crossings[1]) if len(crossings) >= 2 else 2.0 * float(crossings[0]) if len(crossings) else math.nan
    return {"wet": wet, "t": t, "modal": a, "frequency": 1.0 / period, "particles": particles.n}


def plot_wet_ring(result: VerificationResult, path: str) -> None:
    """Modal displacement of the dry and the wet ring, time in units of the dry period."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    dry = result.data["dry"]
    for r in (dry, result.data["wet"]):
        ax.plot(r["t"] * dry["frequency"], r["modal"] / np.max(np.abs(r["modal"])),
                label=f"{'wet' if r['wet'] else 'in vacuo'}: {r['frequency']:.2f} Hz")
    ax.set_xlabel("t f_dry")
    ax.set_ylabel("n = 2 radial displacement (normalised)")
    ax.set_title(f"ring n = 2, wet / dry {result.metrics['frequency_ratio'].value:.3f} "
                 f"(theory {result.metrics['frequency_ratio'].reference:.3f})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@register("elastic-ring-wet", "elastic ring's n = 2 frequency in water vs in vacuo: the added-mass ratio",
          plot=plot_wet_ring)
def elastic_ring_wet(quick: bool) -> VerificationResult:
    """Wet over dry n = 2 frequency within 10 % of the potential-flow added-mass ratio (water both sides)."""
    result = VerificationResult("elastic-ring-wet")
    # quick: a thicker ring (h = R/5) needs fewer sub-steps per period; the full run is the thin ring
    # (h = R/10). Six particle layers keep phi_3 = 1 across the middle of the wall (the kernel reaches
    # 2.6 spacings): with three, water seeps through the wall's smeared edge and the ratio comes out
    # +10.4 % (measured). A whole period: the first half still carries the impulsive start of the water
    # (measured ratio 0.493 from the half period, 0.477 from the whole one).
    thickness, layers, dx, periods = (0.02, 6, 0.02 / 3, 1.15) if quick else (0.01, 6, 0.01 / 3, 1.15)
    dry = ring_mode(thickness, layers, False, dx, periods)
    wet = ring_mode(thickness, layers, True, dx, periods)
    theory = wet_ratio_theory(RING_R, thickness)
    result.metrics["frequency_ratio"] = Metric(wet["frequency"] / dry["frequency"], theory, 0.10, kind="rel")
    result.notes.append(f"h = {thickness} m, {layers} layers ({dry['particles']} particles), dx = {dx:.4g} m; "
                        f"dry {dry['frequency']:.3f} Hz, wet {wet['frequency']:.3f} Hz")
    result.data.update(dry=dry, wet=wet)
    return result


# --- the cylinder entry's ring, ringing in air ---------------------------------------------------------

#: cylinder-entry's PVC ring: mid-wall radius (m), wall (m), E (Pa), nu, rho (kg/m^3), SPH spacing (m)
PVC_RING = (0.0675, 0.015, 3.4e9, 0.38, 1700.0, 0.003)


def pvc_ring_mode(medium: str, steps_per_period: int, dx: float = 0.006, periods: float = 6.0,
                  f_guess: float = 594.0, body_gas_compressible: bool = True, fsi_pressure: str = "fluid") -> dict:
    """n = 2 ringing of cylinder-entry's ring, alone (medium "vacuum") or on a grid of "air" / "air-incompressible".

    Started from rest in the mode's shape of velocity (radial 0.05 m/s cos 2 theta); the fluid steps
    ``steps_per_period`` times per period of ``f_guess`` (Hz). Returns the frequency (Hz, from the zero
    crossings of the modal displacement) and the amplitude over the last two periods over the first two.
    ``body_gas_compressible``, ``fsi_pressure``: those of ``Numerics`` (the second as cylinder-entry sets it).
    """
    from ..coupling.bodies import Body
    from ..solid import Material, SPHSolid
    radius, thickness, e, nu, rho, spacing = PVC_RING
    length = 0.6
    particles, modal_displacement = _ring_in_its_mode(radius, thickness, rho, spacing, 0.5 * length, 0.05)
    solid = SPHSolid(particles, Material(rho, e, nu))
    model = None
    if medium != "vacuum":
        model = tank([length, length], dx, water_level=0.0, gravity=False, compressible=medium == "air",
                     numerics=Numerics(les=False, body_gas_compressible=body_gas_compressible,
                                       fsi_pressure=fsi_pressure))
        model.add_body(Body("ring", "elastic", particles, solid.h, solid=solid))
        model.initialise()
    dt = 1.0 / (f_guess * steps_per_period)
    advance = (lambda: model.step(dt)) if model is not None else (lambda: solid.advance(dt))
    label = f"PVC ring in {medium}, {steps_per_period} fluid steps a period"
    progress(f"{label}: {periods:g} periods")
    t, a = _modal_history(model if model is not None else solid, advance, periods / f_guess, modal_displacement)
    progress(f"{label}: done")
    crossings = _zero_crossings(t, a)
    frequency = (len(crossings) - 1) / (2.0 * (crossings[-1] - crossings[0])) if len(crossings) > 2 else math.nan
    two = max(1, int(round(len(a) * 2.0 / periods)))
    kept = float(np.max(np.abs(a[-two:])) / np.max(np.abs(a[:two])))
    return {"medium": medium, "steps_per_period": steps_per_period, "frequency_hz": float(frequency),
            "amplitude_kept": kept, "t": t, "modal": a}


@register("ring-in-air", "cylinder-entry's PVC ring ringing (n = 2) in air on the grid: in-vacuo frequency "
                         "and decay")
def ring_in_air(quick: bool) -> VerificationResult:
    """On the preset's grid, in air, the ring keeps its in-vacuo frequency (2 %) and 90 % of its in-vacuo decay.

    Air adds 0.25 % to the ring's modal mass, 0.13 % off its frequency (potential flow, both sides:
    ``wet_ratio_theory`` with rho_f = 1.2 kg/m^3), so the grid must leave the ringing as the SPH
    solid alone has it. The quick version runs the ring as cylinder-entry's quick preset does: its
    6 mm grid, compressible air with ``numerics.body_gas_compressible = false``, the fluid stepping
    32 times per period (the preset's 5e-5 s is 34 per period of 594 Hz).

    With M12 on the interpolated grid pressure (``numerics.fsi_pressure = "grid"``) the ring rings low:
    the projection's constraint inside the footprint, a pressure dipole across the wall, is an
    anti-stiffness (``coupling/grid_transfer.py``); cylinder-entry sets ``fsi_pressure = "fluid"``.
    Measured studies: docs/notes/ring-coupling.md.
    """
    result = VerificationResult("ring-in-air")
    radius, thickness, _, _, rho, _ = PVC_RING
    vacuum = pvc_ring_mode("vacuum", 32)
    # (medium, fluid steps per period, body_gas_compressible); the first is cylinder-entry's quick preset
    cases = [("air", 32, False)]
    if not quick:
        cases += [("air", 8, False), ("air", 8, True), ("air", 32, True), ("air-incompressible", 8, True),
                  ("air-incompressible", 32, True)]
    theory = wet_ratio_theory(radius, thickness, rho_s=rho, rho_f=1.2)
    for medium, per, footprint_compressible in cases:
        r = pvc_ring_mode(medium, per, f_guess=vacuum["frequency_hz"], body_gas_compressible=footprint_compressible)
        masked = medium == "air" and not footprint_compressible
        tag = f"{medium}_{per}" + ("_footprint_incompressible" if masked else "")
        result.metrics[f"{tag}_frequency_ratio"] = Metric(r["frequency_hz"] / vacuum["frequency_hz"], theory, 0.02,
                                                          kind="rel")
        result.metrics[f"{tag}_amplitude_kept"] = Metric(r["amplitude_kept"] / vacuum["amplitude_kept"], None, 0.9,
                                                         kind="min", note="decay over four periods against in vacuo")
        gas = " (body_gas_compressible = false)" if masked else ""
        result.notes.append(f"{medium}{gas}, {per} fluid steps per period: {r['frequency_hz']:.1f} Hz, amplitude kept "
                            f"{r['amplitude_kept']:.3f} (in vacuo {vacuum['frequency_hz']:.1f} Hz, "
                            f"{vacuum['amplitude_kept']:.3f})")
    return result
