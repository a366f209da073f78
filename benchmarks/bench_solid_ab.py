#!/usr/bin/env python
"""SPH solid sub-step of this checkout against another checkout's code, alternated in one process.

Wall times of different runs on a shared machine do not compare (the same command moves by 2x
within an hour); an A/B in one process, the two codes taking turns, sees the same machine. The
baseline's ``hydroelastic`` package is copied to a temporary folder as ``hydroelastic_baseline``
(its absolute imports renamed), so both load side by side with their own Numba caches.

**Problem.** The rubber block of ``bench_solid.py`` (2:1 in 2D, 2:1:1 in 3D, spacing 1 mm, a
bending-like velocity field), built by each code from the same inputs. Each size: three warm-up
sub-steps each, then ``--rounds`` rounds of ``--steps`` sub-steps of each code in turn, at the
solid's own stable step. Reported: median seconds per sub-step of each code, the median of the
per-round ratios (this checkout / baseline) and their range, the time in ``_rates``,
``_update_stress`` and ``_forces`` per sub-step, and the largest difference of the particle
positions at the end (0: the two codes agree bit for bit).

    python benchmarks/bench_solid_ab.py --baseline /path/to/other/checkout
    python benchmarks/bench_solid_ab.py --baseline OLD --sizes 700 1800 --dims 2 3 --threads 1 2
    python benchmarks/bench_solid_ab.py --smoke --json out.json   # this checkout alone (for the tests)

``--smoke`` runs only this checkout's side (no ``--baseline``; a copied baseline package would compile
its kernels afresh on every run): about 200 particles in 2D and 3D, 1 thread, two rounds of five
sub-steps; the baseline's figures, the ratio and the position difference are null. It checks that
the script works, its numbers mean nothing.

Writes ``benchmarks/results/bench_solid_ab.json`` (or ``--json PATH``).
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "2")  # before numba is imported

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))
sys.path.insert(0, str(HERE))
from bench_solid import build, instrument  # noqa: E402

BASELINE = "hydroelastic_baseline"


def baseline_package(path: str) -> str:
    """Copy the hydroelastic package found under ``path`` to a temporary folder as BASELINE; return the folder."""
    root = Path(path).resolve()
    for candidate in (root / "src" / "hydroelastic", root / "hydroelastic", root):
        if (candidate / "__init__.py").is_file() and (candidate / "solid").is_dir():
            break
    else:
        raise SystemExit(f"no hydroelastic package under {root}")
    folder = Path(tempfile.mkdtemp(prefix="bench-solid-ab-"))
    target = folder / BASELINE
    shutil.copytree(candidate, target, ignore=shutil.ignore_patterns("__pycache__"))
    pattern = re.compile(r"\b(from|import) hydroelastic\b")
    for source in target.rglob("*.py"):
        text = source.read_text(encoding="utf-8")
        renamed = pattern.sub(lambda m: f"{m.group(1)} {BASELINE}", text)
        if renamed != text:
            source.write_text(renamed, encoding="utf-8")
    return str(folder)


def warm_block(package: str, target: int, dimension: int):
    """bench_solid's rubber block built by ``package``, after three warm-up sub-steps."""
    body, _ = build(target, dimension, package=package)
    for _ in range(3):
        body.step(body.stable_dt())
    return body


def compare(target: int, dimension: int, threads: int, steps: int, rounds: int, baseline: bool = True) -> dict:
    """Alternate the two codes on one block size; seconds per sub-step and their ratio.

    ``baseline=False`` (``--smoke``): this checkout alone; the baseline's figures are None."""
    packages = (BASELINE, "hydroelastic") if baseline else ("hydroelastic",)
    for package in packages:
        importlib.import_module(package + ".backend").set_threads(threads)
    bodies = {p: warm_block(p, target, dimension) for p in packages}
    spent = {p: instrument(bodies[p]) for p in packages}
    times = {p: [] for p in packages}
    for _ in range(rounds):
        for p in packages:
            body = bodies[p]
            t0 = time.perf_counter()
            for _ in range(steps):
                body.step(body.stable_dt())
            times[p].append((time.perf_counter() - t0) / steps)
    total = steps * rounds
    row = {"dimension": dimension, "particles": bodies["hydroelastic"].particles.n, "threads": threads,
           "steps": steps, "rounds": rounds, "baseline_seconds_per_step": None,
           "seconds_per_step": float(np.median(times["hydroelastic"])),
           "ratio_median": None, "ratio_range": None, "baseline_phase_seconds_per_step": None,
           "phase_seconds_per_step": {k.strip("_"): v / total for k, v in spent["hydroelastic"].items()},
           "max_position_difference_m": None}
    if baseline:
        ratios = np.array(times["hydroelastic"]) / np.array(times[BASELINE])
        row.update(baseline_seconds_per_step=float(np.median(times[BASELINE])),
                   ratio_median=float(np.median(ratios)), ratio_range=[float(ratios.min()), float(ratios.max())],
                   baseline_phase_seconds_per_step={k.strip("_"): v / total for k, v in spent[BASELINE].items()},
                   max_position_difference_m=float(np.max(np.abs(bodies[BASELINE].particles.positions
                                                                 - bodies["hydroelastic"].particles.positions))))
    return row


def main(argv=None) -> int:
    """Run the A/B and print one line per size and thread count."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--baseline", help="the other checkout (its root, src/ or package folder); required unless "
                                       "--smoke is given")
    ap.add_argument("--sizes", type=int, nargs="+", default=[700, 1800], help="target particle counts")
    ap.add_argument("--dims", type=int, nargs="+", default=[2], choices=(2, 3), help="dimensions to run")
    ap.add_argument("--threads", type=int, nargs="+", default=[1], help="thread counts (default 1)")
    ap.add_argument("--steps", type=int, default=100, help="sub-steps of each code per round")
    ap.add_argument("--rounds", type=int, default=5, help="rounds (each code once per round)")
    ap.add_argument("--json", metavar="PATH", default=str(HERE / "results" / "bench_solid_ab.json"))
    ap.add_argument("--smoke", action="store_true",
                    help="this checkout alone, ~200 particles in 2D and 3D, 2 rounds of 5 sub-steps (for the tests)")
    args = ap.parse_args(argv)
    if args.smoke:
        args.baseline, args.sizes, args.dims, args.threads, args.steps, args.rounds = None, [200], [2, 3], [1], 5, 2
    elif args.baseline is None:
        ap.error("--baseline is required unless --smoke is given")
    else:
        sys.path.insert(0, baseline_package(args.baseline))
    rows = []
    for dimension in args.dims:
        for target in args.sizes:
            for threads in args.threads:
                r = compare(target, dimension, threads, args.steps, args.rounds, baseline=not args.smoke)
                rows.append(r)
                if args.smoke:
                    print(f"{dimension}D {r['particles']:7,d} particles, {threads} thread(s): this checkout "
                          f"{r['seconds_per_step'] * 1e3:.3f} ms per sub-step (--smoke: no baseline)", flush=True)
                    continue
                lo, hi = r["ratio_range"]
                print(f"{dimension}D {r['particles']:7,d} particles, {threads} thread(s): baseline "
                      f"{r['baseline_seconds_per_step'] * 1e3:.3f} ms, this checkout "
                      f"{r['seconds_per_step'] * 1e3:.3f} ms per sub-step; ratio {r['ratio_median']:.3f} "
                      f"({lo:.3f}-{hi:.3f}); positions differ by {r['max_position_difference_m']:.1e} m", flush=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump({"benchmark": "solid_ab", "baseline": args.baseline and os.path.abspath(args.baseline),
                   "smoke": args.smoke, "argv": sys.argv[1:], "results": rows}, fh, indent=2)
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
