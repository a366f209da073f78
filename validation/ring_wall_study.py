"""The cylinder entry's ring wall from 5 to 15 mm: the dominant strain frequency against thin-ring theory.

A `hydroelastic sweep` of the built-in cylinder-entry case (quick grid, 0.04 s) over the PVC ring's wall
thickness h, the outer radius kept at 75 mm, the particle spacing scaled with the wall (four particles
across it) and the gauges kept on the inner face. Each run's `strain_dominant_frequency_hz` (the
summary's rule: the tallest peak above the record's drift) is drawn against h beside

* the thin-ring (Hoppe) n = 2 frequency in vacuo, plane strain, at the mean radius R = 75 mm - h/2
  (``solid.ring_theory.hoppe_frequency``);
* the same with water on one side all round, times the potential-flow added-mass ratio
  [1 + rho_w R n / (rho_s h (n^2 + 1))]^(-1/2) (``verification.ring_coupling.wet_ratio_theory``,
  one side): the fully wetted bound; the entering ring, a little over half submerged, lies between;
* the paper's 175 Hz (experiment) and 180 Hz (computation) for its ring (Mutsuda, Baso, Kawakami,
  Hashihira & Doi; the figures as issue 29 quotes them).

Writes the table on stdout and the figure to docs/figures/cylinder-entry-ring-wall.png:

    python validation/ring_wall_study.py [--out runs/ring-wall] [--jobs 2]

About 10 minutes on 2 cores (the 5 mm wall's 2,000 particles dominate); run again to keep the
finished runs (the sweep resumes).
"""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

OUTER = 0.075                                   # m, the case's outer radius
WALLS = (0.005, 0.008, 0.011, 0.015)            # m
ACROSS = 4                                      # particles across the wall
PVC = {"youngs_modulus": 3.4e9, "poisson_ratio": 0.38, "density": 1700.0}   # solid/materials.py "pvc"
PAPER_HZ = {"paper, experiment": 175.0, "paper, computation": 180.0}
FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "cylinder-entry-ring-wall.png"


def sweep_sets() -> list[str]:
    """The --set lists of the sweep (zipped): inner radius, spacing and gauge radius per wall."""
    inner = ",".join(f"{OUTER - h:.6g}" for h in WALLS)
    spacing = ",".join(f"{h / ACROSS:.6g}" for h in WALLS)
    return [f"bodies.0.inner_radius={inner}", f"bodies.0.spacing={spacing}",
            f"bodies.0.ring_gauges.radius={inner}"]


def theory(h: float) -> tuple[float, float]:
    """(dry, fully wetted) thin-ring n = 2 frequencies (Hz) of the PVC ring of wall h (m)."""
    from hydroelastic.solid.ring_theory import hoppe_frequency
    from hydroelastic.verification.ring_coupling import wet_ratio_theory
    radius = OUTER - 0.5 * h
    dry = hoppe_frequency(2, PVC["youngs_modulus"], PVC["poisson_ratio"], PVC["density"], radius, h)
    return dry, dry * wet_ratio_theory(radius, h, rho_s=PVC["density"], sides=1)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/ring-wall"))
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    from hydroelastic.sweep import run_sweep
    outcome = run_sweep("cylinder-entry", sweep_sets(), args.out, jobs=args.jobs, zip_values=True,
                        log=lambda line: print(line, file=sys.stderr, flush=True))
    if outcome.exit_code:
        print(f"the sweep did not finish (exit code {outcome.exit_code})", file=sys.stderr)
        return outcome.exit_code
    with open(outcome.csv, newline="") as fh:
        rows = list(csv.DictReader(fh))
    table = []
    for row in rows:
        h = OUTER - float(row["bodies.0.inner_radius"])
        dry, wet = theory(h)
        f = row.get("strain_dominant_frequency_hz") or "nan"
        table.append((h, float(f), float(row.get("strain_dominant_cycles") or "nan"), dry, wet,
                      1e6 * float(row["max_abs_strain"])))
    table.sort()
    print("| wall h (mm) | dominant (Hz) | cycles in 40 ms | thin ring dry (Hz) | fully wetted (Hz) | "
          "largest strain (microstrain) |")
    print("|---|---|---|---|---|---|")
    for h, f, cycles, dry, wet, strain in table:
        print(f"| {1e3 * h:.0f} | {f:.0f} | {cycles:.1f} | {dry:.0f} | {wet:.0f} | {strain:.0f} |")
    from hydroelastic.post.plotting import pyplot
    import numpy as np
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    hs = np.linspace(WALLS[0], WALLS[-1], 100)
    curves = np.array([theory(h) for h in hs])
    ax.plot(1e3 * hs, curves[:, 0], "k-", label="thin ring, in vacuo (n = 2)")
    ax.plot(1e3 * hs, curves[:, 1], "k--", label="thin ring, water on one side all round")
    ax.plot([1e3 * r[0] for r in table], [r[1] for r in table], "o-", color="tab:blue",
            label="hydroelastic: dominant strain frequency (quick grid)")
    for (label, f), style in zip(PAPER_HZ.items(), (":", "-.")):
        ax.axhline(f, color="tab:red", ls=style, label=f"{label}: {f:.0f} Hz")
    ax.set_xlabel("ring wall thickness h (mm)")
    ax.set_ylabel("frequency (Hz)")
    ax.set_title("cylinder entry at 2.8 m/s: the ring's ringing against its wall")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=110)
    plt.close(fig)
    print(f"figure: {FIGURE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
