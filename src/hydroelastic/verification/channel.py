"""Verification of the open boundaries: developing 2D channel flow from a uniform inflow to an outflow."""
from __future__ import annotations

import numpy as np

from ..fluid.phases import PhaseProperties
from ..grid.boundary import BoundaryConditions, Inflow, Outflow, Wall
from ..grid.staggered import FACES, StaggeredGrid
from ..model import Model, Numerics
from ..post.plotting import pyplot
from .base import Metric, VerificationResult, register

HEIGHT = 1.0     # m, channel height H
LENGTH = 6.0     # m, 6 H: the profile is developed after ~0.05 Re H = 1 H (Re = 20)
SPEED = 1.0      # m/s, uniform inflow U
REYNOLDS = 20.0  # U H / nu


def channel_model(n: int) -> Model:
    """Channel H x 6H (m), uniform inflow U(t) ramped over 1 s on x_low, outflow at 0 Pa on x_high."""
    grid = StaggeredGrid((int(LENGTH / HEIGHT) * n, n, 1), HEIGHT / n, dimension=2)
    wall = Wall(slip=False)
    # a ramp in time exercises the time-dependent inflow and starts the flow without a pressure shock
    inflow = Inflow(velocity=lambda t: (SPEED * min(t / 1.0, 1.0), 0.0, 0.0))
    bcs = BoundaryConditions(((inflow, Outflow(0.0)), (wall, wall), (wall, wall)))
    fluid = PhaseProperties(1.0, SPEED * HEIGHT / REYNOLDS)
    model = Model(grid, bcs, fluid, fluid, numerics=Numerics(les=False))
    model.phi_liquid[grid.interior()] = 1.0
    model.initialise()
    return model


def _outlet_profile(model: Model, x: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre heights y (m) and the x velocity (m/s) on the x-face column nearest to x."""
    g = model.grid
    i = g.halo[0] + int(round(x / g.dx))
    y = (np.arange(g.cells[1]) + 0.5) * g.dx
    return y, model.velocity[0][i, g.halo[1]:g.halo[1] + g.cells[1], 0].copy()


def plot_channel(result: VerificationResult, path: str) -> None:
    """Developed profile u(y) against the Poiseuille parabola."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 4))
    for run in result.data["runs"]:
        ax.plot(run["u"], run["y"], "o-", ms=3, label=f"hydroelastic, {run['n']} cells across, x = {run['x']:.1f} m")
    y = np.linspace(0, HEIGHT, 101)
    ax.plot(6 * SPEED * y * (HEIGHT - y) / HEIGHT ** 2, y, "k--", label="Poiseuille 6 U y (H - y) / H^2")
    ax.set_xlabel("u (m/s)"); ax.set_ylabel("y (m)"); ax.grid(alpha=0.3); ax.legend(fontsize=7)
    ax.set_title(f"channel, uniform inflow to outflow, Re {REYNOLDS:.0f}")
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("channel-flow", "uniform inflow develops into Poiseuille flow before the outflow (open boundaries)",
          plot=plot_channel)
def channel_flow(quick: bool) -> VerificationResult:
    """Steady developed profile against 6 U y (H - y) / H^2; outflow flux equals inflow flux."""
    result = VerificationResult("channel-flow")
    for n in ([8, 16] if quick else [16, 32]):
        model = channel_model(n)
        g = model.grid
        t_end = 12.0  # s: two flow-through times, and 0.6 viscous times H^2 / nu
        while model.time < t_end - 1e-12:
            model.step(min(model.stable_dt(0.25, 0.05), t_end - model.time))
        x = 0.75 * LENGTH
        y, u = _outlet_profile(model, x)
        exact = 6 * SPEED * y * (HEIGHT - y) / HEIGHT ** 2
        dev = float(np.max(np.abs(u - exact))) / SPEED
        i_out = g.halo[0] + g.cells[0]
        flux_out = float(np.sum(model.velocity[0][i_out, g.halo[1]:g.halo[1] + g.cells[1], 0])) * g.dx
        tag = f"{n}_cells"
        # second-order wall treatment: the profile error is ~ (dx/H)^2; 16 cells give < 1 %
        tol = 0.04 if n == 8 else 0.015 if n == 16 else 0.005
        result.metrics[f"{tag}_profile_max_deviation"] = Metric(dev, 0.0, tol, kind="max", unit="U")
        # mass: what the inflow brings in leaves through the outflow (exact up to the solver tolerance)
        result.metrics[f"{tag}_outflow_flux_rel_error"] = Metric(abs(flux_out - SPEED * HEIGHT) / (SPEED * HEIGHT),
                                                                 0.0, 1e-6, kind="max")
        result.notes.append(f"{n} cells across: centreline u = {np.max(u):.4f} m/s (exact 1.5), "
                            f"{model.step_count} steps")
        result.data.setdefault("runs", []).append({"n": n, "x": x, "y": y, "u": u})
    return result
