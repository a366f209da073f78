"""Verification of the slamming force on a rigid 2D wedge driven into still water at constant speed.

A wedge of deadrise beta and half-breadth B = 0.1 m (the cylinder problem's scale) goes down at
V = 2.8 m/s from one cell above the surface of the cylinder problem's tank (``SLAM_TANK``, gas
incompressible). Until the spray roots reach the knuckles the flow is self-similar, so the force
grows linearly in time and F / (rho V^3 t) is a constant of the deadrise alone (t from the
geometric apex's contact; buoyancy removed). Closed forms (``shared/reference/README.md``, "Wedge,
Wagner flat-plate theory"; Wagner's contact c = pi V t / (2 tan beta)):

* von Karman (1929), the momentum of the flat plate of the undisturbed water line
  (c = V t / tan beta): F / (rho V^3 t) = pi / tan^2 beta, a lower bound;
* Wagner (1932): F / (rho V^3 t) = pi^3 / (4 tan^2 beta), an upper bound (the reference list:
  23.25 at 30 degrees);
* the modified Logvinovich model (Korobkin 2004, the 2D theory the cylinder problem compares with,
  ``coupling_setup.mlm_pressure``): Wagner's potential with the full Bernoulli pressure,

      p / (rho V^2) = K / sqrt(1 - xi^2) - cos^2(beta) xi^2 / (2 (1 - xi^2)) - 1/2,   xi = x / c,
      K = pi / (2 tan beta),

  integrated over |xi| < xi_0, where p first falls to zero at the jet root:
  F / (rho V^3 t) = 2 K int_0^xi_0 p d xi (:func:`mlm_force_coefficient`; 42.87 / 15.09 / 4.20 at
  20 / 30 / 45 degrees, 0.73 / 0.65 / 0.54 of Wagner's).

Metrics, per run: the mean of F / (rho V^3 t) while Wagner's c / B is 0.3-0.8 (the force has grown
over several cells; the spray has not reached the knuckle), between von Karman's and Wagner's
bounds; on the finest grid also its deviation from the modified Logvinovich model, held to the 25 %
that the cylinder problem applies to its 2D-theory comparison. Quick: 30 degrees at B / dx = 20;
full: 20, 30 and 45 degrees at B / dx = 20 and 40.

Why this problem: the cylinder's target (issue 5) is Campbell & Weynberg's fit to experiments, and
2D theory lies 22-37 % above it at s/R = 0.1-0.25. The wedge has no empirical curve in between: it
shows whether the solver reproduces 2D slamming theory on its own. Measured studies (the full
version by deadrise angle and grid): docs/notes/wedge-slamming.md.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import integrate, optimize

from ..post.plotting import pyplot
from ..solid import shapes
from .base import Metric, VerificationResult, progress, register
from .cylinder_slamming import DRIVEN_SPACING, SLAM_SPEED, SLAM_TANK, driven_body, driven_forces
from .coupling_setup import G

HALF_BREADTH = 0.1   # m, B: the wedge's half-breadth at the knuckles
WINDOW = (0.3, 0.8)  # Wagner's c / B over which F / (rho V^3 t) is averaged
#: the 2D-theory band, as the cylinder problem applies it to the modified Logvinovich model (issue 5's 25 %)
MLM_TOLERANCE = 0.25
RHO = 1000.0         # kg/m^3, the tank's water


def wagner_contact_rate(beta: float) -> float:
    """Wagner's c / (V t) = pi / (2 tan beta) for a wedge of deadrise beta (rad) at constant speed."""
    return math.pi / (2.0 * math.tan(beta))


def wagner_force_coefficient(beta: float) -> float:
    """Wagner's F / (rho V^3 t) = pi^3 / (4 tan^2 beta) of a wedge (deadrise beta in rad), an upper bound."""
    return math.pi ** 3 / (4.0 * math.tan(beta) ** 2)


def von_karman_force_coefficient(beta: float) -> float:
    """Von Karman's F / (rho V^3 t) = pi / tan^2 beta of a wedge (deadrise beta in rad), a lower bound."""
    return math.pi / math.tan(beta) ** 2


def mlm_force_coefficient(beta: float) -> float:
    """F / (rho V^3 t) of a wedge (deadrise beta in rad) at constant speed by the modified Logvinovich model."""
    k, cos2 = wagner_contact_rate(beta), math.cos(beta) ** 2

    def p(xi):
        return k / math.sqrt(1.0 - xi * xi) - cos2 * xi * xi / (2.0 * (1.0 - xi * xi)) - 0.5

    xi0 = optimize.brentq(p, 0.0, 1.0 - 1e-12, xtol=1e-14)
    # xi = sin(theta) takes the inverse square root at xi -> 1 out of the integrand
    value = integrate.quad(lambda th: p(math.sin(th)) * math.cos(th), 0.0, math.asin(xi0), limit=200)[0]
    return 2.0 * k * value


def wedge_model(deadrise_deg: float, cells_per_half_breadth: int, compressible: bool = False):
    """(model, body, t_contact, t_end): the wedge one cell above still water, driven down at 2.8 m/s.

    t_contact (s): when its apex reaches the surface; t_end (s): when Wagner's c reaches B.
    """
    beta = math.radians(deadrise_deg)
    dx = HALF_BREADTH / cells_per_half_breadth
    depth, width, _ = SLAM_TANK
    x0, apex = 0.5 * width, depth + dx
    knuckle = apex + HALF_BREADTH * math.tan(beta)
    top = knuckle + 0.3 * HALF_BREADTH
    outline = [(x0, apex), (x0 + HALF_BREADTH, knuckle), (x0 + HALF_BREADTH, top), (x0 - HALF_BREADTH, top),
               (x0 - HALF_BREADTH, knuckle)]
    pos, vol = shapes.polygon(outline, DRIVEN_SPACING * dx)
    model, body = driven_body("wedge", pos, vol, dx, compressible=compressible)
    t_contact = dx / SLAM_SPEED
    return model, body, t_contact, t_contact + HALF_BREADTH / (wagner_contact_rate(beta) * SLAM_SPEED)


def wedge_entry(deadrise_deg: float, cells_per_half_breadth: int, compressible: bool = False) -> dict:
    """Rigid wedge driven down at 2.8 m/s from one cell above still water until Wagner's c reaches B.

    Returns the time since the apex's contact (s), Wagner's c / B and F / (rho V^3 t) (buoyancy removed).
    """
    beta = math.radians(deadrise_deg)
    model, body, t_contact, t_end = wedge_model(deadrise_deg, cells_per_half_breadth, compressible)
    v, rate = SLAM_SPEED, wagner_contact_rate(beta)
    label = f"{deadrise_deg:g} degrees, B/dx = {cells_per_half_breadth}"
    progress(f"{label}: {' x '.join(map(str, model.grid.cells[:2]))} cells, until c = B")
    t, coefficient = [], []
    for force in driven_forces(model, body, t_end):
        since = model.time - t_contact
        s = v * since   # the apex's depth below the undisturbed surface
        f = force - RHO * G * max(s, 0.0) ** 2 / math.tan(beta)
        t.append(since)
        coefficient.append(f / (RHO * v ** 3 * since) if since > 0.0 else float("nan"))
    progress(f"{label}: done, {model.step_count} steps")
    t = np.array(t)
    return {"deadrise": deadrise_deg, "cells": cells_per_half_breadth, "compressible": compressible, "t": t,
            "c_over_b": rate * v * t / HALF_BREADTH, "coefficient": np.array(coefficient),
            "steps": model.step_count}


def window_mean(run: dict) -> float:
    """Mean of F / (rho V^3 t) over WINDOW in Wagner's c / B."""
    inside = (run["c_over_b"] >= WINDOW[0]) & (run["c_over_b"] <= WINDOW[1])
    return float(np.mean(run["coefficient"][inside]))


def plot_wedge(result: VerificationResult, path: str) -> None:
    """F / (rho V^3 t) over Wagner's, against c / B, for each run, with von Karman and the MLM."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    angles = sorted({r["deadrise"] for r in result.data["runs"]})
    for k, beta in enumerate(angles):
        wagner = wagner_force_coefficient(math.radians(beta))
        for r in (r for r in result.data["runs"] if r["deadrise"] == beta):
            fine = r["cells"] == max(q["cells"] for q in result.data["runs"] if q["deadrise"] == beta)
            ax.plot(r["c_over_b"], r["coefficient"] / wagner, "-" if fine else ":", color=f"C{k}", lw=1.0,
                    label=f"{beta:g} degrees, B/dx = {r['cells']}")
        ax.axhline(mlm_force_coefficient(math.radians(beta)) / wagner, color=f"C{k}", ls="--", lw=1.2,
                   label=f"{beta:g} degrees: modified Logvinovich")
    ax.axhline(4.0 / math.pi ** 2, color="k", ls=":", lw=1.2, label="von Karman (all deadrise angles)")
    ax.axvspan(*WINDOW, color="g", alpha=0.06)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.4)
    ax.set_xlabel("Wagner's wetted half-width c / B")
    ax.set_ylabel("F / (rho V^3 t), over Wagner's pi^3 / (4 tan^2 beta)")
    ax.set_title("rigid wedge entering at 2.8 m/s (buoyancy removed)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@register("wedge-slamming", "rigid 2D wedge (B = 0.1 m) at 2.8 m/s into still water: F / (rho V^3 t) "
                            "against von Karman, Wagner and 2D theory", plot=plot_wedge)
def wedge_slamming(quick: bool) -> VerificationResult:
    """F / (rho V^3 t) between von Karman's and Wagner's bounds; on the finest grid within 25 % of the MLM."""
    result = VerificationResult("wedge-slamming")
    plan = [(30.0, (20,))] if quick else [(20.0, (20, 40)), (30.0, (20, 40)), (45.0, (20, 40))]
    runs = []
    for deadrise, resolutions in plan:
        beta = math.radians(deadrise)
        low, high = von_karman_force_coefficient(beta), wagner_force_coefficient(beta)
        mlm = mlm_force_coefficient(beta)
        for cells in resolutions:
            run = wedge_entry(deadrise, cells)
            runs.append(run)
            value = window_mean(run)
            tag = f"{deadrise:g}deg_{cells}"
            result.metrics[f"{tag}_force_coefficient"] = Metric(
                value, mlm, (low, high), kind="range",
                note=f"F / (rho V^3 t), c/B {WINDOW[0]:g}-{WINDOW[1]:g}, between von Karman and Wagner")
            result.notes.append(f"{tag}: F / (rho V^3 t) = {value:.2f} (von Karman {low:.2f}, MLM {mlm:.2f}, "
                                f"Wagner {high:.2f}); {value / mlm - 1.0:+.1%} against the MLM, {run['steps']} steps")
        # the last resolution is the finest: its value is the one left from the loop
        result.metrics[f"{deadrise:g}deg_{resolutions[-1]}_mlm_deviation"] = Metric(
            abs(value / mlm - 1.0), None, MLM_TOLERANCE, kind="max",
            note="against the modified Logvinovich model (2D theory)")
    result.data["runs"] = runs
    return result
