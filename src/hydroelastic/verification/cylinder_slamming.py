"""Verification of the coupling under impact: a rigid cylinder slamming into still water (docs/method.md M4, M12).

- ``cylinder-slamming``: a rigid circular cylinder (D = 0.1 m) driven into still water at a
  constant 2.8 m/s; the slamming coefficient C_s = F / (rho R V^2) (buoyancy removed)
  against the penetration s follows Campbell & Weynberg (1980, DNV-RP-C205) within 25 % for
  0.1 <= s/R <= 0.4 and falls with s; the early peak is reported beside von Karman (pi)
  and Wagner (2 pi).

Cylinder slamming, what the metrics hold and why. Campbell & Weynberg's curve is a fit to
experiments; 2D theory, the modified Logvinovich model (Korobkin 2004;
``coupling_setup.mlm_slamming_coefficient``: Wagner's wetted width, the full Bernoulli pressure), lies
22-37 % above it at s/R = 0.1-0.25, so a 2D solver that reproduced the theory would miss the issue's
25 % band there. The run is therefore also held to the model, over 0.1 <= s/R <= 0.25
(``*_mlm_max_deviation``; the model holds until Wagner's contact point nears the equator at s/R =
0.36), and its added mass, the integral of C_s over s/R (von Karman: F = V^2 dm_a/ds at constant
speed), to the model's at s/R = 0.3 (``*_added_mass_mlm_deviation``, ADDED_MASS_TOLERANCE). The
quick version runs R/dx = 20 with the gas compressible (the library's default gas), the full one R/dx
= 20 and 40, each with the gas compressible and incompressible.

Measured studies: docs/notes/cylinder-slamming.md (the slamming runs, the gas, the set-up).
"""
from __future__ import annotations

import math

import numpy as np

from ..post.plotting import pyplot
from ..solid import shapes
from .base import Metric, VerificationResult, progress, register
from .coupling_setup import (G, added_mass_of_series, campbell_weynberg, campbell_weynberg_added_mass, mlm_added_mass,
                             mlm_slamming_coefficient, prescribed_body, segment_area, tank)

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
        runs = [slam(20, True, s_end=0.42)]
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
