#!/usr/bin/env python
"""Full fluid-step benchmark: cell updates per second of ``Model.step`` and its phase split.

The model is the built-in ``dam-break`` case (water column in a closed air-filled tank, water 1000
and air 1.2 kg/m^3, compressible air, LES) resized so that the grid is exactly 400 x 300 (2D, domain
0.4 m x 0.3 m, dx = 1 mm) or 128^3 (3D, domain 0.128 m cube, dx = 1 mm).  The water column keeps
the dam-break proportions: width a = L/6 and height 2a (L the tank length), across the whole
tank in y in 3D, against the x-low wall.  The case dict is edited inline and validated like a
case file, then built with ``build_model``.

``model.initialise()``, two warm-up steps (JIT compilation), then ``--steps`` timed steps of
``model.step(dt)`` with ``dt = model.stable_dt(0.25, 1e-3)``.  The phases are timed by wrapping the
model's own ``advect`` / ``non_advection`` / ``project`` methods on the instance, so the split comes
from the very steps that are timed; "other" is the rest (halos, phase update M1, CIP gradients).

    python benchmarks/bench_step.py --steps 5 --json bench_step.json
    python benchmarks/bench_step.py --smoke --json out.json   # 40 x 30 and 12^3, 2 steps each (for the tests)

``--smoke`` runs the same code on tiny grids (40 x 30 and 12^3 cells of 1 mm), one warm-up and two
timed steps each, one try whatever the machine's load: it checks that the script works, its numbers
mean nothing.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import time
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import CpuMonitor, least_disturbed  # noqa: E402

PHASES = ("advect", "non_advection", "project")


def case_dict(cells_per_axis, dimension, dx=1e-3):
    """The dam-break case as a dict, resized to ``cells_per_axis`` cells of ``dx`` metres."""
    from hydroelastic.config.loader import builtin_case_text

    data = tomllib.loads(builtin_case_text("dam-break"))
    lengths = [n * dx for n in cells_per_axis]
    data["name"] = f"bench-step-{'x'.join(map(str, cells_per_axis))}"
    data["domain"]["dimension"] = dimension
    data["domain"]["lower"] = [0.0] * dimension
    data["domain"]["upper"] = lengths
    data["domain"]["gravity"] = [0.0] * (dimension - 1) + [-9.81]
    data["grid"]["dx"] = dx
    a = lengths[0] / 6.0
    column = [a] + [L for L in lengths[1:-1]] + [min(2 * a, lengths[-1])]
    data["regions"] = [{"phase": "liquid", "shape": "box", "lower": [0.0] * dimension, "upper": column}]
    if dimension == 3:
        for face in ("z_low", "z_high"):
            data["boundaries"][face] = {"type": "wall", "slip": True}
    data["probes"] = []  # the dam-break probes are 2D points; none are needed here
    data["references"] = []  # the case's reference curve belongs to its "front" probe, gone with the probes
    return data


def build(cells_per_axis, dimension):
    from hydroelastic.cases.builder import build_model
    from hydroelastic.config.loader import validate_case

    case = validate_case(case_dict(cells_per_axis, dimension), label="bench_step")
    assert case.cells[:dimension] == tuple(cells_per_axis), case.cells
    return build_model(case)


def instrument(model):
    """Wrap the phase methods of ``model`` (on the instance) to accumulate their wall time (s)."""
    spent = {p: 0.0 for p in PHASES}
    for phase in PHASES:
        method = getattr(model, phase)

        def timed(*args, _method=method, _phase=phase, **kw):
            t0 = time.perf_counter()
            try:
                return _method(*args, **kw)
            finally:
                spent[_phase] += time.perf_counter() - t0
        setattr(model, phase, timed)
    return spent


def _pct(x):
    return "?" if x is None else f"{100 * x:.0f}%"


def run(cells_per_axis, dimension, steps, warmup=2, max_foreign=0.1, tries=3):
    """Build, warm up and time ``steps`` steps; when other processes took more than ``max_foreign``
    of the CPU, time another ``steps`` steps (up to ``tries`` times) and keep the least disturbed."""
    t0 = time.perf_counter()
    model = build(cells_per_axis, dimension)  # build_model already calls initialise()
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(warmup):
        model.step(model.stable_dt(0.25, 1e-3))
    t_warm = time.perf_counter() - t0
    spent = instrument(model)
    def measure():
        row = _timed_steps(model, spent, cells_per_axis, steps)
        row.update(build_seconds=t_build, warmup_seconds=t_warm)
        return row

    return least_disturbed(measure, tries, max_foreign)


def _timed_steps(model, spent, cells_per_axis, steps):
    for p in PHASES:
        spent[p] = 0.0
    monitor = CpuMonitor()
    walls, solve_s, iters, dts = [], 0.0, [], []
    for _ in range(steps):
        dt = model.stable_dt(0.25, 1e-3)
        t0 = time.perf_counter()
        report = model.step(dt)
        walls.append(time.perf_counter() - t0)
        solve_s += report.projection.seconds
        iters.append(report.projection.iterations)
        dts.append(dt)
    n = int(np.prod(cells_per_axis))
    total = float(sum(walls))
    split = {p: spent[p] / steps for p in PHASES}
    split["other"] = total / steps - sum(split.values())
    return {
        "cells": list(cells_per_axis), "n": n, "steps": steps, "seconds_per_step": total / steps,
        "seconds_per_step_median": float(np.median(walls)),
        "cell_updates_per_second": n * steps / total,
        "phase_seconds_per_step": split,
        "phase_share": {p: v / (total / steps) for p, v in split.items()},
        "pressure_solve_seconds_per_step": solve_s / steps,
        "pressure_solve_share": solve_s / total,
        "pressure_iterations": iters, "dt": dts,
        "step_count_at_end": model.step_count,
        "max_divergence_last": report.projection.max_divergence,
        "foreign_cpu_share": monitor.foreign_share(),
    }


def main(argv=None):
    import numba

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--steps", type=int, default=5, help="timed steps per grid (after 2 warm-up steps)")
    ap.add_argument("--steps-3d", type=int, default=None, help="timed steps on 128^3 (default: --steps)")
    ap.add_argument("--no-3d", action="store_true", help="skip the 128^3 run")
    ap.add_argument("--json", metavar="PATH", help="write the results as JSON here")
    ap.add_argument("--max-foreign", type=float, default=0.1,
                    help="time more steps (3 tries) when other processes used more than this CPU share")
    ap.add_argument("--smoke", action="store_true",
                    help="40 x 30 and 12^3 cells, 1 warm-up and 2 timed steps each, one try (for the tests)")
    args = ap.parse_args(argv)
    if args.smoke:
        grid_2d, grid_3d, steps, steps_3d, warmup, tries = (40, 30), (12, 12, 12), 2, 2, 1, 1
    else:
        grid_2d, grid_3d, steps, steps_3d, warmup, tries = (400, 300), (128, 128, 128), args.steps, \
            args.steps_3d or args.steps, 2, 3

    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "numba_threads": numba.get_num_threads(), "load_average_at_start": list(os.getloadavg())}
    info["smoke"] = args.smoke
    rows = [run(grid_2d, 2, steps, warmup=warmup, max_foreign=args.max_foreign, tries=tries)]
    print(f"  {grid_2d[0]}x{grid_2d[1]} done", file=sys.stderr, flush=True)
    if not args.no_3d:
        rows.append(run(grid_3d, 3, steps_3d, warmup=warmup, max_foreign=args.max_foreign, tries=tries))
        print(f"  {grid_3d[0]}^3 done", file=sys.stderr, flush=True)

    print(f"\nFluid step (dam-break tank, water 1000 / air 1.2 kg/m^3, compressible air, LES); "
          f"{info['numba_threads']} threads, load {info['load_average_at_start'][0]:.2f}")
    print(f"{'cells':>12s} {'steps':>5s} {'s/step':>8s} {'Mcell/s':>8s} {'advect':>8s} {'non-adv':>8s} "
          f"{'project':>8s} {'other':>8s} {'solve %':>8s} {'iter':>8s} {'others':>6s}")
    for r in rows:
        s = r["phase_seconds_per_step"]
        cells = "x".join(map(str, r["cells"]))
        its = f"{min(r['pressure_iterations'])}-{max(r['pressure_iterations'])}"
        print(f"{cells:>12s} {r['steps']:5d} {r['seconds_per_step']:8.3f} {r['cell_updates_per_second'] / 1e6:8.3f} "
              f"{s['advect']:8.3f} {s['non_advection']:8.3f} {s['project']:8.3f} {s['other']:8.3f} "
              f"{100 * r['pressure_solve_share']:7.1f}% {its:>8s} {_pct(r['foreign_cpu_share']):>6s}")
    print("phase columns: seconds per step; solve %: the pressure solve's share of the step (baseline ratio);\n"
          "others: CPU share used by other processes during the timed steps (0 % = alone)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"benchmark": "step", "machine": info, "results": rows}, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
