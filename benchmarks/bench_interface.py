#!/usr/bin/env python
"""Interface-step benchmark: the free-surface work as a share of one fluid step, and particle RK4 throughput.

(a) **Share of the step.** The built-in ``dam-break`` case resized to 400 x 300 cells (0.4 m x
0.3 m, dx = 1 mm, as in ``bench_step.py``) with ``numerics.free_surface_particles = true``
(4 particles per band cell, band 3 cells, redistribution every 10 steps).  After
``--warmup`` steps (JIT compilation, and the surge gets going), ``--steps`` steps of
``model.step(dt)`` are timed (default 10, so that one redistribution falls in them).  The
phases are timed inside those very steps by wrapping, on the instance or in the module the
model calls them through:

* ``cip_phi``: the CIP advection of phi_liquid (the ``cip.cip_advect`` call with a clip range);
* ``particles.advect``: RK4 advection of the particles (M6);
* ``correct``: the correction M2 (``correct_liquid_fraction``);
* ``redistribute``: ``particles.redistribute`` (Enright's reseeding, every K steps);
* ``correct_by_particles``: the whole particle phase of the step (the three above plus
  its halo fills), plus the start-of-step copy of u that it needs.

The interface share is (cip_phi + correct_by_particles + copy of u) / step.  Target <= 30 %.
Threads: ``run`` uses one thread below 250,000 cells (``backend.SERIAL_BELOW_CELLS``), so by
default this part runs on 1 thread too; ``--threads`` overrides it.

(b) **Particle RK4 throughput.** ``FreeSurfaceParticles.advect`` on a 3D 64^3 grid (dx = 1/64 m)
in an analytic, divergence-free velocity field (a solid-body rotation about z plus a sinusoidal
vertical shear, w = 0.3 sin(2 pi x) sin(2 pi y)) written on the staggered faces, halos
included.  1e4, 1e5 and 1e6 particles at random positions in the inner 80 % of the box;
each timed call is one RK4 step (4 trilinear velocity evaluations of 3 components per
particle); the median of ``--repeat`` calls after one warm-up call, on 1 and 2 threads.

    NUMBA_NUM_THREADS=2 python benchmarks/bench_interface.py
    NUMBA_NUM_THREADS=2 python benchmarks/bench_interface.py --quick
    python benchmarks/bench_interface.py --smoke --json out.json   # tiny sizes (for the tests)

``--smoke`` runs the same code on tiny sizes, one try whatever the machine's load (options but
``--json``, ``--no-share`` and ``--no-rk4`` are ignored): (a) on 40 x 30 cells, 8 warm-up and 2 timed
steps (the second a redistribution step), 1 thread; (b) 1,000 particles on a 16^3 grid, one call, 1
thread. It checks that the script works, its numbers mean nothing.

Writes ``benchmarks/results/bench_interface.json`` (or ``--json PATH``).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "2")  # the reference machine has 2 cores

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from _common import CpuMonitor, least_disturbed  # noqa: E402

PHASES = ("cip_phi", "advect_particles", "correct", "redistribute", "correct_by_particles", "copy_u")


# ----------------------------------------------------------------------------- (a) share of the step
def build_dam_break(cells=(400, 300)):
    """The resized dam break of bench_step.py with the free-surface particles switched on."""
    from bench_step import case_dict
    from hydroelastic.cases.builder import build_model
    from hydroelastic.config.loader import validate_case

    data = case_dict(cells, 2)
    data["name"] = f"bench-interface-{cells[0]}x{cells[1]}"
    data.setdefault("numerics", {})["free_surface_particles"] = True
    case = validate_case(data, label="bench_interface")
    assert case.cells[:2] == tuple(cells), case.cells
    return build_model(case)


def instrument(model):
    """Wrap the interface phases of ``model`` so that each accumulates its wall time (s) in ``spent``."""
    import hydroelastic.fluid.cip as cip_module
    import hydroelastic.interface as interface_module

    spent = {p: 0.0 for p in PHASES}

    def timer(fn, phase, only=None):
        def timed(*args, **kw):
            if only is not None and not only(args, kw):
                return fn(*args, **kw)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                spent[phase] += time.perf_counter() - t0
        return timed

    # the model calls cip.cip_advect and interface.correct_liquid_fraction through their modules
    cip_module.cip_advect = timer(cip_module.cip_advect, "cip_phi", only=lambda a, k: k.get("clip_range") is not None)
    interface_module.correct_liquid_fraction = timer(interface_module.correct_liquid_fraction, "correct")
    p = model.particles
    p.advect = timer(p.advect, "advect_particles")
    p.redistribute = timer(p.redistribute, "redistribute")
    model.correct_by_particles = timer(model.correct_by_particles, "correct_by_particles")
    return spent


def run_share(steps, warmup, threads, max_foreign, tries=3, cells=(400, 300)):
    from hydroelastic.backend import SERIAL_BELOW_CELLS, set_threads

    used = set_threads(threads if threads else (1 if cells[0] * cells[1] < SERIAL_BELOW_CELLS else None))
    t0 = time.perf_counter()
    model = build_dam_break(cells)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(warmup):
        model.step(model.stable_dt(0.25, 1e-3))
    t_warm = time.perf_counter() - t0
    spent = instrument(model)

    def measure():
        for p in PHASES:
            spent[p] = 0.0
        monitor = CpuMonitor()
        walls, counts, redistributions = [], [], 0
        for _ in range(steps):
            dt = model.stable_dt(0.25, 1e-3)
            if (model.step_count + 1) % max(model.numerics.redistribute_every, 1) == 0:
                redistributions += 1
            t0 = time.perf_counter()
            model.step(dt)
            walls.append(time.perf_counter() - t0)
            counts.append(model.particles.count)
        # the start-of-step copy of u (made only for the particles) is inside step(): time the same copy here
        t0 = time.perf_counter()
        for _ in range(steps):
            _ = [vc.copy() for vc in model.velocity]
        spent["copy_u"] = time.perf_counter() - t0
        foreign = monitor.foreign_share()
        total = float(sum(walls))
        per = {p: spent[p] / steps for p in PHASES}
        interface = per["cip_phi"] + per["correct_by_particles"] + per["copy_u"]
        return {"cells": list(cells), "threads": used, "steps": steps, "warmup_steps": warmup,
                "seconds_per_step": total / steps, "seconds_per_step_median": float(np.median(walls)),
                "phase_seconds_per_step": per,
                "interface_seconds_per_step": interface, "interface_share": interface / (total / steps),
                "particles_min": int(min(counts)), "particles_max": int(max(counts)),
                "redistributions_in_timed_steps": redistributions, "time_at_end": model.time,
                "build_seconds": t_build, "warmup_seconds": t_warm, "foreign_cpu_share": foreign}

    return least_disturbed(measure, tries, max_foreign)


# ----------------------------------------------------------------------------- (b) RK4 throughput
def analytic_faces(grid):
    """Face arrays (u, v, w) with halos of a divergence-free 3D field: rotation about z plus w(x, y)."""
    from hydroelastic.grid.staggered import FACES

    omega = 1.0  # rad/s
    centre = [o + 0.5 * L for o, L in zip(grid.origin, grid.lengths)]
    out = []
    for c, f in enumerate(FACES):
        x, y, z = np.meshgrid(*grid.coordinates(f), indexing="ij")
        if c == 0:
            a = -omega * (y - centre[1])
        elif c == 1:
            a = omega * (x - centre[0])
        else:
            a = 0.3 * np.sin(2 * np.pi * x) * np.sin(2 * np.pi * y)
        out.append(np.ascontiguousarray(a, dtype=np.float64))
    return out


def run_rk4(n_particles, threads, repeat, max_foreign, cells=64, tries=3):
    from hydroelastic.backend import set_threads
    from hydroelastic.grid.staggered import StaggeredGrid
    from hydroelastic.interface.particles import FreeSurfaceParticles

    used = set_threads(threads)
    grid = StaggeredGrid((cells, cells, cells), 1.0 / cells, dimension=3)
    velocity = analytic_faces(grid)
    rng = np.random.default_rng(1)
    start = 0.1 + 0.8 * rng.random((n_particles, 3))
    particles = FreeSurfaceParticles(grid=grid, positions=start.copy(), radius=np.full(n_particles, 0.25 * grid.dx),
                                     phi_p=np.ones(n_particles), per_cell=8, max_per_cell=16)
    dt = 0.25 * grid.dx  # |u| <= ~0.7 m/s: less than a cell per step
    particles.advect(velocity, dt)  # warm-up (compilation on the first call)

    def measure():
        monitor = CpuMonitor()
        walls = []
        for _ in range(repeat):
            particles.positions[...] = start
            t0 = time.perf_counter()
            particles.advect(velocity, dt)
            walls.append(time.perf_counter() - t0)
        med = float(np.median(walls))
        return {"particles": n_particles, "threads": used, "grid": [cells] * 3, "repeat": repeat,
                "seconds_median": med, "seconds_min": float(min(walls)),
                "particles_per_second": n_particles / med, "foreign_cpu_share": monitor.foreign_share()}

    return least_disturbed(measure, tries, max_foreign)


def _pct(x):
    return "?" if x is None else f"{100 * x:.0f}%"


def main(argv=None):
    import numba

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer steps and calls, 1e4/1e5 particles only")
    ap.add_argument("--steps", type=int, default=None, help="timed dam-break steps (default 10, quick 5)")
    ap.add_argument("--warmup", type=int, default=None, help="warm-up steps before timing (default 20, quick 3)")
    ap.add_argument("--threads", type=int, default=None,
                    help="threads for part (a) (default: 1, as run() uses below 250,000 cells)")
    ap.add_argument("--repeat", type=int, default=None, help="timed RK4 calls per size (default 7, quick 3)")
    ap.add_argument("--no-share", action="store_true", help="skip part (a)")
    ap.add_argument("--no-rk4", action="store_true", help="skip part (b)")
    ap.add_argument("--json", metavar="PATH", default=os.path.join(HERE, "results", "bench_interface.json"),
                    help="write the results as JSON here (default benchmarks/results/bench_interface.json)")
    ap.add_argument("--max-foreign", type=float, default=0.1,
                    help="measure again (3 tries) when other processes used more than this CPU share")
    ap.add_argument("--smoke", action="store_true",
                    help="40 x 30 cells and 1,000 particles on 16^3, 1 thread, one try (for the tests)")
    args = ap.parse_args(argv)
    steps = args.steps or (5 if args.quick else 10)
    warmup = args.warmup if args.warmup is not None else (3 if args.quick else 20)
    repeat = args.repeat or (3 if args.quick else 7)
    sizes = (10_000, 100_000) if args.quick else (10_000, 100_000, 1_000_000)
    share_cells, rk4_cells, rk4_threads, share_threads, tries = (400, 300), 64, (1, 2), args.threads, 3
    if args.smoke:
        steps, warmup, repeat, sizes = 2, 8, 1, (1_000,)
        share_cells, rk4_cells, rk4_threads, share_threads, tries = (40, 30), 16, (1,), 1, 1

    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "numba_threads_max": numba.config.NUMBA_NUM_THREADS, "numba": numba.__version__,
            "numpy": np.__version__, "load_average_at_start": list(os.getloadavg()), "argv": sys.argv[1:],
            "smoke": args.smoke}
    share, rk4 = None, []
    if not args.no_share:
        share = run_share(steps, warmup, share_threads, args.max_foreign, tries, share_cells)
        print("  (a) done", file=sys.stderr, flush=True)
    if not args.no_rk4:
        for threads in rk4_threads:
            for n in sizes:
                rk4.append(run_rk4(n, threads, repeat, args.max_foreign, rk4_cells, tries))
        print("  (b) done", file=sys.stderr, flush=True)

    print(f"\nInterface benchmark; load {info['load_average_at_start'][0]:.2f} at start")
    if share:
        s, ph = share, share["phase_seconds_per_step"]
        step = s["seconds_per_step"]
        print(f"\n(a) dam break {s['cells'][0]}x{s['cells'][1]}, free-surface particles on "
              f"({s['particles_min']}-{s['particles_max']} particles), "
              f"{s['threads']} thread(s), {s['steps']} steps after {s['warmup_steps']} warm-up "
              f"(t = {s['time_at_end']:.3f} s at the end), {s['redistributions_in_timed_steps']} redistribution(s); "
              f"others {_pct(s['foreign_cpu_share'])}")
        print(f"{'phase':>34s} {'ms/step':>9s} {'% of step':>9s}")
        rows = [("whole step", step), ("CIP advection of phi", ph["cip_phi"]),
                ("particles: RK4 advection", ph["advect_particles"]), ("particles: correction M2", ph["correct"]),
                ("particles: redistribution (amortised)", ph["redistribute"]),
                ("correct_by_particles (all of the above)", ph["correct_by_particles"]),
                ("start-of-step copy of u", ph["copy_u"]),
                ("interface total", s["interface_seconds_per_step"])]
        for name, v in rows:
            print(f"{name:>34s} {1e3 * v:9.2f} {100 * v / step:8.1f}%")
        ok = "meets" if s["interface_share"] <= 0.30 else "misses"
        print(f"interface share {100 * s['interface_share']:.1f} % of the step (target <= 30 %: {ok})")
    if rk4:
        print(f"\n(b) particle RK4 advection, 3D {rk4_cells}^3 grid, analytic field")
        print(f"{'particles':>10s} {'threads':>7s} {'s/call':>9s} {'Mparticles/s':>13s} {'others':>6s}")
        for r in rk4:
            print(f"{r['particles']:10d} {r['threads']:7d} {r['seconds_median']:9.4f} "
                  f"{r['particles_per_second'] / 1e6:13.2f} {_pct(r['foreign_cpu_share']):>6s}")
        for n in sizes:
            one = [r for r in rk4 if r["particles"] == n and r["threads"] == 1]
            two = [r for r in rk4 if r["particles"] == n and r["threads"] == 2]
            if one and two and two[0]["threads"] == 2:
                print(f"  speed-up 2 threads / 1 thread at {n:,} particles: "
                      f"{two[0]['particles_per_second'] / one[0]['particles_per_second']:.2f}x")
    print("others: CPU share used by other processes during the measurement (0 % = alone)")
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"benchmark": "interface", "machine": info, "share": share, "rk4": rk4}, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
