"""How the slamming cylinder's force depends on the set-up: tank size, time step, the body's density.

The ``cylinder-slamming`` problem's run (``hydroelastic.verification.cylinder_slamming.slam``: a rigid
cylinder, D = 0.1 m, driven into still water at 2.8 m/s from one cell above it, the gas
incompressible) at R/dx = 20 to s/R = 0.42, varied one thing at a time from the problem's own
set-up (``SLAM_TANK``: 12 R deep, 24 R wide; 1000 kg/m^3; CFL 0.25):

* the tank, width x depth: 6 R x 3 R, 12 R x 6 R (the problem's tank until 2026-12-20),
  24 R x 6 R, 24 R x 12 R (the problem's), 48 R x 12 R;
* the time step: CFL 0.1;
* the body's density, which its smoothed footprint carries on the grid: 300 and 3000 kg/m^3,
  each at CFL 0.25 and 0.1.

Written to ``validation/results/slamming/``: ``study.csv`` (C_s in cell-wide bins of s/R for each
run, beside Campbell & Weynberg's curve), ``study.png`` (the curves).
Run: ``python validation/slamming_study.py`` (about 15 minutes on 2 cores; ``--quick``: R/dx = 10).
"""
from __future__ import annotations

import argparse
import csv
import pathlib
import time

import numpy as np

OUT = pathlib.Path(__file__).resolve().parent / "results" / "slamming"
R = 0.05  # m, the cylinder's radius


def variants() -> list[tuple[str, dict]]:
    """(label, keyword arguments of ``slam``) for each run of the study."""
    from hydroelastic.verification.cylinder_slamming import SLAM_TANK
    depth, width, height = SLAM_TANK

    def tank(w: float, d: float) -> tuple[float, float, float]:
        # the gap above the body stays the problem's: height - depth
        return (d * R, w * R, d * R + height - depth)

    runs = [(f"tank {w} R x {d} R", {"tank_size": tank(w, d)}) for w, d in ((6, 3), (12, 6), (24, 6), (48, 12))]
    runs.insert(3, ("tank 24 R x 12 R (the problem's)", {}))
    runs.append(("CFL 0.1", {"cfl": 0.1}))
    for rho in (300.0, 3000.0):
        runs.append((f"body {rho:g} kg/m^3", {"density": rho}))
        runs.append((f"body {rho:g} kg/m^3, CFL 0.1", {"density": rho, "cfl": 0.1}))
    return runs


def main() -> None:
    """Run every variant, write study.csv and study.png, print the table."""
    from hydroelastic.post.plotting import pyplot
    from hydroelastic.verification.cylinder_slamming import _cell_bins, binned, plot_slamming_references, slam
    from hydroelastic.verification.coupling_setup import campbell_weynberg

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="R/dx = 10 instead of 20")
    args = parser.parse_args()
    cells = 10 if args.quick else 20
    OUT.mkdir(parents=True, exist_ok=True)
    edges = _cell_bins(cells, 0.0, 0.42)
    table = []
    for label, kw in variants():
        start = time.perf_counter()
        r = slam(cells, compressible=False, s_end=0.42, **kw)
        c, m = binned(r["s_over_r"], r["cs"], edges)
        table.append((label, c, m))
        late = np.interp([0.28, 0.33], c, m)
        print(f"{label:<36} {r['steps']:5d} steps {time.perf_counter() - start:6.0f} s   "
              f"C_s at s/R 0.28 / 0.33: {late[0]:.2f} / {late[1]:.2f}", flush=True)
    with open(OUT / "study.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["run", *[f"s/R {x:.3f}" for x in table[0][1]]])
        w.writerow(["Campbell & Weynberg", *[f"{x:.4f}" for x in campbell_weynberg(table[0][1])]])
        for label, _, m in table:
            w.writerow([label, *[f"{x:.4f}" for x in m]])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 5))
    for k, (label, c, m) in enumerate(table):
        ax.plot(c, m, marker="o", ms=3, lw=1, color=f"C{k % 10}", ls="-" if k < 10 else "--", label=label)
    plot_slamming_references(ax, 0.42)
    ax.set_xlabel("penetration s / R")
    ax.set_ylabel("C_s = F / (rho R V^2), cell-wide bins")
    ax.set_title(f"slamming cylinder, R/dx = {cells}, incompressible gas: the set-up varied")
    ax.set_ylim(0, 4.5)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(OUT / "study.png", dpi=110)
    plt.close(fig)
    print(f"wrote {OUT / 'study.csv'} and {OUT / 'study.png'}")


if __name__ == "__main__":
    main()
