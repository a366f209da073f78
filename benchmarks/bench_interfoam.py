#!/usr/bin/env python
"""Dam break side by side with OpenFOAM's interFoam: wall time and surge front against Martin & Moyce.

The peer is OpenFOAM v1912 as Debian packages it (``openfoam``, ``openfoam-examples``; binaries
in /usr/bin, ``WM_PROJECT_DIR=/usr/share/openfoam``); ``--install`` runs ``apt-get update`` and
``apt-get install -y openfoam openfoam-examples``.  Neither is a dependency of the project.

**Problem.** The tutorial ``multiphase/interFoam/laminar/damBreak`` without its obstacle: a
0.584 m square tank (4a, a = 0.146 m), a water column 0.146 m wide and 0.292 m high (a x 2a)
against the left wall, water 1000 kg/m^3 (nu 1e-6 m^2/s) under air 1 kg/m^3 (nu 1.48e-5),
g = 9.81 m/s^2, to t = 0.4 s (T = t sqrt(2 g / a) = 4.6).  For each resolution N (default 96
and 192; both codes get the same N x N cells):

* **interFoam**: the tutorial is copied into a temporary folder (gzip-compressed files are
  unpacked), ``system/blockMeshDict`` is rewritten to one N x N x 1 block over the box (same
  patches: ``leftWall``/``rightWall``/``lowerWall`` no-slip walls, ``atmosphere`` open top), the
  ``controlDict`` gets ``endTime 0.4``, ``writeInterval 0.01`` (adjustable) and no ``sampling``
  function (the tutorial samples two gauges every step), and ``blockMesh``, ``setFields`` and
  ``interFoam`` run serially.  The timed figure is the wall time of the ``interFoam`` process
  (``ClockTime`` it prints is listed too); its CPU time (``getrusage`` of the child) is
  recorded as well, and so is ours (``time.process_time``): on a shared machine the CPU-time
  ratio is the steadier figure.  Its other settings are the tutorial's: maxCo 1,
  MULES with nAlphaCorr 2, PIMPLE 1 outer / 3 pressure correctors, surface tension 0.07 N/m.
* **hydroelastic**: the built-in ``dam-break`` case with the same box, grid, column, fluids
  (air viscosity 1.48e-5 Pa s, density 1.0) and end time, run by ``run_case`` as the CLI does
  (series every 2 ms, no field files, no figures; one thread, since ``run`` uses one below
  250,000 cells).  Its numerics are the case's: CFL 0.5 next to the water and 0.9 in pure
  air, max dt 1 ms, the closed-tank volume correction of phi, compressible air (c = 340 m/s),
  Smagorinsky LES; **no-slip left, right and bottom walls, as the tutorial's**, and a closed
  free-slip lid where the tutorial's top is open (until 2026-12-18 session 6: free-slip walls
  on all four sides, whose front ran 1-3 points further ahead than interFoam's); no surface
  tension.  A short run on a 32 x 32
  grid first compiles (or loads) the Numba kernels, so compilation is not timed.

Both fronts are measured the same way: the liquid fraction along the bottom row of cells,
scanned from x = 0 for where it first falls below 0.5 (linear interpolation between cell
centres), Z = x_front / a at T = 1.5, 2, 2.5, 3, with interFoam's written times (every 0.01 s)
interpolated linearly in time.  Martin & Moyce's a = 2.25 in series (src/hydroelastic/data) is
interpolated at the same T.

    python benchmarks/bench_interfoam.py --install     # once (root; apt)
    python benchmarks/bench_interfoam.py               # 96 and 192
    python benchmarks/bench_interfoam.py --cells 64 96
    python benchmarks/bench_interfoam.py --quick       # 64 only
    python benchmarks/bench_interfoam.py --smoke       # ours only, 16 x 16 to 0.27 s, no warm-up (for the tests)

``--smoke`` runs our side alone (interFoam is not looked for; its entries are null) on 16 x 16 cells
to 0.27 s (T = 3.1, past the last comparison time), without the warm-up run (``--cells``, ``--end``
and ``--quick`` are ignored): it checks that the script works, its numbers mean nothing.

Writes ``benchmarks/results/bench_interfoam.json`` (or ``--json PATH``).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import gzip
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from _common import CpuMonitor  # noqa: E402

TUTORIAL = Path("/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/damBreak/damBreak")
WM_PROJECT_DIR = "/usr/share/openfoam"
A = 0.146            # m, column width (the tutorial's blockMesh scale)
BOX = 4 * A          # m, the square tank
HEIGHT = 2 * A       # m, the column height (0.292 m)
G = 9.81             # m/s^2
TIMES = (1.5, 2.0, 2.5, 3.0)
WRITE_INTERVAL = 0.01  # s, interFoam's output, from which its front is taken
SMOKE_CELLS = 16       # --smoke: 16 x 16 cells
SMOKE_END = 0.27       # s, --smoke's end time (T = 3.1: past the last comparison time)


# ----------------------------------------------------------------------------- helpers
def martin_moyce() -> np.ndarray:
    """(T, Z) rows of Martin & Moyce (1952), a = 2.25 in, from the package data."""
    from importlib import resources
    text = resources.files("hydroelastic.data").joinpath("martin_moyce_a2.25in.csv").read_text()
    rows = [ln.split(",") for ln in text.splitlines() if ln and not ln.startswith("#")][1:]
    return np.array([[float(a), float(b)] for a, b in rows])


def front_of_row(values: np.ndarray, dx: float) -> float:
    """x (m) where the liquid fraction of a row of cells (centres at (i + 1/2) dx) first falls below 0.5."""
    from hydroelastic.io.probes import _crossing  # the rule of the package's liquid_front probe
    coords = (np.arange(values.size) + 0.5) * dx
    return _crossing(np.asarray(values, dtype=float), coords, 0.0)


def fronts_at(times_s: np.ndarray, front_m: np.ndarray) -> dict:
    """Z = x/a at the comparison times T, interpolated in time, with Martin & Moyce's Z there."""
    ref = martin_moyce()
    T = np.asarray(times_s) * np.sqrt(2 * G / A)
    Z = np.asarray(front_m) / A
    out = {}
    for tt in TIMES:
        z_ref = float(np.interp(tt, ref[:, 0], ref[:, 1]))
        z = float(np.interp(tt, T, Z)) if T.size and T[-1] >= tt else float("nan")
        out[f"{tt:g}"] = {"Z": z, "Z_experiment": z_ref, "deviation": z / z_ref - 1.0}
    return out


# ----------------------------------------------------------------------------- OpenFOAM
def install_openfoam() -> None:
    """apt-get the Debian OpenFOAM packages (needs root and the Debian mirror)."""
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(["apt-get", "update"], check=True, env=env)
    subprocess.run(["apt-get", "install", "-y", "openfoam", "openfoam-examples"], check=True, env=env)


def have_openfoam() -> str | None:
    """Why interFoam cannot run here, or None when it can."""
    for exe in ("blockMesh", "setFields", "interFoam"):
        if shutil.which(exe) is None:
            return f"{exe} not on PATH (install with --install: apt-get install openfoam openfoam-examples)"
    if not TUTORIAL.is_dir():
        return f"tutorial {TUTORIAL} missing (apt-get install openfoam-examples)"
    return None


FOAM_HEADER = """FoamFile
{{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      {obj};
}}
"""


def block_mesh_dict(n: int) -> str:
    """One n x n x 1 block over the 4a x 4a box (scale a), the tutorial's patch names and types."""
    return FOAM_HEADER.format(obj="blockMeshDict") + f"""
scale   {A};

vertices
(
    (0 0 0) (4 0 0) (4 4 0) (0 4 0)
    (0 0 0.1) (4 0 0.1) (4 4 0.1) (0 4 0.1)
);

blocks
(
    hex (0 1 2 3 4 5 6 7) ({n} {n} 1) simpleGrading (1 1 1)
);

edges
(
);

boundary
(
    leftWall   {{ type wall;  faces ((0 4 7 3)); }}
    rightWall  {{ type wall;  faces ((1 2 6 5)); }}
    lowerWall  {{ type wall;  faces ((0 1 5 4)); }}
    atmosphere {{ type patch; faces ((3 7 6 2)); }}
);

mergePatchPairs
(
);
"""


def prepare_case(dest: Path, n: int, end: float) -> None:
    """Copy the tutorial to ``dest`` (unpacking .gz files) and set mesh, end time and output."""
    shutil.copytree(TUTORIAL, dest)
    for gz in list(dest.rglob("*.gz")):
        with gzip.open(gz, "rb") as src, open(gz.with_suffix(""), "wb") as out:
            shutil.copyfileobj(src, out)
        gz.unlink()
    (dest / "system" / "blockMeshDict").write_text(block_mesh_dict(n))
    control = (dest / "system" / "controlDict").read_text()
    control = re.sub(r"^endTime\s+[^;]+;", f"endTime         {end};", control, flags=re.M)
    control = re.sub(r"^writeInterval\s+[^;]+;", f"writeInterval   {WRITE_INTERVAL};", control, flags=re.M)
    control = re.sub(r"^\s*#sinclude\s+\"sampling\".*$", "", control, flags=re.M)  # gauges every step: off
    (dest / "system" / "controlDict").write_text(control)
    orig = dest / "0" / "alpha.water.orig"
    if orig.exists():
        shutil.copyfile(orig, dest / "0" / "alpha.water")


def _run_foam(app: str, case: Path) -> tuple[float, str]:
    env = dict(os.environ, WM_PROJECT_DIR=WM_PROJECT_DIR, OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    proc = subprocess.run([app, "-case", str(case)], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    (case / f"log.{app}").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        raise RuntimeError(f"{app} failed ({proc.returncode}):\n{(proc.stdout + proc.stderr)[-3000:]}")
    return wall, proc.stdout


def _children_cpu() -> float:
    import resource
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _without_child(share: float | None, child_cpu: float, wall: float) -> float | None:
    """CpuMonitor counts a child process's CPU as 'other processes': take the child's own share out."""
    if share is None or wall <= 0:
        return share
    return max(0.0, share - child_cpu / (wall * (os.cpu_count() or 1)))


def read_internal_field(path: Path, n_cells: int) -> np.ndarray:
    """The internalField values of an ASCII OpenFOAM volScalarField."""
    text = path.read_text()
    m = re.search(r"internalField\s+uniform\s+([-+0-9.eE]+)\s*;", text)
    if m:
        return np.full(n_cells, float(m.group(1)))
    m = re.search(r"internalField\s+nonuniform\s+List<scalar>\s*(\d+)\s*\((.*?)\)\s*;", text, flags=re.S)
    if not m:
        raise ValueError(f"no internalField in {path}")
    values = np.array(m.group(2).split(), dtype=float)
    assert values.size == int(m.group(1)) == n_cells, (values.size, n_cells)
    return values


def run_foam_case(case: Path) -> dict:
    """blockMesh, setFields and interFoam on a prepared case, serially; interFoam's wall and CPU time (s),
    the share of the machine other processes took meanwhile, its own clocks and its step count."""
    t_mesh, _ = _run_foam("blockMesh", case)
    t_set, _ = _run_foam("setFields", case)
    monitor = CpuMonitor()
    cpu0 = _children_cpu()
    wall, log = _run_foam("interFoam", case)
    cpu = _children_cpu() - cpu0
    clock = re.findall(r"ExecutionTime = ([0-9.eE+-]+) s\s+ClockTime = ([0-9.eE+-]+) s", log)
    return {"code": "interFoam", "wall_seconds": wall, "cpu_seconds": cpu,
            "execution_time": float(clock[-1][0]) if clock else None,
            "clock_time": float(clock[-1][1]) if clock else None,
            "steps": len(re.findall(r"^Time = ", log, flags=re.M)),
            "blockMesh_seconds": t_mesh, "setFields_seconds": t_set,
            "foreign_cpu_share": _without_child(monitor.foreign_share(), cpu, wall)}


def run_interfoam(n: int, end: float, workdir: Path) -> dict:
    case = workdir / f"interFoam-{n}"
    prepare_case(case, n, end)
    run = run_foam_case(case)
    dx = BOX / n
    times, fronts = [], []
    for d in case.iterdir():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if not (d / "alpha.water").exists():
            continue
        alpha = read_internal_field(d / "alpha.water", n * n).reshape(n, n)  # blockMesh: x fastest, then y
        times.append(t)
        fronts.append(front_of_row(alpha[0], dx))
    order = np.argsort(times)
    times, fronts = np.array(times)[order], np.array(fronts)[order]
    return dict(run, cells=[n, n], front_times=times.tolist(), front_m=fronts.tolist(),
                fronts=fronts_at(times, fronts))


# ----------------------------------------------------------------------------- hydroelastic
def our_case(n: int, end: float, particles: bool = False):
    """The built-in dam-break case resized to the tutorial's box, grid n x n, fluids and end time."""
    from hydroelastic.config.loader import builtin_case_text, validate_case

    data = tomllib.loads(builtin_case_text("dam-break"))
    data["name"] = f"bench-interfoam-{n}"
    data["domain"]["upper"] = [BOX, BOX]
    data["grid"]["dx"] = BOX / n
    data["time"]["end"] = end
    for fluid in data["fluids"]:
        if fluid["phase"] == "gas":
            fluid["density"], fluid["viscosity"] = 1.0, 1.48e-5   # nu 1.48e-5 m^2/s, as the tutorial
        else:
            fluid["density"], fluid["viscosity"] = 1000.0, 1.0e-3  # nu 1e-6 m^2/s
    data["regions"] = [{"phase": "liquid", "shape": "box", "lower": [0.0, 0.0], "upper": [A, HEIGHT]}]
    # the tutorial's walls: leftWall, rightWall and lowerWall are no-slip (the top stays a closed
    # free-slip lid here, where the tutorial's is open: 2a of compressible air above the column)
    for face in ("x_low", "x_high", "y_low"):
        data["boundaries"][face] = {"type": "wall", "slip": False}
    data["probes"] = [{"name": "front", "quantity": "liquid_front", "point": [0.0, 0.5 * BOX / n]},
                      {"name": "liquid_volume", "quantity": "liquid_volume"}]
    out = data.setdefault("output", {})
    out.update(interval=0.002, fields_interval=0, figures=False)
    if particles:
        data.setdefault("numerics", {})["free_surface_particles"] = True
    case = validate_case(data, label="bench_interfoam")
    assert tuple(case.cells[:2]) == (n, n), case.cells
    return case


def run_ours(n: int, end: float, workdir: Path, particles: bool = False) -> dict:
    from hydroelastic.io.series import read_series
    from hydroelastic.simulation import run_case

    case = our_case(n, end, particles)
    out = workdir / f"hydroelastic-{n}"
    monitor = CpuMonitor()
    t0, c0 = time.perf_counter(), time.process_time()
    summary = run_case(case, out, progress=False)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    foreign = monitor.foreign_share()
    import numba
    data = read_series(out / "series.csv")
    t, x = data["time"], data["front"]
    vol = data["liquid_volume"]
    return {"code": "hydroelastic", "cells": [n, n], "wall_seconds": wall, "cpu_seconds": cpu,
            "threads": numba.get_num_threads(),
            "steps": summary.get("steps") if isinstance(summary, dict) else None, "particles": particles,
            "foreign_cpu_share": foreign, "liquid_volume_change": float(np.max(np.abs(vol - vol[0])) / vol[0]),
            "front_times": t.tolist(), "front_m": x.tolist(), "fronts": fronts_at(t, x)}


def warm_up(workdir: Path, particles: bool) -> float:
    """Compile (or load from Numba's cache) every kernel of the run on a small grid; returns s."""
    t0 = time.perf_counter()
    run_ours(32, 0.02, workdir / "warm", particles)
    return time.perf_counter() - t0


# ----------------------------------------------------------------------------- main
def _pct(x):
    return "?" if x is None else f"{100 * x:.0f}%"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--install", action="store_true", help="apt-get install openfoam openfoam-examples first")
    ap.add_argument("--quick", action="store_true", help="one resolution, 64 x 64")
    ap.add_argument("--cells", type=int, nargs="+", default=None, help="cells per side (default 96 192)")
    ap.add_argument("--end", type=float, default=0.4, help="end time in s (default 0.4)")
    ap.add_argument("--particles", action="store_true", help="our run with free-surface particles on")
    ap.add_argument("--no-foam", action="store_true", help="only our solver")
    ap.add_argument("--smoke", action="store_true",
                    help=f"ours only, {SMOKE_CELLS} x {SMOKE_CELLS} to {SMOKE_END:g} s, no warm-up (for the tests)")
    ap.add_argument("--keep", metavar="DIR", help="keep the run folders here (default: a temporary folder)")
    ap.add_argument("--json", metavar="PATH", default=os.path.join(HERE, "results", "bench_interfoam.json"),
                    help="write the results as JSON here (default benchmarks/results/bench_interfoam.json)")
    args = ap.parse_args(argv)
    cells = args.cells or ([64] if args.quick else [96, 192])
    if args.smoke:
        cells, args.end = [SMOKE_CELLS], SMOKE_END
    if args.install:
        install_openfoam()
    why = "--smoke given" if args.smoke else "--no-foam given" if args.no_foam else have_openfoam()
    if why:
        print(f"interFoam not run: {why}", file=sys.stderr)

    import numba
    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "numba": numba.__version__, "numpy": np.__version__, "load_average_at_start": list(os.getloadavg()),
            "argv": sys.argv[1:], "interfoam": None if why else "OpenFOAM v1912 (Debian openfoam package)",
            "smoke": args.smoke, "end_s": args.end}
    tmp = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_interfoam_"))
    tmp.mkdir(parents=True, exist_ok=True)
    rows = []
    try:
        info["warmup_seconds"] = None if args.smoke else warm_up(tmp, args.particles)
        for n in cells:
            ours = run_ours(n, args.end, tmp, args.particles)
            print(f"  hydroelastic {n}x{n}: {ours['wall_seconds']:.1f} s", file=sys.stderr, flush=True)
            foam = None
            if not why:
                foam = run_interfoam(n, args.end, tmp)
                print(f"  interFoam {n}x{n}: {foam['wall_seconds']:.1f} s", file=sys.stderr, flush=True)
            rows.append({"cells": n, "hydroelastic": ours, "interFoam": foam,
                         "ratio_ours_over_interfoam": ours["wall_seconds"] / foam["wall_seconds"] if foam else None,
                         "cpu_ratio_ours_over_interfoam": ours["cpu_seconds"] / foam["cpu_seconds"] if foam else None})
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)

    print(f"\nDam break, 4a x 4a tank, a = {A} m, to t = {args.end} s; load {info['load_average_at_start'][0]:.2f} at start")
    print(f"{'cells':>9s} {'code':>12s} {'wall s':>8s} {'CPU s':>7s} {'steps':>6s} {'ms/step':>7s} {'others':>6s} "
          + " ".join(f"{'Z(T=' + format(t, 'g') + ')':>11s}" for t in TIMES))
    ref = martin_moyce()
    for r in rows:
        for code in ("hydroelastic", "interFoam"):
            x = r[code]
            if x is None:
                continue
            zs = " ".join(f"{x['fronts'][format(t, 'g')]['Z']:5.2f} ({100 * x['fronts'][format(t, 'g')]['deviation']:+3.0f}%)"
                          for t in TIMES)
            per = 1e3 * x["wall_seconds"] / x["steps"] if x["steps"] else float("nan")
            print(f"{r['cells']:>4d}x{r['cells']:<4d} {code:>12s} {x['wall_seconds']:8.1f} {x['cpu_seconds']:7.1f} "
                  f"{x['steps'] or 0:6d} "
                  f"{per:7.2f} {_pct(x['foreign_cpu_share']):>6s} {zs}")
        if r["ratio_ours_over_interfoam"] is not None:
            ok = "meets" if r["ratio_ours_over_interfoam"] <= 0.5 else "misses"
            print(f"{'':>9s} ratio ours / interFoam = {r['ratio_ours_over_interfoam']:.2f} wall (target <= 0.5: {ok}), "
                  f"{r['cpu_ratio_ours_over_interfoam']:.2f} CPU time")
    print(f"{'':>9s} {'Martin&Moyce':>12s} {'':>8s} {'':>7s} {'':>6s} {'':>7s} {'':>6s} "
          + " ".join(f"{float(np.interp(t, ref[:, 0], ref[:, 1])):5.2f}      " for t in TIMES))
    print("Z = x_front / a at T = t sqrt(2 g / a) (deviation from Martin & Moyce); CPU s: the process's CPU time "
          "(less sensitive to other jobs than the wall time); others: CPU share of other processes")
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"benchmark": "interfoam", "machine": info, "results": rows}, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
