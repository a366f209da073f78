#!/usr/bin/env python
"""Oscillating plate side by side with PySPH: wall time and first period against thin-plate theory.

The peer is PySPH 1.0b2 (``pip install pysph==1.0b2``) in its own virtual environment,
``benchmarks/.venv-pysph`` (git-ignored; never a dependency of the project).  ``--install``
creates it and builds PySPH there (several minutes: Cython and C++ compilation).  Its
build needs numpy < 2, Cython < 3.1, mako, compyle and cyarray, and has to be built without
build isolation (``--no-build-isolation``) so that it finds them.

**Problem.** Gray, Monaghan & Swift's (2001) cantilever: a rubber plate (rho 1000 kg/m^3,
E = 2 MPa, nu = 0.3975) of free length L = 0.2 m and thickness H = 0.02 m, clamped over
L/4, started in its first bending mode by the beam-theory velocity profile with edge
speed V_f c0 (V_f = 0.05), to t = ``--tf`` (0.3 s: about 1.2 periods).  Particle spacing
0.002 m, h = 1.3 spacings, cubic spline.  Thin-plate (plane-strain) theory gives the first
period 0.2541 s (``hydroelastic.verification.solid.plate_theory``).

* **PySPH**: its example ``solid_mech.oscillating_plate`` as it ships (L, H, dx = 0.002,
  V_f = 0.05 read from its source after the install), run as
  ``pysph run solid_mech.oscillating_plate --tf 0.3 --openmp --pfreq 100`` with
  ``OMP_NUM_THREADS=2`` and ``OMP_WAIT_POLICY=PASSIVE`` (the setting hydroelastic's backend
  makes for itself; with libgomp's default spin-waiting PySPH ran 13x slower here while other
  jobs shared the two cores; ``--omp-wait-policy default`` restores it): 11 particles across
  the thickness (rows at y = -H/2 ... H/2, so the lattice spans H + dx), 3 layers of fixed wall particles around the clamped part,
  about 1,600 particles, fixed dt = 1e-5 s, XSPH 0.5, artificial stress 0.3.  Its own
  reported run time (``Run took: ... secs`` in its log, the solver loop only) is the timed
  figure; a first ``--tf 1e-4`` run generates and compiles the code (cached in
  ~/.pysph), so compilation is not in it.  The tip particle's y (its ``amplitude_idx``)
  is read back from every output file (every 100 steps, 1 ms).
* **hydroelastic**: ``verification.solid.run_plate(10, 0.05)`` to the same end time: 10
  particles across H (cell-centred lattice spanning exactly H), the clamp region's
  particles held fixed (no wall particles), 1,250 particles, sub-step
  ``0.5 h / (c_p + |v|max)`` (about 2e-5 s), kernel correction and hourglass control on, no
  XSPH, no artificial stress; ``NUMBA_NUM_THREADS=2``.  A short run at 5 layers first
  compiles (or loads) the kernels, so compilation is not timed.  The tip deflection (mean
  over the tip column) is sampled every T/400.

Both periods are the time of the second zero crossing of the tip deflection.

    python benchmarks/bench_pysph.py --install     # once: builds benchmarks/.venv-pysph
    python benchmarks/bench_pysph.py               # --tf 0.3
    python benchmarks/bench_pysph.py --quick       # --tf 0.16: period = 2 x the first half period
    python benchmarks/bench_pysph.py --smoke --json out.json   # ours only, 5 layers (for the tests)

``--smoke`` runs our side alone (PySPH is not looked for; its entries are null): 5 particles across
H instead of 10, to the quick mode's 0.16 s, 1 thread, without the warm-up run (``--tf``,
``--threads`` and ``--also-serial`` are ignored): it checks that the script works, its numbers mean
nothing.

Writes ``benchmarks/results/bench_pysph.json`` (or ``--json PATH``).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "2")  # before numba is imported

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from _common import CpuMonitor  # noqa: E402

VENV = Path(HERE) / ".venv-pysph"
PYSPH_VERSION = "1.0b2"
BUILD_REQUIREMENTS = ["numpy<2", "cython<3.1", "mako", "compyle", "cyarray", "setuptools", "wheel", "pytools",
                      "matplotlib"]  # matplotlib: the example's post_process plots the amplitude
EXAMPLE = "solid_mech.oscillating_plate"
SMOKE_LAYERS = 5             # --smoke: particles across the plate's thickness
SMOKE_TF = 0.16              # s, --smoke's end time (the quick mode's)

READER = r"""
import json, sys
from pysph.solver.utils import get_files, iter_output
files = get_files(sys.argv[1])
t, y = [], []
for sd, arr in iter_output(files, 'plate'):
    t.append(float(sd['t'])); y.append(float(arr.y[int(arr.amplitude_idx[0])]))
print(json.dumps({'t': t, 'y': y, 'n_plate': int(arr.get_number_of_particles())}))
"""

PARAMETERS = r"""
import json
from pysph.examples.solid_mech.oscillating_plate import OscillatingPlate
app = OscillatingPlate.__new__(OscillatingPlate)
app.initialize()
print(json.dumps({k: getattr(app, k) for k in ('L', 'H', 'dx_plate', 'Vf', 'h', 'plate_E', 'plate_nu', 'plate_rho0',
                                               'dt', 'xsph_eps', 'artificial_stress_eps', 'wall_layers')}))
"""


# ----------------------------------------------------------------------------- PySPH
def venv_python() -> Path:
    return VENV / "bin" / "python"


def install_pysph() -> None:
    """Create benchmarks/.venv-pysph and build PySPH 1.0b2 in it (several minutes)."""
    if not venv_python().exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
    pip = [str(venv_python()), "-m", "pip", "install"]
    subprocess.run(pip + BUILD_REQUIREMENTS, check=True)
    subprocess.run(pip + ["--no-build-isolation", f"pysph=={PYSPH_VERSION}"], check=True)


def have_pysph() -> str | None:
    """Why PySPH cannot run, or None."""
    if not venv_python().exists():
        return f"no {VENV} (run with --install)"
    proc = subprocess.run([str(venv_python()), "-c", "import pysph; print(pysph.__version__)"],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        return f"PySPH does not import in {VENV}: {proc.stderr.strip()[-500:]}"
    return None


def _children_cpu() -> float:
    import resource
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _pysph_env(threads: int, wait_policy: str | None = "PASSIVE") -> dict:
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    env.pop("OMP_WAIT_POLICY", None)
    if wait_policy:
        env["OMP_WAIT_POLICY"] = wait_policy
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env.pop("PYTHONPATH", None)
    return env


def pysph_parameters() -> dict:
    proc = subprocess.run([str(venv_python()), "-c", PARAMETERS], capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_pysph(tf: float, threads: int, workdir: Path, pfreq: int = 100, wait_policy: str | None = "PASSIVE") -> dict:
    exe = str(VENV / "bin" / "pysph")
    env = _pysph_env(threads, wait_policy)
    # warm-up: generate and compile the code (PySPH caches the extension module in ~/.pysph)
    t0 = time.perf_counter()
    warm = subprocess.run([exe, "run", EXAMPLE, "--tf", "1e-4", "--openmp", "-d", str(workdir / "pysph-warm"),
                           "--disable-output"], capture_output=True, text=True, env=env)
    t_warm = time.perf_counter() - t0
    if warm.returncode != 0:
        raise RuntimeError(f"PySPH warm-up failed:\n{(warm.stdout + warm.stderr)[-3000:]}")
    out = workdir / "pysph-run"
    monitor = CpuMonitor()
    cpu0 = _children_cpu()
    t0 = time.perf_counter()
    proc = subprocess.run([exe, "run", EXAMPLE, "--tf", repr(tf), "--openmp", "-d", str(out), "--pfreq", str(pfreq)],
                          capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    cpu = _children_cpu() - cpu0
    foreign = monitor.foreign_share()
    if foreign is not None and wall > 0:  # CpuMonitor counts the child's own CPU as 'other processes'
        foreign = max(0.0, foreign - cpu / (wall * (os.cpu_count() or 1)))
    text = proc.stdout + proc.stderr
    logs = list(out.glob("*.log"))
    log = "\n".join(p.read_text(errors="replace") for p in logs) + text
    took = re.findall(r"Run took:?\s*([0-9.eE+-]+)\s*sec", log)
    if proc.returncode != 0 and not took:  # a failing post_process (after the run) is tolerated
        raise RuntimeError(f"PySPH run failed:\n{text[-3000:]}")
    steps = re.findall(r"(\d+)\s+iterations", log)
    read = subprocess.run([str(venv_python()), "-c", READER, str(out)], capture_output=True, text=True, env=env)
    if read.returncode != 0:
        raise RuntimeError(f"reading PySPH output failed:\n{read.stderr[-2000:]}")
    series = json.loads(read.stdout.strip().splitlines()[-1])
    t, y = np.array(series["t"]), np.array(series["y"])
    y = y - y[0]
    n_total = re.findall(r"(\d+)\s+particles", log)
    return {"code": "PySPH " + PYSPH_VERSION, "threads": threads, "tf": tf, "omp_wait_policy": wait_policy,
            "exit_status": proc.returncode,
            "run_seconds": float(took[-1]) if took else None, "process_wall_seconds": wall,
            "process_cpu_seconds": cpu,
            "warmup_wall_seconds": t_warm, "foreign_cpu_share": foreign, "plate_particles": series["n_plate"],
            "log_particle_counts": n_total[:4], "iterations": steps[-1] if steps else None,
            "t": t.tolist(), "tip_y": y.tolist(), **_period_amplitude(t, y)}


# ----------------------------------------------------------------------------- ours
def _period_amplitude(t: np.ndarray, y: np.ndarray) -> dict:
    from hydroelastic.verification.solid import zero_crossings
    c = zero_crossings(t, y)
    # a run shorter than one period (--quick) gives twice the first half period instead
    period = float(c[1]) if len(c) >= 2 else (2.0 * float(c[0]) if len(c) else float("nan"))
    first = t <= (period if np.isfinite(period) else t[-1])
    return {"period": period, "period_from_half": len(c) < 2, "half_period": float(c[0]) if len(c) else float("nan"),
            "amplitude": float(np.max(np.abs(y[first]))) if y.size else float("nan")}


def run_ours(tf: float, threads: int, layers: int = 10, v_f: float = 0.05) -> dict:
    from hydroelastic.backend import set_threads
    from hydroelastic.verification.solid import plate_theory, run_plate

    used = set_threads(threads)
    omega, _ = plate_theory()
    period = 2 * np.pi / omega
    monitor = CpuMonitor()
    t0, c0 = time.perf_counter(), time.process_time()
    r = run_plate(layers, v_f, periods=tf / period)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    foreign = monitor.foreign_share()
    return {"code": "hydroelastic", "threads": used, "tf": float(r["t"][-1]), "run_seconds": wall,
            "process_cpu_seconds": cpu, "foreign_cpu_share": foreign, "particles": r["particles"],
            "substeps": r["substeps"], "t": r["t"].tolist(), "tip_y": r["y"].tolist(),
            **_period_amplitude(r["t"], r["y"]), "amplitude_theory": r["amplitude_theory"],
            "period_theory": r["period_theory"]}


def warm_up_ours() -> float:
    from hydroelastic.verification.solid import run_plate
    t0 = time.perf_counter()
    run_plate(5, 0.05, periods=0.02)
    return time.perf_counter() - t0


# ----------------------------------------------------------------------------- main
def _pct(x):
    return "?" if x is None else f"{100 * x:.0f}%"


def main(argv=None):
    import numba

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--install", action="store_true", help="create benchmarks/.venv-pysph and build PySPH 1.0b2")
    ap.add_argument("--quick", action="store_true",
                    help="end time 0.16 s: past the first half period; the period is then twice that")
    ap.add_argument("--tf", type=float, default=None, help="end time in s (default 0.3)")
    ap.add_argument("--threads", type=int, default=2, help="threads for both codes (default 2)")
    ap.add_argument("--also-serial", action="store_true", help="also run ours on 1 thread")
    ap.add_argument("--no-pysph", action="store_true", help="only our solver")
    ap.add_argument("--smoke", action="store_true",
                    help=f"ours only, {SMOKE_LAYERS} layers to {SMOKE_TF:g} s, 1 thread, no warm-up (for the tests)")
    ap.add_argument("--omp-wait-policy", default="PASSIVE",
                    help="OMP_WAIT_POLICY for PySPH (default PASSIVE, as hydroelastic's backend sets for itself; "
                         "'default' leaves libgomp's spin-waiting)")
    ap.add_argument("--keep", metavar="DIR", help="keep PySPH's output here (default: a temporary folder)")
    ap.add_argument("--json", metavar="PATH", default=os.path.join(HERE, "results", "bench_pysph.json"),
                    help="write the results as JSON here (default benchmarks/results/bench_pysph.json)")
    args = ap.parse_args(argv)
    tf = args.tf or (0.16 if args.quick else 0.3)
    layers = 10
    if args.smoke:
        tf, layers, args.threads, args.also_serial = SMOKE_TF, SMOKE_LAYERS, 1, False
    if args.install:
        install_pysph()
    why = "--smoke given" if args.smoke else "--no-pysph given" if args.no_pysph else have_pysph()
    if why:
        print(f"PySPH not run: {why}", file=sys.stderr)

    from hydroelastic.verification.solid import plate_theory
    omega, c0 = plate_theory()
    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "numba": numba.__version__, "numba_threads_max": numba.config.NUMBA_NUM_THREADS,
            "numpy": np.__version__, "load_average_at_start": list(os.getloadavg()), "argv": sys.argv[1:],
            "period_theory": 2 * np.pi / omega, "pysph": None if why else PYSPH_VERSION, "smoke": args.smoke,
            "layers": layers}
    tmp = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_pysph_"))
    tmp.mkdir(parents=True, exist_ok=True)
    rows, pysph = [], None
    try:
        if not why:
            info["pysph_parameters"] = pysph_parameters()
        info["warmup_seconds_ours"] = None if args.smoke else warm_up_ours()
        rows.append(run_ours(tf, args.threads, layers))
        print(f"  hydroelastic: {rows[-1]['run_seconds']:.1f} s", file=sys.stderr, flush=True)
        if args.also_serial and args.threads != 1:
            rows.append(run_ours(tf, 1))
            print(f"  hydroelastic 1 thread: {rows[-1]['run_seconds']:.1f} s", file=sys.stderr, flush=True)
        if not why:
            policy = None if args.omp_wait_policy.lower() == "default" else args.omp_wait_policy
            pysph = run_pysph(tf, args.threads, tmp, wait_policy=policy)
            print(f"  PySPH: {pysph['run_seconds']} s", file=sys.stderr, flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)

    T = info["period_theory"]
    print(f"\nOscillating plate (GMS 2001), L = 0.2 m, H = 0.02 m, dx = {20 / layers:g} mm, V_f = 0.05, to t = {tf} s; "
          f"theory period {T:.4f} s; load {info['load_average_at_start'][0]:.2f} at start")
    print(f"{'code':>14s} {'threads':>7s} {'particles':>9s} {'run s':>8s} {'CPU s':>7s} {'period s':>9s} {'vs theory':>9s} "
          f"{'amp mm':>7s} {'others':>6s}")
    for r in rows + ([pysph] if pysph else []):
        n = r.get("particles") or r.get("plate_particles")
        print(f"{r['code']:>14s} {r['threads']:7d} {n:9d} {r['run_seconds'] or float('nan'):8.2f} "
              f"{r['process_cpu_seconds']:7.1f} {r['period']:9.4f} "
              f"{100 * (r['period'] / T - 1):+8.1f}% {1e3 * r['amplitude']:7.2f} {_pct(r['foreign_cpu_share']):>6s}"
              + ("  (period = 2 x first half period)" if r.get("period_from_half") else ""))
    ratio = None
    if pysph and pysph["run_seconds"]:
        ratio = rows[0]["run_seconds"] / pysph["run_seconds"]
        ok = "meets" if ratio <= 0.5 else "misses"
        print(f"ratio ours / PySPH (both {args.threads} threads) = {ratio:.2f} (target <= 0.5: {ok}); CPU time ratio "
              f"{rows[0]['process_cpu_seconds'] / pysph['process_cpu_seconds']:.2f} (PySPH's includes its ~1 s set-up)")
    print(f"amplitude theory (V_f c0 / omega) {1e3 * 0.05 * c0 / omega:.2f} mm; PySPH particles: the plate only "
          "(its wall particles not counted); others: CPU share of other processes")
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"benchmark": "pysph", "machine": info, "hydroelastic": rows, "pysph": pysph,
                       "ratio_ours_over_pysph": ratio, "pysph_not_run": why}, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
