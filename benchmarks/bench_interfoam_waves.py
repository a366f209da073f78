#!/usr/bin/env python
"""A regular wave in a flume side by side with OpenFOAM's interFoam: wall time, wave heights, reflection.

The peer is OpenFOAM v1912 as Debian packages it (``openfoam``, ``openfoam-examples``; binaries in
/usr/bin, ``WM_PROJECT_DIR=/usr/share/openfoam``), installed by ``--install`` (``apt-get``; see
``bench_interfoam.py``); it is not a dependency of the project.

**Problem.** The tutorial ``multiphase/interFoam/laminar/waves/stokesV``: a flume 30 m long and 0.7 m
high, 750 x 70 cells of 0.04 m x 0.01 m (box cells 4:1), still water 0.4 m deep, a regular wave of
height H = 0.1 m and period T = 2 s ramped up over 4 s, water 1000 kg/m^3 (nu 1e-6 m^2/s) under air
1 kg/m^3 (nu 1.48e-5), to ``--end`` (default 12 s; the tutorial runs to 30 s).

* **interFoam**: the tutorial copied into a temporary folder, ``0.orig`` to ``0``, ``controlDict``'s
  ``endTime`` set, fields written only at the end, and its ``sets`` function object (8 vertical lines
  at every field write) replaced by a ``probes`` function object of ``alpha.water`` (see the gauges
  below); then ``blockMesh``, ``setFields`` and ``interFoam`` run **serially** (the tutorial's Allrun
  decomposes and runs in parallel). Its settings are the tutorial's: the StokesV wave model
  (``waveProperties``) at the inlet patch (x = 0) with active absorption, ``shallowWaterAbsorption``
  at the outlet patch (x = 30 m), a no-slip ground, an open top, maxCo = maxAlphaCo = 0.65, MULES with
  3 alpha sub-cycles, PIMPLE with 2 correctors, surface tension 0.07 N/m. The timed figure is the wall
  time of the ``interFoam`` process; its CPU time (``getrusage`` of the child) is recorded too.
* **hydroelastic**: the case file ``benchmarks/interfoam_waves.toml``, the same flume and cells
  (``grid.dx = [0.04, 0.01]``), water depth, fluids, ramp time and end time, run by
  ``hydroelastic.run`` (series every 0.02 s, no field files, no figures; one thread, as ``run`` uses
  below 250,000 cells), timed around that call (wall: ``perf_counter``; CPU: ``process_time``). A
  short run on a coarse grid first compiles (or loads) the Numba kernels, so compilation is not timed.

**What differs.** (1) *The wave theory*: interFoam's is Stokes V (fifth order); ours is
``stream-function`` (Fenton's fully nonlinear steady wave, the closest of our theories to Stokes V;
``stokes2`` is double-crested at this Ursell number), with H = 0.1 m, T = 2 s, d = 0.4 m: lambda =
3.79 m. (2) *Wave making and absorption*: interFoam makes the wave at its x = 0 boundary and absorbs it
at both end boundaries, so its whole 30 m carry waves; ours relaxes the field towards the theory in
zones inside the flume, generation over the first wavelength (0-3.79 m) and absorption over the last
two (22.41-30 m): our working section is 3.79-22.41 m, and only gauges in it are compared (interFoam's
flume is free of its absorption there too, the absorption being at its end boundaries). (3) The time
step: interFoam maxCo 0.65; ours CFL 0.25 and at most 0.01 s (the built-in wave-tank's). (4) No surface
tension in ours; our top is an outflow boundary and our ends free-slip walls behind the zones.

**Gauges.** At x = 2, 4, ..., 22 m and 10.95 m (a quarter wavelength, 0.250 lambda, downstream of
10 m). The elevation at a gauge is the liquid column's height above the still-water level for both
codes: ours the case's ``surface_elevation`` probes (sum of the liquid fraction times dz up each column
of cells, linear between the two columns of cell centres around x); interFoam's the same sum over its
``alpha.water`` (clipped to [0, 1]) in the same two columns (probes at the 70 cell centres of each, written at the first
step after every 0.02 s), with the same weights. (interFoam's ``interfaceHeight`` function object,
which gives the same figure, is not in v1912: "Unknown function type interfaceHeight".)

**Measured.** At each gauge the mean zero-up-crossing height and period of the last ``--periods``
(default 2) waves before the end (``hydroelastic.waves.analysis.wave_height_period``, with the period
as the guess) against the theory's H = 0.1 m and T = 2 s; a gauge is marked *developed* when the front
of the fully ramped wave (the ramp time plus x over the linear group velocity, 1.63 m/s) reached it
at least those periods before the end (otherwise its waves are still growing there). The reflection
coefficient of each code from the gauges at 10 m and 10.95 m over the same periods (Goda & Suzuki,
``incident_reflected``).

    python benchmarks/bench_interfoam_waves.py --install     # once (root; apt)
    python benchmarks/bench_interfoam_waves.py               # to 12 s
    python benchmarks/bench_interfoam_waves.py --end 20 --periods 3
    python benchmarks/bench_interfoam_waves.py --smoke       # ours only, 0.08 x 0.02 m cells, to 1 s

Writes ``benchmarks/results/bench_interfoam_waves.json`` (or ``--json PATH``) and, with matplotlib, a
figure of the gauge records next to it (``.png``).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import gzip
import json
import math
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
from _common import CpuMonitor  # noqa: E402
from bench_interfoam import have_openfoam, install_openfoam, run_foam_case  # noqa: E402

TUTORIAL = Path("/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/waves/stokesV")
CASE = Path(HERE) / "interfoam_waves.toml"
LENGTH, TOP = 30.0, 0.7          # m, the flume
DX, DZ = 0.04, 0.01              # m, the cells (750 x 70)
NZ = 70
Y_MID = 0.02                     # m, the middle of the tutorial's one cell across (0.04 m)
DEPTH = 0.4                      # m
H, T = 0.1, 2.0                  # m, s
RAMP = 4.0                       # s
GAUGES = tuple(2.0 * i for i in range(1, 12)) + (10.95,)  # m
PAIR = (10.0, 10.95)             # m, the two gauges of the reflection coefficient
SAMPLE = 0.02                    # s, interFoam's probe interval (ours: output.interval)
SMOKE_DX = [0.08, 0.02]          # m
SMOKE_END = 1.0                  # s


def gauge_name(x: float) -> str:
    """Our probe's name for the gauge at x (the case file's)."""
    return f"eta_{x:g}"


def columns(x: float, dx: float = DX, n: int = int(round(LENGTH / DX))) -> tuple[tuple[int, float], tuple[int, float]]:
    """The two columns of cell centres around x and their weights, as our ``surface_elevation`` probe takes them."""
    s = x / dx - 0.5
    i = int(np.clip(np.floor(s), 0, n - 2))
    f = float(np.clip(s - i, 0.0, 1.0))
    return (i, 1.0 - f), (i + 1, f)


# ----------------------------------------------------------------------------- the wave
def target_wave():
    """Our stream-function wave of the tutorial's height, period and depth."""
    from hydroelastic.waves.theory import make_wave
    return make_wave("stream-function", H, DEPTH, period=T, gravity=9.81)


def group_velocity(wavelength: float, depth: float = DEPTH, g: float = 9.81) -> float:
    """Linear group velocity (m/s) of the wavelength at the depth."""
    k = 2 * math.pi / wavelength
    c = math.sqrt(g / k * math.tanh(k * depth))
    return 0.5 * c * (1 + 2 * k * depth / math.sinh(2 * k * depth))


def analyse(t: np.ndarray, etas: dict[float, np.ndarray], wave, periods: int, end: float) -> dict:
    """Per gauge the zero-up-crossing height and period of the last ``periods`` waves; the reflection."""
    from hydroelastic.waves.analysis import incident_reflected, wave_height_period
    cg = group_velocity(wave.length)
    gen_end, abs_start = wave.length, LENGTH - 2.0 * wave.length
    gauges = {}
    for x, eta in sorted(etas.items()):
        row = {"x_m": x, "in_working_section": gen_end <= x <= abs_start,
               "developed": end - periods * T >= RAMP + x / cg}
        try:
            s = wave_height_period(t, eta, periods, period_guess=wave.absolute_period)
            row.update(height_m=s.height, height_std_m=s.height_std, period_s=s.period,
                       height_error=s.height / wave.height - 1.0, period_error=s.period / wave.absolute_period - 1.0)
        except ValueError as error:
            row["error"] = str(error)
        gauges[f"{x:g}"] = row
    a, b = PAIR
    refl = {"gauges_m": list(PAIR), "spacing_wavelengths": (b - a) / wave.length}
    try:
        r = incident_reflected(t, etas[a], etas[b], b - a, wave.length, wave.absolute_period, periods)
        refl.update(incident_m=r.incident, reflected_m=r.reflected, coefficient=r.coefficient)
    except ValueError as error:
        refl["error"] = str(error)
    return {"gauges": gauges, "reflection": refl}


# ----------------------------------------------------------------------------- interFoam
def probes_block() -> tuple[str, list[int]]:
    """The ``functions`` entry: alpha.water at the cell centres of the two columns around every gauge."""
    xs = sorted({i for x in GAUGES for i, _ in columns(x)})
    points = "\n".join(f"            ({(i + 0.5) * DX:.6g} {Y_MID} {(j + 0.5) * DZ:.6g})"
                       for i in xs for j in range(NZ))
    return f"""functions
{{
    gauges
    {{
        type            probes;
        libs            ("libsampling.so");
        writeControl    runTime;
        writeInterval   {SAMPLE};
        fields          (alpha.water);
        probeLocations
        (
{points}
        );
    }}
}}

// ************************************************************************* //
""", xs


def prepare_foam(dest: Path, end: float) -> list[int]:
    """The tutorial in ``dest``, serial, to ``end``, fields only at the end, the gauge probes; their columns."""
    shutil.copytree(TUTORIAL, dest)
    for gz in list(dest.rglob("*.gz")):
        with gzip.open(gz, "rb") as src, open(gz.with_suffix(""), "wb") as out:
            shutil.copyfileobj(src, out)
        gz.unlink()
    if (dest / "0.orig").is_dir() and not (dest / "0").exists():
        shutil.copytree(dest / "0.orig", dest / "0")          # Allrun's restore0Dir
    control = (dest / "system" / "controlDict").read_text()
    control = re.sub(r"^endTime\s+[^;]+;", f"endTime         {end:g};", control, flags=re.M)
    control = re.sub(r"^writeInterval\s+[^;]+;", f"writeInterval   {end:g};", control, flags=re.M)
    block, xs = probes_block()
    head, found, _ = control.partition("\nfunctions")
    if not found:
        raise RuntimeError("the tutorial's controlDict has no functions block")
    (dest / "system" / "controlDict").write_text(head + "\n" + block)
    return xs


def read_probes(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(times, values (n_times, n_probes)) of an OpenFOAM v1912 scalar probes file."""
    rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    data = np.array(rows, dtype=float)
    return data[:, 0], data[:, 1:]


def foam_elevations(case: Path, xs: list[int]) -> tuple[np.ndarray, dict[float, np.ndarray]]:
    """The elevation at every gauge from the probes: the column sums of alpha dz, weighted as ours."""
    t, alpha = read_probes(case / "postProcessing" / "gauges" / "0" / "alpha.water")
    alpha = np.clip(alpha, 0.0, 1.0).reshape(t.size, len(xs), NZ)
    height = {i: alpha[:, n, :].sum(axis=1) * DZ for n, i in enumerate(xs)}
    etas = {x: sum(w * height[i] for i, w in columns(x)) - DEPTH for x in GAUGES}
    return t, etas


def run_interfoam(end: float, workdir: Path) -> dict:
    case = workdir / "interFoam"
    xs = prepare_foam(case, end)
    run = run_foam_case(case)
    t, etas = foam_elevations(case, xs)
    return dict(run, cells=[750, 1, 70], time=t, eta=etas)


# ----------------------------------------------------------------------------- hydroelastic
def our_case(end: float, smoke: bool = False):
    import hydroelastic
    overrides = {"time.end": end}
    if smoke:
        overrides["grid.dx"] = SMOKE_DX
    return hydroelastic.load_case(CASE, overrides)


def run_threads(case) -> int:
    """The kernel threads ``run`` uses for the case (``simulation.run_case``'s rule: one below 250,000 cells)."""
    import numba

    from hydroelastic.backend import SERIAL_BELOW_CELLS
    if case.numerics.threads is not None:
        return case.numerics.threads
    return 1 if math.prod(case.cells) < SERIAL_BELOW_CELLS else numba.get_num_threads()


def run_ours(end: float, workdir: Path, smoke: bool = False, label: str = "hydroelastic") -> dict:
    import hydroelastic
    case = our_case(end, smoke)
    out = workdir / label
    monitor = CpuMonitor()
    t0, c0 = time.perf_counter(), time.process_time()
    result = hydroelastic.run(case, out)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    foreign = monitor.foreign_share()
    series, summary = result.series, result.summary
    t = np.asarray(series["time"], dtype=float)
    etas = {x: np.asarray(series[gauge_name(x)], dtype=float) for x in GAUGES}
    vol = np.asarray(series["liquid_volume"], dtype=float)
    ts = summary.get("time_step", {})
    return {"code": "hydroelastic", "cells": list(case.cells[:2]), "spacing_m": list(case.spacing[:2]),
            "wall_seconds": wall, "cpu_seconds": cpu, "loop_wall_seconds": summary.get("wall_seconds"),
            "threads": run_threads(case), "steps": summary.get("steps"),
            "time_step_median_s": ts.get("median_s"), "time_step_limited_by": ts.get("limited_by"),
            "pressure_iterations_mean": summary.get("pressure_iterations_mean"),
            "phase_seconds": summary.get("phase_seconds"), "foreign_cpu_share": foreign,
            "liquid_volume_change": float((vol[-1] - vol[0]) / vol[0]), "time": t, "eta": etas}


def warm_up(workdir: Path) -> float:
    """Compile (or load from Numba's cache) every kernel of the run on the coarse grid; returns s."""
    t0 = time.perf_counter()
    run_ours(0.05, workdir, smoke=True, label="warm")
    return time.perf_counter() - t0


# ----------------------------------------------------------------------------- figure
def figure(rows: dict, wave, path: Path, end: float) -> Path | None:
    """The records at a few gauges, both codes and the theory (last 8 s)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    xs = [x for x in (2.0, 6.0, 10.0, 14.0, 18.0, 22.0)]
    fig, axes = plt.subplots(len(xs), 1, figsize=(9, 1.6 * len(xs) + 0.6), sharex=True)
    for ax, x in zip(axes, xs):
        for code, style in (("hydroelastic", "-"), ("interFoam", "-")):
            r = rows.get(code)
            if r is not None:
                ax.plot(r["time"], r["eta"][x], style, lw=1.0, label=code)
        tt = np.linspace(max(0.0, end - 8.0), end, 400)
        ax.plot(tt, wave.elevation(np.full(tt.size, x), tt), "k--", lw=0.7, label="stream-function theory")
        ax.set_ylabel(f"x = {x:g} m", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3, loc="upper left")
    axes[0].set_title(f"surface elevation (m), H = {H} m, T = {T} s, d = {DEPTH} m", fontsize=10)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- main
def _pct(x):
    return "?" if x is None else f"{100 * x:.0f}%"


def _h(g: dict | None) -> str:
    if g is None:
        return "-"
    if "error" in g:
        return "n/a"
    return f"{g['height_m']:.4f} ({100 * g['height_error']:+.1f}%)"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--install", action="store_true", help="apt-get install openfoam openfoam-examples first")
    ap.add_argument("--end", type=float, default=12.0, help="end time in s (default 12)")
    ap.add_argument("--periods", type=int, default=2, help="waves analysed before the end (default 2)")
    ap.add_argument("--smoke", action="store_true",
                    help=f"ours only, cells {SMOKE_DX[0]} x {SMOKE_DX[1]} m, to {SMOKE_END:g} s, no warm-up (for the tests)")
    ap.add_argument("--no-foam", action="store_true", help="only our solver")
    ap.add_argument("--no-plot", action="store_true", help="no figure")
    ap.add_argument("--keep", metavar="DIR", help="keep the run folders here (default: a temporary folder)")
    ap.add_argument("--json", metavar="PATH", default=os.path.join(HERE, "results", "bench_interfoam_waves.json"),
                    help="write the results as JSON here (default benchmarks/results/bench_interfoam_waves.json)")
    args = ap.parse_args(argv)
    end = SMOKE_END if args.smoke else args.end
    if args.install:
        install_openfoam()
    why = "--smoke given" if args.smoke else "--no-foam given" if args.no_foam else have_openfoam()
    if why is None and not TUTORIAL.is_dir():
        why = f"tutorial {TUTORIAL} missing (apt-get install openfoam-examples)"
    if why:
        print(f"interFoam not run: {why}", file=sys.stderr)

    import numba
    wave = target_wave()
    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "numba": numba.__version__, "numpy": np.__version__, "load_average_at_start": list(os.getloadavg()),
            "argv": sys.argv[1:] if argv is None else list(argv),
            "interfoam": None if why else "OpenFOAM v1912 (Debian openfoam package)"}
    settings = {"end_s": end, "periods_analysed": args.periods, "smoke": args.smoke, "case": os.path.relpath(CASE, HERE),
                "theory": {"ours": "stream-function", "interFoam": "StokesV", "height_m": wave.height,
                           "period_s": wave.absolute_period, "depth_m": DEPTH, "wavelength_m": wave.length,
                           "group_velocity_m_s": group_velocity(wave.length)},
                "ramp_time_s": RAMP, "our_generation_zone_m": [0.0, wave.length],
                "our_absorption_zone_m": [LENGTH - 2 * wave.length, LENGTH]}
    tmp = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_interfoam_waves_"))
    tmp.mkdir(parents=True, exist_ok=True)
    runs = {}
    try:
        info["warmup_seconds"] = None if args.smoke else warm_up(tmp)
        runs["hydroelastic"] = run_ours(end, tmp, smoke=args.smoke)
        print(f"  hydroelastic: {runs['hydroelastic']['wall_seconds']:.1f} s", file=sys.stderr, flush=True)
        if not why:
            runs["interFoam"] = run_interfoam(end, tmp)
            print(f"  interFoam: {runs['interFoam']['wall_seconds']:.1f} s", file=sys.stderr, flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)

    analysis = {code: analyse(r["time"], r["eta"], wave, args.periods, end) for code, r in runs.items()}
    ours, foam = runs["hydroelastic"], runs.get("interFoam")
    ratio = ours["wall_seconds"] / foam["wall_seconds"] if foam else None
    cpu_ratio = ours["cpu_seconds"] / foam["cpu_seconds"] if foam else None
    gauges = []
    for x in GAUGES:
        key = f"{x:g}"
        a = analysis["hydroelastic"]["gauges"][key]
        gauges.append({"x_m": x, "in_working_section": a["in_working_section"], "developed": a["developed"],
                       "theory_height_m": wave.height,
                       **{code: {k: v for k, v in analysis[code]["gauges"][key].items()
                                 if k not in ("x_m", "in_working_section", "developed")} for code in analysis}})
    gauges.sort(key=lambda g: g["x_m"])
    reflection = {code: analysis[code]["reflection"] for code in analysis}

    compact = {}  # the gauge records, one line each in the JSON file

    def record(r):
        if r is None:
            return None
        recs = {"time_s": r["time"], **{f"{x:g}": r["eta"][x] for x in GAUGES}}
        out = {}
        for key, values in recs.items():
            tag = f"@@{r['code']}:{key}@@"
            compact[tag] = json.dumps([float(f"{v:.7g}") for v in values])
            out[key] = tag
        return {**{k: v for k, v in r.items() if k not in ("time", "eta")}, "records": out}

    (nx, nz), (hx, hz) = ours["cells"], ours["spacing_m"]
    print(f"\nWave flume 30 m x 0.7 m, {nx} x {nz} cells of {hx:g} x {hz:g} m, H = {H} m, T = {T} s, d = {DEPTH} m, "
          f"to t = {end:g} s; load {info['load_average_at_start'][0]:.2f} at start")
    print(f"{'code':>12s} {'wall s':>8s} {'CPU s':>7s} {'steps':>6s} {'ms/step':>7s} {'others':>6s}")
    for code, r in runs.items():
        per = 1e3 * r["wall_seconds"] / r["steps"] if r["steps"] else float("nan")
        print(f"{code:>12s} {r['wall_seconds']:8.1f} {r['cpu_seconds']:7.1f} {r['steps'] or 0:6d} {per:7.2f} "
              f"{_pct(r['foreign_cpu_share']):>6s}")
    if ratio is not None:
        ok = "meets" if ratio <= 0.5 else "misses"
        print(f"ratio ours / interFoam = {ratio:.2f} wall (target <= 0.5: {ok}), {cpu_ratio:.2f} CPU time")
    print(f"\nmean zero-up-crossing height of the last {args.periods} waves (theory {wave.height:g} m; "
          f"working section {wave.length:.2f}-{LENGTH - 2 * wave.length:.2f} m)")
    print(f"{'x m':>6s} {'section':>8s} {'developed':>9s} {'hydroelastic':>17s} {'interFoam':>17s}")
    for g in gauges:
        print(f"{g['x_m']:6.2f} {'work' if g['in_working_section'] else 'zone':>8s} {str(g['developed']):>9s} "
              f"{_h(g.get('hydroelastic')):>17s} {_h(g.get('interFoam')):>17s}")
    for code, r in reflection.items():
        text = r.get("error") or f"K_r = {r['coefficient']:.3f} (incident {r['incident_m']:.4f} m, reflected {r['reflected_m']:.4f} m)"
        print(f"reflection {code} from x = {PAIR[0]:g} and {PAIR[1]:g} m ({r['spacing_wavelengths']:.3f} lambda): {text}")

    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        result = {"benchmark": "interfoam_waves", "machine": info, "settings": settings,
                  "hydroelastic": record(ours), "interFoam": record(foam),
                  "ratio_ours_over_interfoam": ratio, "cpu_ratio_ours_over_interfoam": cpu_ratio,
                  "gauges": gauges, "reflection": reflection}
        text = json.dumps(result, indent=1, default=float)
        for tag, values in compact.items():
            text = text.replace(f'"{tag}"', values)
        with open(args.json, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
        print(f"wrote {args.json}")
        if not args.no_plot and not args.smoke:
            png = figure(runs, wave, Path(args.json).with_suffix(".png"), end)
            if png:
                print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
