#!/usr/bin/env python
"""Pressure-solve benchmark (docs/method.md M5): MGPCG against the PyAMG peer baseline at 1000:1.

The problem is the dam-break-like tank: water (1000 kg/m^3) fills the bottom 40 % of a closed
0.4 m x 0.3 m box (0.3 m cube in 3D) under air (1 kg/m^3), with a few water drops in the air.
Face coefficients are beta = 2 / (rho_a + rho_b) (M5); all walls are neumann (the singular
closed-box system, the one the fluid step solves when the gas is incompressible), and the
right-hand side is random (every wavelength present), solved to rtol 1e-8.

Each timing includes the set-up (hierarchy or AMG build: the matrix changes every time step) and
is the median of ``--repeat`` calls after one warm-up call (JIT compilation, caches).

    python benchmarks/bench_pressure.py --repeat 5 --json bench_pressure.json
    python benchmarks/bench_pressure.py --smoke --json out.json   # 40 x 30, 80 x 60, 16^3 (for the tests)

``--smoke`` runs the same code on tiny grids (MGPCG and PyAMG on 40 x 30 and 80 x 60, MGPCG on
16^3), one timed call each and one try whatever the machine's load: it checks that the script works;
its numbers mean nothing and the 400 x 300 target is not judged (null in the summary).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import CpuMonitor, least_disturbed  # noqa: E402

RATIO = 1000.0
TARGET_400x300_S = 0.1    # s, MGPCG on 400x300 including set-up
TARGET_SCALING = 5.0      # 800x600 / 400x300 time for 4x the cells


def tank_density(cells, lengths, seed=7, drops=5):
    """Cell densities (kg/m^3): water in the bottom 40 %, ``drops`` water drops above, air elsewhere."""
    axes = [(np.arange(n) + 0.5) * (L / n) for n, L in zip(cells, lengths)]
    X = np.meshgrid(*axes, indexing="ij")
    up = X[-1]
    rho = np.ones(cells)
    rho[up < 0.4 * lengths[-1]] = RATIO
    rng = np.random.default_rng(seed)
    for _ in range(drops):
        low = [0.1 * L for L in lengths[:-1]] + [0.55 * lengths[-1]]
        high = [0.9 * L for L in lengths[:-1]] + [0.85 * lengths[-1]]
        centre = rng.uniform(low, high)
        radius = rng.uniform(0.03, 0.08) * lengths[0]
        rho[sum((X[a] - centre[a]) ** 2 for a in range(len(cells))) < radius**2] = RATIO
    return rho if len(cells) == 3 else rho[:, :, None]


def face_betas(rho):
    """beta = 2 / (rho_a + rho_b) on the faces; wall faces take their cell's 1/rho (m^3/kg)."""
    threed = rho.shape[2] > 1
    out = []
    for axis in range(3 if threed else 2):
        pad = np.concatenate([np.take(rho, [0], axis=axis), rho, np.take(rho, [-1], axis=axis)], axis=axis)
        n = pad.shape[axis]
        out.append(2.0 / (np.take(pad, np.arange(n - 1), axis=axis) + np.take(pad, np.arange(1, n), axis=axis)))
    return out + ([] if threed else [None])


def problem(cells):
    """(beta_x, beta_y, beta_z, b, dx, bc) of the tank on ``cells`` (2 or 3 counts)."""
    lengths = (0.4, 0.3) if len(cells) == 2 else (0.3, 0.3, 0.3)
    rho = tank_density(cells, lengths)
    bx, by, bz = face_betas(rho)
    b = np.random.default_rng(1).standard_normal(rho.shape)
    bc = (("neumann", "neumann"),) * len(cells)
    return bx, by, bz, b, lengths[0] / cells[0], bc


def measure(name, cells, repeat, rtol, max_foreign=0.1, tries=3):
    """Median wall time (s) of ``solve`` including set-up, after one warm-up call.

    When other processes took more than ``max_foreign`` of the machine's CPU during the timed
    calls, the measurement is repeated (up to ``tries`` times) and the least disturbed one is kept.
    """
    from hydroelastic.fluid.poisson import make_solver

    bx, by, bz, b, dx, bc = problem(cells)
    solver = make_solver(name)
    solver.solve(bx, by, bz, b, dx, bc, rtol=rtol)  # warm-up: JIT, buffers, imports
    return least_disturbed(lambda: _timed(solver, name, cells, (bx, by, bz, b, dx, bc), repeat, rtol),
                           tries, max_foreign)


def _timed(solver, name, cells, problem_args, repeat, rtol):
    bx, by, bz, b, dx, bc = problem_args
    walls, setups, solves, info = [], [], [], None
    monitor = CpuMonitor()
    for _ in range(repeat):
        t0 = time.perf_counter()
        info = solver.solve(bx, by, bz, b, dx, bc, rtol=rtol)
        walls.append(time.perf_counter() - t0)
        setups.append(info.setup_seconds)
        solves.append(info.solve_seconds)
    return {
        "solver": name, "cells": list(cells), "n": int(np.prod(cells)), "iterations": info.iterations,
        "residual": info.residual, "converged": info.converged,
        "seconds": statistics.median(walls), "seconds_min": min(walls), "seconds_max": max(walls),
        "setup_seconds": statistics.median(setups), "solve_seconds": statistics.median(solves),
        "repeat": repeat, "foreign_cpu_share": monitor.foreign_share(),
    }


def _pct(x):
    return "?" if x is None else f"{100 * x:.0f}%"


def machine():
    """Where the numbers come from."""
    import numba
    import pyamg
    import scipy
    return {
        "date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
        "numba_threads": numba.get_num_threads(), "python": sys.version.split()[0],
        "numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
        "pyamg": pyamg.__version__, "load_average_at_start": list(os.getloadavg()),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--repeat", type=int, default=5, help="timed calls per case after the warm-up (median)")
    ap.add_argument("--rtol", type=float, default=1e-8, help="relative residual tolerance")
    ap.add_argument("--json", metavar="PATH", help="write the results as JSON here")
    ap.add_argument("--no-3d", action="store_true", help="skip the 128^3 MGPCG case")
    ap.add_argument("--pyamg-3d", action="store_true", help="also run PyAMG on 128^3 (slow)")
    ap.add_argument("--max-foreign", type=float, default=0.1,
                    help="retry a case (3 tries) when other processes used more than this CPU share")
    ap.add_argument("--smoke", action="store_true",
                    help="40 x 30, 80 x 60 and 16^3, one timed call, one try (for the tests)")
    args = ap.parse_args(argv)
    mf = args.max_foreign
    if args.smoke:
        small, large, cube, repeat, tries = (40, 30), (80, 60), (16, 16, 16), 1, 1
    else:
        small, large, cube, repeat, tries = (400, 300), (800, 600), (128, 128, 128), args.repeat, 3
    sa, la = f"{small[0]}x{small[1]}", f"{large[0]}x{large[1]}"

    info = machine()
    info["smoke"] = args.smoke
    rows = []
    for name in ("mgpcg", "pyamg"):
        for cells in (small, large):
            rows.append(measure(name, cells, repeat, args.rtol, mf, tries))
            print(f"  {name:6s} {cells} done", file=sys.stderr, flush=True)
    if not args.no_3d:
        rows.append(measure("mgpcg", cube, max(1, min(repeat, 3)), args.rtol, mf, tries))
        if args.pyamg_3d:
            rows.append(measure("pyamg", cube, 1, args.rtol, mf, tries))

    def t(name, cells):
        return next(r["seconds"] for r in rows if r["solver"] == name and tuple(r["cells"]) == cells)

    summary = {}
    for name in ("mgpcg", "pyamg"):
        summary[f"{name}_scaling_{la}_over_{sa}"] = t(name, large) / t(name, small)
    for cells in (small, large):
        summary[f"pyamg_over_mgpcg_{cells[0]}x{cells[1]}"] = t("pyamg", cells) / t("mgpcg", cells)
    summary[f"mgpcg_{sa}_seconds"] = t("mgpcg", small)
    summary["target_400x300_seconds"] = TARGET_400x300_S
    summary["target_scaling"] = TARGET_SCALING
    # the targets are for 400 x 300 and 800 x 600: the smoke grids are not judged
    summary["meets_400x300_target"] = None if args.smoke else summary[f"mgpcg_{sa}_seconds"] <= TARGET_400x300_S
    summary["meets_scaling_target"] = None if args.smoke else summary[f"mgpcg_scaling_{la}_over_{sa}"] <= TARGET_SCALING

    print(f"\nPressure solve, 1000:1 closed tank, rtol {args.rtol:g}, median of {repeat} "
          f"(set-up included); {info['numba_threads']} threads, load {info['load_average_at_start'][0]:.2f}")
    print(f"{'solver':8s} {'cells':>14s} {'iter':>5s} {'total s':>9s} {'setup s':>9s} {'solve s':>9s} "
          f"{'Mcell/s':>8s} {'residual':>9s} {'others':>6s}")
    for r in rows:
        cells = "x".join(str(c) for c in r["cells"])
        print(f"{r['solver']:8s} {cells:>14s} {r['iterations']:5d} {r['seconds']:9.4f} {r['setup_seconds']:9.4f} "
              f"{r['solve_seconds']:9.4f} {r['n'] / r['seconds'] / 1e6:8.2f} {r['residual']:9.2e} "
              f"{_pct(r['foreign_cpu_share']):>6s}")
    print("others: CPU share used by other processes during the timed calls (0 % = alone)\n")
    for name in ("mgpcg", "pyamg"):
        print(f"{name}: {la} / {sa} = {summary[f'{name}_scaling_{la}_over_{sa}']:.2f}x "
              f"(target <= {TARGET_SCALING:g}x for 4x the cells)")
    for cells in (small, large):
        print(f"pyamg / mgpcg at {cells[0]}x{cells[1]} = {summary[f'pyamg_over_mgpcg_{cells[0]}x{cells[1]}']:.2f}x")
    if args.smoke:
        print(f"mgpcg {sa}: {summary[f'mgpcg_{sa}_seconds']:.4f} s (--smoke: the targets are not judged)")
    else:
        ok = "meets" if summary["meets_400x300_target"] else "MISSES"
        print(f"mgpcg {sa}: {summary[f'mgpcg_{sa}_seconds']:.4f} s ({ok} the {TARGET_400x300_S:g} s target)")

    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"benchmark": "pressure", "machine": info, "rtol": args.rtol, "results": rows,
                       "summary": summary}, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
