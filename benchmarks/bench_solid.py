#!/usr/bin/env python
"""SPH solid sub-step throughput: particle updates per second of ``SPHSolid.step`` in 2D and 3D.

**Problem.** A rubber block (density 1000 kg/m^3, E = 2 MPa, nu = 0.3975: the oscillating
plate's material) filled by ``solid.shapes.box`` on a square (cubic) lattice, sized to about
2,000, 30,000 and 300,000 particles: 2:1 in 2D (nx = 2 ny), 2:1:1 in 3D, spacing 1 mm. It
is set swinging in a bending-like velocity field (v_y = 0.05 sin(pi x / L) m/s, plus
v_z = 0.02 sin(pi x / L) in 3D) so that velocity gradients, stresses and the artificial
viscosity are all non-trivial.  The solid has the defaults of ``SPHSolid``: h = 1.3
spacings (cubic spline, support 2h), kernel correction B on, Monaghan viscosity (1, 1),
Ganzenmueller hourglass control on (alpha_hg = 10), Verlet skin 0.3 h.

**Measurement.** One sub-step is ``solid.step(dt)`` with ``dt = solid.stable_dt()``:
kick-drift-kick with every sum of M7-M11: the neighbour-list check (a rebuild when some
particle moved half the skin), the corrected velocity gradient and B, density / stress
update with radial return, the momentum sum, the deformation gradient and the hourglass
sum.  Two warm-up sub-steps (JIT compilation, the first neighbour lists and the reference
neighbours) are not timed; then ``--steps`` sub-steps are (fewer for the larger sets, see
``--quick``).  Particle updates per second = N x sub-steps / wall time.  The phases are
timed by wrapping ``_rates`` (neighbours + velocity gradient), ``_update_stress`` and
``_forces`` (momentum + deformation gradient + hourglass) on the instance.

``NUMBA_NUM_THREADS`` is set to 2 before Numba is imported (unless set already);
``--threads 1 2`` measures both counts in the same run.

    python benchmarks/bench_solid.py
    python benchmarks/bench_solid.py --quick --threads 1 2
    python benchmarks/bench_solid.py --smoke --json out.json   # ~200 particles, 2D and 3D (for the tests)

``--smoke`` runs the same code on blocks of about 200 particles in 2D and 3D, 1 thread, two timed
sub-steps, one try whatever the machine's load (options but ``--json`` are ignored): it checks that
the script works, its numbers mean nothing.

Writes ``benchmarks/results/bench_solid.json`` (or ``--json PATH``).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "2")  # before numba is imported

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from _common import CpuMonitor, least_disturbed  # noqa: E402

SIZES = (2_000, 30_000, 300_000)
PHASES = ("_rates", "_update_stress", "_forces")


def lattice(target: int, dimension: int) -> tuple[int, ...]:
    """Particle counts per axis near ``target`` particles: 2:1 in 2D, 2:1:1 in 3D."""
    if dimension == 2:
        ny = max(1, round(math.sqrt(target / 2)))
        return (2 * ny, ny)
    ny = max(1, round((target / 2) ** (1 / 3)))
    return (2 * ny, ny, ny)


def build(target: int, dimension: int, spacing: float = 1e-3, package: str = "hydroelastic"):
    """The rubber block of about ``target`` particles, built by ``package``'s solid module; (solid, counts)."""
    import importlib

    solid = importlib.import_module(package + ".solid")
    rubber = solid.Material(density=1000.0, youngs_modulus=2.0e6, poisson_ratio=0.3975)
    counts = lattice(target, dimension)
    upper = [n * spacing for n in counts]
    pos, vol = solid.box([0.0] * dimension, upper, spacing)
    particles = solid.ParticleSet.from_positions(pos, vol, rubber.density, spacing)
    shape = np.sin(np.pi * pos[:, 0] / upper[0])
    particles.velocities[:, 1] = 0.05 * shape
    if dimension == 3:
        particles.velocities[:, 2] = 0.02 * shape
    return solid.SPHSolid(particles, rubber), counts


def instrument(solid):
    spent = {p: 0.0 for p in PHASES}
    for phase in PHASES:
        method = getattr(solid, phase)

        def timed(*args, _method=method, _phase=phase, **kw):
            t0 = time.perf_counter()
            try:
                return _method(*args, **kw)
            finally:
                spent[_phase] += time.perf_counter() - t0
        setattr(solid, phase, timed)
    return spent


def run(target, dimension, steps, threads, max_foreign, warmup=2, tries=2):
    from hydroelastic.backend import set_threads

    used = set_threads(threads)
    t0 = time.perf_counter()
    solid, counts = build(target, dimension)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(warmup):
        solid.step(solid.stable_dt())
    t_warm = time.perf_counter() - t0
    spent = instrument(solid)
    n = solid.particles.n

    def measure():
        for p in PHASES:
            spent[p] = 0.0
        rebuilds0 = solid.neighbours.builds
        monitor = CpuMonitor()
        walls = []
        for _ in range(steps):
            dt = solid.stable_dt()
            t0 = time.perf_counter()
            solid.step(dt)
            walls.append(time.perf_counter() - t0)
        total = float(sum(walls))
        neighbours = solid.neighbours.indices.size / n
        return {"dimension": dimension, "particles": n, "lattice": list(counts), "threads": used, "steps": steps,
                "seconds_per_step": total / steps, "seconds_per_step_median": float(np.median(walls)),
                "particle_updates_per_second": n * steps / total,
                "phase_seconds_per_step": {p.strip("_"): spent[p] / steps for p in PHASES},
                "neighbours_per_particle": float(neighbours), "build_seconds": t_build,
                "warmup_seconds": t_warm, "neighbour_rebuilds": solid.neighbours.builds - rebuilds0,
                "foreign_cpu_share": monitor.foreign_share()}

    return least_disturbed(measure, tries, max_foreign)


def _pct(x):
    return "?" if x is None else f"{100 * x:.0f}%"


def main(argv=None):
    import numba

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--quick", action="store_true",
                    help="fewer sub-steps (5 / 3 / 1 per size instead of 20 / 10 / 3)")
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES), help="target particle counts")
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3], choices=(2, 3), help="dimensions to run")
    ap.add_argument("--threads", type=int, nargs="+", default=[2], help="thread counts to measure (default 2)")
    ap.add_argument("--steps", type=int, nargs="+", default=None,
                    help="timed sub-steps per size (default 20 10 3; quick 5 3 1); the last value repeats")
    ap.add_argument("--json", metavar="PATH", default=os.path.join(HERE, "results", "bench_solid.json"),
                    help="write the results as JSON here (default benchmarks/results/bench_solid.json)")
    ap.add_argument("--max-foreign", type=float, default=0.1,
                    help="time again (2 tries) when other processes used more than this CPU share")
    ap.add_argument("--smoke", action="store_true",
                    help="about 200 particles, 2D and 3D, 1 thread, 2 sub-steps, one try (for the tests)")
    args = ap.parse_args(argv)
    steps = args.steps or ([5, 3, 1] if args.quick else [20, 10, 3])
    tries = 2
    if args.smoke:
        args.sizes, args.dims, args.threads, steps, tries = [200], [2, 3], [1], [2], 1

    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "numba_threads_max": numba.config.NUMBA_NUM_THREADS, "numba": numba.__version__,
            "numpy": np.__version__, "load_average_at_start": list(os.getloadavg()), "argv": sys.argv[1:],
            "smoke": args.smoke}
    rows = []
    for dimension in args.dims:
        for k, target in enumerate(args.sizes):
            for threads in args.threads:
                s = steps[min(k, len(steps) - 1)]
                rows.append(run(target, dimension, s, threads, args.max_foreign, tries=tries))
                r = rows[-1]
                print(f"  {dimension}D {r['particles']:,} particles, {threads} thread(s): "
                      f"{r['seconds_per_step']:.4f} s/sub-step", file=sys.stderr, flush=True)

    print(f"\nSPH solid sub-step (rubber block, h = 1.3 dx, corrected, hourglass on); "
          f"load {info['load_average_at_start'][0]:.2f} at start")
    print(f"{'dim':>3s} {'particles':>9s} {'thr':>3s} {'steps':>5s} {'s/step':>8s} {'Mupd/s':>7s} "
          f"{'rates':>7s} {'stress':>7s} {'forces':>7s} {'nbrs':>5s} {'others':>6s}")
    for r in rows:
        ph = r["phase_seconds_per_step"]
        print(f"{r['dimension']:>2d}D {r['particles']:9d} {r['threads']:3d} {r['steps']:5d} {r['seconds_per_step']:8.4f} "
              f"{r['particle_updates_per_second'] / 1e6:7.3f} {ph['rates']:7.4f} {ph['update_stress']:7.4f} "
              f"{ph['forces']:7.4f} {r['neighbours_per_particle']:5.0f} {_pct(r['foreign_cpu_share']):>6s}")
    print("Mupd/s: million particle updates per second (N x sub-steps / wall time); rates / stress / forces:\n"
          "s per sub-step in _rates (neighbours + corrected L), _update_stress, _forces (momentum + hourglass);\n"
          "nbrs: neighbour-list entries per particle (support 2h plus the skin); others: CPU share of other processes")
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"benchmark": "solid", "machine": info, "results": rows}, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
