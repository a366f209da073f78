"""How the grid coupling treats cylinder-entry's PVC ring: its n = 2 ringing in vacuo, in air and in the entry.

Two parts (``--part air``, ``--part entry``, default both); results under
``validation/results/ring-coupling/`` (``air.json``, ``entry.json``, ``entry_gauge1.png``).

* **air** (``hydroelastic.verification.ring_coupling.pvc_ring_mode``, the ``ring-in-air`` problem's
  runs): the ring of ``cylinder-entry`` (R = 0.0675 m mid-wall, h = 15 mm, PVC, SPH spacing 3 mm)
  started in its n = 2 mode (radial speed 0.05 m/s cos 2 theta), six in-vacuo periods: alone
  (the SPH solid, no grid), and on the quick preset's 6 mm grid filled with air, compressible
  (c = 340 m/s) and incompressible, the fluid stepping 8 or 32 times per period, and compressible
  with ``numerics.body_gas_compressible = false`` (as the preset runs it since 2026-12-18). Air adds about
  0.25 % to the ring's modal mass (0.13 % off the frequency), so on the grid the ring should ring
  as in vacuo: same frequency, same decay. Reported: the frequency from the zero crossings and
  the amplitude over the last two periods against the first two.
* **entry**: ``hydroelastic run cylinder-entry`` (quick preset, its 0.04 s) as the preset runs it
  (compressible air with ``numerics.body_gas_compressible = false``, ``time.max_dt`` 5e-5 s), and
  with the footprint's gas compressible at 2e-4 s (the preset before 2026-12-18) and at 5e-5 s,
  and all the air incompressible at 5e-5 s: the dominant strain frequency and the largest strain
  (``summary.json``), and gauge 1's history.

Run: ``python validation/ring_coupling_study.py`` (about 15 minutes on 2 cores).
"""
from __future__ import annotations

import argparse
import csv
import json
import pathlib
import shutil
import subprocess
import sys

import numpy as np

OUT = pathlib.Path(__file__).resolve().parent / "results" / "ring-coupling"


def part_air() -> list[dict]:
    """The ring in vacuo and in air on the grid; prints and returns the rows."""
    from hydroelastic.verification.ring_coupling import pvc_ring_mode
    keep = ("medium", "steps_per_period", "frequency_hz", "amplitude_kept")
    rows = [pvc_ring_mode("vacuum", 32)]
    f0 = rows[0]["frequency_hz"]
    for medium, footprint in (("air", True), ("air-incompressible", True), ("air", False)):
        for per in (8, 32):
            r = pvc_ring_mode(medium, per, f_guess=f0, body_gas_compressible=footprint)
            r["medium"] = medium if footprint else "air, footprint gas incompressible"
            rows.append(r)
    rows = [{k: r[k] for k in keep} for r in rows]
    for r in rows:
        how = ("SPH alone" if r["medium"] == "vacuum" else f"{r['steps_per_period']:2d} fluid steps per period")
        print(f"{r['medium']:>34s}, {how:>25s}: {r['frequency_hz']:6.1f} Hz, amplitude over the last two periods"
              f" / the first two {r['amplitude_kept']:.3f}", flush=True)
    (OUT / "air.json").write_text(json.dumps(rows, indent=1))
    return rows


ENTRY_RUNS = (  # (run folder, label, --set values)
    ("entry-preset", "compressible, footprint's gas incompressible, max_dt 5e-5 s (preset)", []),
    ("entry-old-preset", "compressible, max_dt 2e-4 s (the preset before 2026-12-18)",
     ["numerics.body_gas_compressible=true", "time.max_dt=2e-4"]),
    ("entry-compressible-5e-5", "compressible, max_dt 5e-5 s", ["numerics.body_gas_compressible=true"]),
    ("entry-incompressible-5e-5", "incompressible, max_dt 5e-5 s", ["numerics.compressible_gas=false"]),
)


def part_entry() -> list[dict]:
    """cylinder-entry (quick) under four gas/time-step settings; prints and returns the rows."""
    rows = []
    for folder, label, sets in ENTRY_RUNS:
        run_dir = OUT / folder
        shutil.rmtree(run_dir, ignore_errors=True)  # a rerun replaces the last one
        cmd = [sys.executable, "-m", "hydroelastic", "run", "cylinder-entry", "--out", str(run_dir), "--quiet"]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, check=True)
        summary = json.loads((run_dir / "summary.json").read_text())
        with open(run_dir / "series.csv", newline="") as fh:
            data = list(csv.DictReader(fh))
        rows.append({"label": label, "run": str(run_dir),
                     "dominant_frequency_hz": summary["strain_dominant_frequency_hz"],
                     "max_abs_microstrain": 1e6 * summary["max_abs_strain"],
                     "max_strain_gauge": summary["max_strain_gauge"],
                     "t": [float(r["time"]) for r in data],
                     "gauge1": [1e6 * float(r["gauge1.strain"]) for r in data]})
        frequency = summary["strain_dominant_frequency_hz"]
        dominant = "not resolved" if frequency is None else f"{frequency:.0f} Hz"
        warning = summary.get("strain_frequency_warning")
        print(f"{label}: dominant {dominant}{f' ({warning})' if warning else ''}, "
              f"largest strain {1e6 * summary['max_abs_strain']:.0f} microstrain ({summary['max_strain_gauge']})",
              flush=True)
    (OUT / "entry.json").write_text(json.dumps([{k: v for k, v in r.items() if k not in ("t", "gauge1")}
                                                for r in rows], indent=1))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(len(rows), 1, figsize=(8, 2.4 * len(rows)), sharex=True)
    for ax, r in zip(np.atleast_1d(axs), rows):
        ax.plot(r["t"], r["gauge1"], lw=0.9)
        ax.set_title(f"{r['label']}: dominant {r['dominant_frequency_hz']:.0f} Hz", fontsize=9)
        ax.set_ylabel("gauge 1 (microstrain)")
        ax.grid(alpha=0.3)
    np.atleast_1d(axs)[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(OUT / "entry_gauge1.png", dpi=100)
    plt.close(fig)
    return rows


def main(argv=None) -> int:
    """Run the parts asked for; results under validation/results/ring-coupling/."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("air", "entry", "both"), default="both")
    args = parser.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    if args.part in ("air", "both"):
        part_air()
    if args.part in ("entry", "both"):
        part_entry()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
