"""Verification of the two-way coupling at rest and afloat (docs/method.md steps 2, 4, 6-8; M2, M4, M12).

- ``buoyancy``: a rigid body held at rest, submerged in still water: the net M12 force equals
  the buoyancy rho g V (Archimedes) within 1 % in 2D and 3D, and equals the surface integral
  of the grid pressure, - integral P n dS, within 1 %.
- ``floating-box``: a free box of density 500 kg/m^3 released in water settles at the
  Archimedes draft T = (rho_b / rho_w) H within 2 % (2D; 3D in the full version).

The slamming cylinder is in :mod:`.cylinder_slamming`, the rings in water and air in
:mod:`.ring_coupling`. Measured studies: docs/notes/buoyancy-and-floating-box.md.
"""
from __future__ import annotations

import math

import numpy as np

from ..coupling.fsi import surface_pressure_force
from ..coupling.grid_transfer import pressure_at_points
from ..post.plotting import pyplot
from ..solid import shapes
from .base import Metric, VerificationResult, register
from .coupling_setup import G, rigid_body, tank

# --- buoyancy ------------------------------------------------------------------------------------


def held_body_forces(dimension: int, cells_across: int, steps: int, aspect: int = 1) -> dict:
    """A held rigid disk (2D) or sphere (3D) of radius 0.25 L / 2 submerged in a tank of side L: forces (N or N/m).

    ``cells_across`` counts the cells up the vertical axis; ``aspect``: the horizontal cells are
    that many times as wide (box cells; 1: cubes). The body's particle spacing follows the
    smallest side.
    """
    length = 0.4 if dimension == 2 else 0.3
    dx = length / cells_across
    radius = 0.05 if dimension == 2 else 0.08
    centre = [0.5 * length] * (dimension - 1) + [0.4 * length]
    sizes = dx if aspect == 1 else [aspect * dx] * (dimension - 1) + [dx]
    model = tank([length] * dimension, sizes, water_level=0.8 * length)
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
