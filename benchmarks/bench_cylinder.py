"""Wall time of the paper's case, cylinder-entry, and the share of each phase of the step.

Runs ``hydroelastic.simulation.run_case`` on the built-in case with a preset (``quick`` by
default, ``--paper`` for the paper's 400 x 300 grid and ~1,900 SPH particles) to a given
physical time, and prints the wall time, the CPU load of the machine meanwhile (other
processes distort every number here: read the shares, which are measured in the same run),
the solid's sub-steps per fluid step, and ``Model.phase_seconds`` as shares: fluid advection,
pressure, interface (free-surface particles), solid sub-steps, coupling (phi_3, M4, M12).

    python benchmarks/bench_cylinder.py                       # quick preset, its own 0.05 s
    python benchmarks/bench_cylinder.py --paper --end 0.1     # the issue's benchmark (long)
    python benchmarks/bench_cylinder.py --smoke --json out.json   # 100 x 75 cells to 2 ms (for the tests)

Results are written to benchmarks/results/cylinder_<preset>.json (or ``--json PATH``).

``--smoke`` runs the quick preset on a 12 mm grid (100 x 75 cells, the ring's ~700 particles as
they are) to t = 2 ms, just past the first contact (``--paper`` and ``--end`` are ignored; default
file cylinder_smoke.json): it checks that the script works, its numbers mean nothing.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from _common import CpuMonitor

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> None:
    """Run the case and print the wall time and the phase shares."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paper", action="store_true", help="the paper preset (400 x 300, 1,809 particles)")
    parser.add_argument("--end", type=float, default=None, help="physical end time (s); default the preset's")
    parser.add_argument("--out", type=Path, default=None, help="run directory (default: a temporary one)")
    parser.add_argument("--json", type=Path, default=None,
                        help="results file (default benchmarks/results/cylinder_<preset>.json)")
    parser.add_argument("--smoke", action="store_true",
                        help="quick preset on 100 x 75 cells to 2 ms (for the tests)")
    args = parser.parse_args()

    from hydroelastic.config.loader import load_case
    from hydroelastic.simulation import run_case

    preset = "paper" if args.paper and not args.smoke else "quick"
    overrides = [f"preset={preset}", "output.figures=false"]
    if args.smoke:
        overrides += ["grid.dx=0.012", "time.end=0.002"]
    elif args.end is not None:
        overrides.append(f"time.end={args.end!r}")
    case = load_case("cylinder-entry", overrides)
    out = args.out or Path(tempfile.mkdtemp(prefix="bench-cylinder-"))
    cpu = CpuMonitor()
    start = time.perf_counter()
    summary = run_case(case, out, progress=False)
    wall = time.perf_counter() - start
    foreign = cpu.foreign_share()
    phases = summary.get("phase_seconds", {})
    total = sum(phases.values()) or 1.0
    result = {"preset": preset, "smoke": args.smoke, "end_s": case.time.end, "cells": summary["cells"],
              "particles": summary.get("solid_particles"), "wall_s": wall, "steps": summary["steps"],
              "substeps_mean": summary.get("solid_substeps_mean"), "substeps_max": summary.get("solid_substeps_max"),
              "phase_share": {k: v / total for k, v in phases.items()}, "phase_seconds": phases,
              "foreign_cpu_share": foreign,
              "strain_dominant_frequency_hz": summary.get("strain_dominant_frequency_hz"),
              "max_abs_strain": summary.get("max_abs_strain"), "max_strain_gauge": summary.get("max_strain_gauge"),
              "deepest_centre_m": summary.get("ring_deepest_centre_m"),
              "deepest_time_s": summary.get("ring_deepest_time_s")}
    print(f"cylinder-entry, preset {preset}: {summary['cells']} cells, {result['particles']} SPH particles, "
          f"t = {case.time.end} s")
    load = "unknown" if foreign is None else f"{100 * foreign:.0f} %"
    print(f"  other processes used {load} of the machine's CPU meanwhile")
    print(f"  wall {wall:.1f} s, {summary['steps']} fluid steps, solid sub-steps per step mean "
          f"{result['substeps_mean']:.1f} max {result['substeps_max']}")
    for name, share in sorted(result["phase_share"].items(), key=lambda kv: -kv[1]):
        print(f"  {name:14s} {100 * share:5.1f} %  ({phases[name]:.1f} s)")
    path = args.json or RESULTS / f"cylinder_{'smoke' if args.smoke else preset}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2, default=str) + "\n")
    print(f"written {path}")


if __name__ == "__main__":
    main()
