"""Verification of the free-surface flow: the 2D dam break against Martin & Moyce (1952).

Quick: a / 10 to T = 3.05 with the case's default phi scheme. Full: a / 20, a / 40 and a / 40 with
free-surface particles to T = 6, each with ``numerics.phi_scheme`` "cip" and "thinc" (metric names
end in the scheme). The case holds the liquid volume through the CIP clip
(``numerics.phi_volume_correction``; THINC conserves by itself).

The band (-5 % / +15 % at T = 1.5 ... 3 on a / 40) is the issue's: the experiment's gate lags, and
converged interFoam runs are 9-15 % ahead of it. The free-slip front converges onto the band's upper
edge, so at a / 40 the particles' random seed (``numerics.seed``; 0 here) decides whether the front at
T = 1.5 lies inside it. Measured studies (the seed, the grid and the step, a no-slip floor):
docs/notes/dam-break-front.md; by scheme: docs/notes/liquid-fraction-schemes.md.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from ..post.plotting import pyplot
from ..config.datasets import load_reference
from .base import Metric, VerificationResult, progress, register

A = 0.05715          # m, column width a (Martin & Moyce's 2.25 in column, height 2a)
G = 9.81             # m/s^2
TIMES = (1.5, 2.0, 2.5, 3.0)   # T = t sqrt(2 g / a) where the issue compares the front
# the band: the experiment's gate lags, converged interFoam runs are 9-15 % ahead
LOW, HIGH = -0.05, 0.15
VOLUME_TOL = 0.005   # relative liquid-volume change up to T = 6


def _reference() -> np.ndarray:
    """(T, Z) rows of Martin & Moyce (1952) Fig. 3, n^2 = 2, a = 2.25 in (digitised, 2-3 % error)."""
    return load_reference("martin_moyce_a2.25in.csv")[0]


def _run(cells_across: int, t_end: float, particles: bool, scheme: str | None = None,
         extra: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    from ..config.loader import load_case
    from ..io.series import read_series
    from ..simulation import run_case

    overrides = [f"grid.dx={float(A / cells_across)!r}", f"time.end={float(t_end)!r}", "output.interval=0.002",
                 "output.fields_interval=0", "output.figures=false",
                 f"numerics.free_surface_particles={'true' if particles else 'false'}", *extra]
    if scheme is not None:
        overrides.append(f"numerics.phi_scheme={scheme!r}")
        if scheme == "thinc":
            overrides.append("time.gas_cfl=0.5")  # THINC's bound (the case sets 0.9 for CIP)
    case = load_case("dam-break", overrides)
    label = f"a / {cells_across}{', particles' if particles else ''}, {scheme or case.numerics.phi_scheme}"
    progress(f"{label}: to t = {t_end:.3g} s")
    with tempfile.TemporaryDirectory() as tmp:
        run_case(case, Path(tmp), progress=False)
        progress(f"{label}: done")
        return read_series(Path(tmp) / "series.csv")


def plot_dam_break(result: VerificationResult, path: str) -> None:
    """Front Z = x/a against T = t sqrt(2g/a), with Martin & Moyce's points and the issue's band."""
    plt = pyplot()
    ref = result.data["reference"]
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.plot(ref[:, 0], ref[:, 1], "ko", mfc="none", label="Martin & Moyce 1952 (a = 2.25 in)")
    t = np.linspace(ref[0, 0], 3.5, 50)
    zr = np.interp(t, ref[:, 0], ref[:, 1])
    ax.fill_between(t, zr * (1 + LOW), zr * (1 + HIGH), color="0.85", label="-5 % / +15 % band")
    for run in result.data["runs"]:
        ax.plot(run["T"], run["Z"], "-", label=run["label"])
    ax.set_xlim(0, 3.6); ax.set_ylim(1, 5)
    ax.set_xlabel("T = t sqrt(2 g / a)"); ax.set_ylabel("Z = x_front / a")
    ax.grid(alpha=0.3); ax.legend(fontsize=8)
    ax.set_title("2D dam break: surge front")
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("dam-break", "2D dam break: surge front against Martin & Moyce (1952), liquid volume conserved",
          plot=plot_dam_break)
def dam_break(quick: bool) -> VerificationResult:
    """Front at T = 1.5, 2, 2.5, 3 within -5 % / +15 % of the experiment; liquid volume within 0.5 %."""
    result = VerificationResult("dam-break")
    ref = _reference()
    result.data["reference"] = ref
    scale = np.sqrt(2 * G / A)
    # quick: the case's default phi scheme; full: both schemes (numerics.phi_scheme)
    plan = [(10, 3.05, False, None)] if quick else [
        (cells, 6.0, particles, scheme) for scheme in ("cip", "thinc")
        for cells, particles in ((20, False), (40, False), (40, True))]
    for cells, t_max, particles, scheme in plan:
        data = _run(cells, t_max / scale, particles, scheme)
        T, Z = data["time"] * scale, data["front"] / A
        tag = f"{cells}_per_a" + ("_particles" if particles else "") + (f"_{scheme}" if scheme else "")
        for tt in TIMES:
            z_ref = float(np.interp(tt, ref[:, 0], ref[:, 1]))
            dev = float(np.interp(tt, T, Z)) / z_ref - 1.0
            result.metrics[f"{tag}_front_T{tt:g}"] = Metric(dev, 0.0, (LOW, HIGH), kind="range",
                                                            note="(Z - Z_exp) / Z_exp")
        vol = data["liquid_volume"]
        change = float(np.max(np.abs(vol - vol[0])) / vol[0])
        result.metrics[f"{tag}_volume_change_to_T{t_max:g}"] = Metric(change, 0.0, VOLUME_TOL, kind="max")
        result.data.setdefault("runs", []).append(
            {"label": f"hydroelastic, {cells} cells across a" + (", particles" if particles else "") +
             (f", {scheme}" if scheme else ""),
             "T": T, "Z": Z})
    return result
