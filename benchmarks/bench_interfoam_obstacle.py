#!/usr/bin/env python
"""The dam break over an obstacle side by side with OpenFOAM's interFoam: wall time, steps, gas speed, volume, snapshots.

The peer is OpenFOAM v1912 as Debian packages it (``openfoam``, ``openfoam-examples``), installed by
``--install`` (``apt-get``; see ``bench_interfoam.py``); it is not a dependency of the project.

**Problem.** The tutorial ``multiphase/interFoam/laminar/damBreak`` as it ships, obstacle and all, to
t = 1 s, at its own resolution and at twice it (each block's cell counts doubled: 46 x 50 and 92 x 100
cells, graded blocks); ours is the built-in case ``dam-break-obstacle`` (the same geometry and fluids on
a uniform grid of 46 x 46 and 92 x 92 cells, the library's defaults, no surface tension). interFoam keeps
the tutorial's settings (maxCo 1, maxAlphaCo 1, MULES, PIMPLE, surface tension 0.07 N/m) and writes its
fields every 0.01 s; ours writes its fields every 0.01 s too.

For each code and resolution: the wall time of the solver process, the steps, the largest speed in the
gas (cells with liquid fraction below 0.5) over the written times with where and when it occurs, the
liquid volume's largest relative change, and a figure of the liquid fraction of both at t = 0.2, 0.4,
0.6 and 0.8 s (``benchmarks/results/bench_interfoam_obstacle_<cells>.png``). A run of ours whose step
falls below 1e-6 s (``time.min_dt``) is reported as stalled at that time instead of waited for.

    python benchmarks/bench_interfoam_obstacle.py --install     # once (root; apt)
    python benchmarks/bench_interfoam_obstacle.py               # 1x and 2x the tutorial's resolution
    python benchmarks/bench_interfoam_obstacle.py --scale 1     # the tutorial's only
    python benchmarks/bench_interfoam_obstacle.py --smoke --json out.json   # ours only, 23 x 23 to 0.1 s

``--smoke`` runs our side alone (interFoam is not looked for; its entries are null) on half the
tutorial's resolution, 23 x 23 cells, to 0.1 s, fields every 0.01 s, and draws no figure (``--scale``
is ignored): it checks that the script works, its numbers mean nothing.

Writes ``benchmarks/results/bench_interfoam_obstacle.json`` (or ``--json PATH``).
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
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from bench_interfoam import _run_foam, have_openfoam, install_openfoam, read_internal_field  # noqa: E402

TUTORIAL = Path("/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/damBreak/damBreak")
BOX = 0.584                 # m, the tank (4 x 0.146)
END = 1.0                   # s
WRITE = 0.01                # s, both codes' field output
SNAPSHOTS = (0.2, 0.4, 0.6, 0.8)
MIN_DT = 1e-6               # s: our step below this is a stall, reported rather than waited for
SMOKE_CELLS = 23            # --smoke: 23 x 23 cells (half the tutorial's 46)
SMOKE_END = 0.1             # s, --smoke's end time


# ----------------------------------------------------------------------------- interFoam
def prepare_foam(dest: Path, scale: int) -> None:
    """The tutorial in ``dest``: its blocks' cell counts times ``scale``, to END, fields every WRITE s."""
    shutil.copytree(TUTORIAL, dest)
    for gz in list(dest.rglob("*.gz")):
        with gzip.open(gz, "rb") as src, open(gz.with_suffix(""), "wb") as out:
            shutil.copyfileobj(src, out)
        gz.unlink()
    mesh = (dest / "system" / "blockMeshDict").read_text()
    mesh = re.sub(r"\((\d+) (\d+) 1\)", lambda m: f"({scale * int(m.group(1))} {scale * int(m.group(2))} 1)", mesh)
    (dest / "system" / "blockMeshDict").write_text(mesh)
    control = (dest / "system" / "controlDict").read_text()
    control = re.sub(r"^endTime\s+[^;]+;", f"endTime         {END};", control, flags=re.M)
    control = re.sub(r"^writeInterval\s+[^;]+;", f"writeInterval   {WRITE};", control, flags=re.M)
    control = re.sub(r"^\s*#sinclude\s+\"sampling\".*$", "", control, flags=re.M)
    (dest / "system" / "controlDict").write_text(control)
    orig = dest / "0" / "alpha.water.orig"
    if orig.exists():
        shutil.copyfile(orig, dest / "0" / "alpha.water")


def read_vectors(path: Path, n: int) -> np.ndarray:
    """The internalField of an ASCII volVectorField, (n, 3)."""
    text = path.read_text()
    m = re.search(r"internalField\s+uniform\s+\(([^)]*)\)\s*;", text)
    if m:
        return np.tile(np.array(m.group(1).split(), dtype=float), (n, 1))
    m = re.search(r"internalField\s+nonuniform\s+List<vector>\s*(\d+)\s*\((.*?)\)\s*;", text, flags=re.S)
    values = np.array(re.sub(r"[()]", " ", m.group(2)).split(), dtype=float).reshape(-1, 3)
    assert len(values) == n, (len(values), n)
    return values


def run_foam(scale: int, workdir: Path) -> dict:
    case = workdir / f"interFoam-x{scale}"
    prepare_foam(case, scale)
    _run_foam("blockMesh", case)
    _run_foam("setFields", case)
    wall, log = _run_foam("interFoam", case)
    steps = len(re.findall(r"^Time = ", log, flags=re.M))
    env = dict(os.environ, WM_PROJECT_DIR="/usr/share/openfoam")
    import subprocess
    subprocess.run(["postProcess", "-case", str(case), "-func", "writeCellCentres", "-time", "0"],
                   capture_output=True, env=env, check=True)
    subprocess.run(["postProcess", "-case", str(case), "-func", "writeCellVolumes", "-time", "0"],
                   capture_output=True, env=env, check=True)
    n = int(re.search(r"nCells:\s*(\d+)", (case / "log.blockMesh").read_text()).group(1)) \
        if re.search(r"nCells:\s*(\d+)", (case / "log.blockMesh").read_text()) else None
    centres_file = next(p for p in (case / "0").iterdir() if p.name in ("C", "cellCentres"))
    text = centres_file.read_text()
    n = n or int(re.search(r"List<vector>\s*(\d+)", text).group(1))
    centres = read_vectors(centres_file, n)[:, :2]
    volumes = read_internal_field(case / "0" / "V", n)
    frames = {}
    for d in case.iterdir():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if (d / "alpha.water").exists() and (d / "U").exists():
            frames[t] = (read_internal_field(d / "alpha.water", n), read_vectors(d / "U", n)[:, :2])
    return {"code": "interFoam", "cells": n, "wall_seconds": wall, "steps": steps, "reached_s": max(frames),
            **_frames_summary(frames, centres, volumes), "_frames": frames, "_centres": centres}


# ----------------------------------------------------------------------------- hydroelastic
def run_ours(scale: int, workdir: Path, cells: int | None = None, end: float | None = None) -> dict:
    """Our run at ``scale`` times the tutorial's 46 cells across (or ``cells`` across), to END (or ``end``)."""
    from hydroelastic.config.loader import load_case
    from hydroelastic.io.vtk import field_files, read_vti
    from hydroelastic.simulation import DivergedError, run_case

    n = cells or 46 * scale
    overrides = [f"grid.dx={BOX / n!r}", f"output.fields_interval={WRITE}", "output.figures=false",
                 f"time.min_dt={MIN_DT}"]
    if end is not None:
        overrides.append(f"time.end={end!r}")
    case = load_case("dam-break-obstacle", overrides)
    out = workdir / f"hydroelastic-x{scale}"
    t0 = time.perf_counter()
    stalled = None
    try:
        summary = run_case(case, out, progress=False)
    except DivergedError as exc:
        summary, stalled = {}, str(exc)
    wall = time.perf_counter() - t0
    frames, centres, volumes = {}, None, None
    for t, f in field_files(out):
        origin, spacing, cells, fields = read_vti(f)
        if centres is None:
            i, j = np.meshgrid(np.arange(cells[0]), np.arange(cells[1]), indexing="ij")
            centres = np.column_stack([(origin[0] + (i.ravel() + 0.5) * spacing[0]),
                                       (origin[1] + (j.ravel() + 0.5) * spacing[1])])
            volumes = np.full(len(centres), spacing[0] * spacing[1])
        frames[float(t)] = (fields["phi_liquid"][:, :, 0].ravel(), fields["velocity"][:, :, 0, :2].reshape(-1, 2))
    steps = summary.get("time_step", {})
    return {"code": "hydroelastic", "cells": n * n, "wall_seconds": wall, "steps": summary.get("steps"),
            "stalled": stalled, "reached_s": max(frames) if frames else 0.0, "time_step": steps,
            **_frames_summary(frames, centres, volumes), "_frames": frames, "_centres": centres}


# ----------------------------------------------------------------------------- both
def _frames_summary(frames: dict, centres: np.ndarray, volumes: np.ndarray) -> dict:
    """Largest gas speed (where, when) and the liquid volume's largest relative change over the frames."""
    best = (0.0, None, None)
    vol = []
    for t in sorted(frames):
        alpha, u = frames[t]
        speed = np.linalg.norm(u, axis=1)
        gas = alpha < 0.5
        if gas.any():
            k = int(np.argmax(np.where(gas, speed, -1.0)))
            if speed[k] > best[0]:
                best = (float(speed[k]), float(t), centres[k].tolist())
        vol.append(float(np.sum(alpha * volumes)))
    vol = np.array(vol)
    return {"gas_speed_max": best[0], "gas_speed_max_time_s": best[1], "gas_speed_max_at_m": best[2],
            "liquid_volume_change": float(np.max(np.abs(vol / vol[0] - 1.0))) if len(vol) else None}


def snapshots(ours: dict, foam: dict | None, path: Path) -> None:
    """Liquid fraction of both codes at SNAPSHOTS, one row each."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [r for r in (ours, foam) if r is not None]
    fig, axes = plt.subplots(len(rows), len(SNAPSHOTS), figsize=(3.2 * len(SNAPSHOTS), 3.3 * len(rows)),
                             squeeze=False, layout="constrained")
    for row, run in zip(axes, rows):
        for ax, t in zip(row, SNAPSHOTS):
            near = [s for s in run["_frames"] if abs(s - t) < 0.5 * WRITE]
            if near:
                alpha, _ = run["_frames"][near[0]]
                c = run["_centres"]
                ax.tricontourf(c[:, 0], c[:, 1], np.clip(alpha, 0.0, 1.0), levels=np.linspace(0.0, 1.0 + 1e-9, 11),
                               cmap="Blues")
            else:
                ax.text(0.5, 0.5, "not reached", ha="center", va="center", transform=ax.transAxes)
            ax.add_patch(plt.Rectangle((0.292, 0.0), 0.024, 0.048, color="0.4"))
            ax.set_xlim(0, BOX); ax.set_ylim(0, BOX); ax.set_aspect("equal")
            ax.set_title(f"{run['code']}, t = {t:g} s", fontsize=9)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--install", action="store_true", help="apt-get install openfoam openfoam-examples first")
    ap.add_argument("--scale", type=int, nargs="+", default=[1, 2], help="resolutions, times the tutorial's")
    ap.add_argument("--no-foam", action="store_true", help="only our solver")
    ap.add_argument("--smoke", action="store_true",
                    help=f"ours only, {SMOKE_CELLS} x {SMOKE_CELLS} to {SMOKE_END:g} s, no figure (for the tests)")
    ap.add_argument("--json", metavar="PATH",
                    default=os.path.join(HERE, "results", "bench_interfoam_obstacle.json"))
    args = ap.parse_args(argv)
    if args.smoke:
        args.scale = [1]
    if args.install:
        install_openfoam()
    why = "--smoke given" if args.smoke else "--no-foam given" if args.no_foam else have_openfoam()
    if not why and not TUTORIAL.is_dir():
        why = f"tutorial {TUTORIAL} missing"
    if why:
        print(f"interFoam not run: {why}", file=sys.stderr)
    results = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_obstacle_"))
    if not args.smoke:  # the figures go there
        os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
    try:
        for scale in args.scale:
            if args.smoke:
                ours = run_ours(scale, tmp, cells=SMOKE_CELLS, end=SMOKE_END)
            else:
                ours = run_ours(scale, tmp)
            foam = None if why else run_foam(scale, tmp)
            if not args.smoke:
                snapshots(ours, foam, Path(HERE) / "results" / f"bench_interfoam_obstacle_x{scale}.png")
            row = {"scale": SMOKE_CELLS / 46 if args.smoke else scale,
                   "hydroelastic": {k: v for k, v in ours.items() if not k.startswith("_")},
                   "interFoam": None if foam is None else {k: v for k, v in foam.items() if not k.startswith("_")}}
            if foam:
                row["wall_ratio_ours_over_interfoam"] = ours["wall_seconds"] / foam["wall_seconds"]
                row["gas_speed_ratio_ours_over_interfoam"] = ours["gas_speed_max"] / foam["gas_speed_max"]
            results.append(row)
            for code in ("hydroelastic", "interFoam"):
                r = row[code]
                if r is None:
                    continue
                print(f"x{row['scale']:g} {code:>12s}: {r['wall_seconds']:7.1f} s wall, {r['steps']} steps, reached "
                      f"{r['reached_s']:.3f} s{' (STALLED)' if r.get('stalled') else ''}; gas speed max "
                      f"{r['gas_speed_max']:.2f} m/s at t = {r['gas_speed_max_time_s']} s, {r['gas_speed_max_at_m']};"
                      f" liquid volume change {100 * (r['liquid_volume_change'] or 0):.2f} %")
            if foam:
                print(f"x{scale} ratio ours / interFoam: wall {row['wall_ratio_ours_over_interfoam']:.2f} "
                      f"(target <= 0.5), gas speed {row['gas_speed_ratio_ours_over_interfoam']:.2f} (target <= 1.5)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "cpu_count": os.cpu_count(), "load_average_at_end": list(os.getloadavg()), "smoke": args.smoke,
            "end_s": SMOKE_END if args.smoke else END}
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump({"benchmark": "interfoam-obstacle", "machine": info, "results": results}, fh, indent=2)
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
