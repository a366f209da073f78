"""How far the rigid wedge of ``wedge-slamming`` gets on a fine grid in a given wall time, and its time steps.

The ``wedge-slamming`` problem's wedge (half-breadth B = 0.1 m, driven into still water at 2.8 m/s
from one cell above it, the gas incompressible, ``hydroelastic.verification.wedge_slamming``) at
B/dx = 80, stepped at the problem's CFL until Wagner's contact half-width c reaches B or the wall
time runs out. Prints a line every 50 steps (time since the apex's contact, c / B, the step, wall
time) and at the end how far it got, the smallest and the median stable step and F / (rho V^3 t) over the
problem's window of c / B where it was reached.

Run: ``python validation/wedge_fine_grid.py`` (30 minutes on 2 cores by default; ``--cells 40
--wall 300`` for a shorter look).
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells", type=int, default=80, help="cells per half-breadth B/dx (default 80)")
    ap.add_argument("--deadrise", type=float, default=30.0, help="deadrise angle, degrees (default 30)")
    ap.add_argument("--wall", type=float, default=1800.0, help="wall-time limit, s (default 1800)")
    args = ap.parse_args()

    from hydroelastic.verification.coupling_setup import G
    from hydroelastic.verification.cylinder_slamming import SLAM_SPEED
    from hydroelastic.verification.wedge_slamming import (HALF_BREADTH, RHO, WINDOW, mlm_force_coefficient,
                                                          wagner_contact_rate, wedge_model)

    beta = math.radians(args.deadrise)
    model, body, t_contact, t_end = wedge_model(args.deadrise, args.cells)
    v, rate = SLAM_SPEED, wagner_contact_rate(beta)
    print(f"{args.deadrise:g} degrees, B/dx = {args.cells}: {' x '.join(map(str, model.grid.cells[:2]))} cells, "
          f"until c = B (t = {t_end:.4g} s) or {args.wall:g} s of wall time", flush=True)
    start = time.perf_counter()
    steps, c_over_b, coefficient = [], [], []
    while model.time < t_end - 1e-12 and time.perf_counter() - start < args.wall:
        stable = model.stable_dt(0.25, 1e-4)
        dt = min(stable, t_end - model.time)
        model.step(dt)
        steps.append(stable)  # the stable step, not the last one cut short to land on t_end
        since = model.time - t_contact
        c_over_b.append(rate * v * since / HALF_BREADTH)
        s = v * since
        force = body.fluid_force()[0][1] - RHO * G * max(s, 0.0) ** 2 / math.tan(beta)
        coefficient.append(force / (RHO * v ** 3 * since) if since > 0.0 else float("nan"))
        if model.step_count % 50 == 0:
            print(f"step {model.step_count}: t - t_contact = {since:.4g} s, c/B = {c_over_b[-1]:.3f}, "
                  f"dt = {dt:.3g} s, wall {time.perf_counter() - start:.0f} s", flush=True)
    steps, c_over_b, coefficient = np.array(steps), np.array(c_over_b), np.array(coefficient)
    smallest = int(np.argmin(steps))
    print(f"reached c/B = {c_over_b[-1]:.3f} (t - t_contact = {model.time - t_contact:.4g} s) in {model.step_count} "
          f"steps, {time.perf_counter() - start:.0f} s of wall time", flush=True)
    print(f"steps: smallest {steps[smallest]:.3g} s at c/B = {c_over_b[smallest]:.3f}, median {np.median(steps):.3g} s, "
          f"largest {steps.max():.3g} s", flush=True)
    inside = (c_over_b >= WINDOW[0]) & (c_over_b <= WINDOW[1])
    if inside.any():
        value = float(np.mean(coefficient[inside]))
        print(f"F / (rho V^3 t) over c/B {WINDOW[0]:g}-{min(WINDOW[1], c_over_b[-1]):.2f}: {value:.2f} "
              f"(modified Logvinovich {mlm_force_coefficient(beta):.2f})", flush=True)


if __name__ == "__main__":
    main()
