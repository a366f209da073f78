"""Figures and spectra of the bodies of a run, from its files alone (series.csv, fields/*.vti, fields/<body>_*.vtp).

* ``<body>_motion.png``: the centre of gravity's vertical position and velocity against time;
* ``strain.png``: every gauge's strain history;
* ``strain_spectrum.png``: the amplitude spectrum of the strain after impact (Hann window, cubic
  drift removed), with the drift limit shaded and the dominant frequency and its cycles marked;
* ``<body>_snapshots.png``: the splash (liquid fraction) around the body with its particles
  coloured by hoop strain (a ring) or the largest principal strain (any other body), at a few
  field-output times.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..io.series import read_series
from ..io.vtk import read_vti, read_vtp
from .plotting import pyplot

#: strain above this fraction of its largest magnitude marks the impact (start of the spectrum window)
IMPACT_FRACTION = 0.05
#: the drift limit: frequencies making fewer than this many cycles in the window after impact are the
#: record's drift, not a ringing (a least-squares cubic and the Hann window leave anything slower than
#: 1.75 cycles per window as a bump at 1.6-2.0 cycles, whatever its phase: measured over 12 phases)
DRIFT_CYCLES = 2.0
#: a peak making fewer cycles than this in the window is reported with a warning: the Hann window's main
#: lobe is 2/T either side of a tone, so a peak within 2/T of the drift limit shares its bins with the drift
RESOLVED_CYCLES = DRIFT_CYCLES + 2.0
#: a peak lower than this fraction of the spectrum's tallest amplitude at or below the drift limit may be the
#: drift's sidelobe, not a tone (a Hann window's highest sidelobe is 2.7 % of its main lobe; measured 3.6-3.8 %
#: for a 155 Hz ringing of 1.5-1.9 cycles, below the limit, after the cubic)
LEAKAGE_FRACTION = 0.1


def body_names(columns) -> list[str]:
    """Names of the bodies whose motion columns (<body>.vy) a series holds."""
    return [c[:-3] for c in columns if c.endswith(".vy")]


def surface_pressure_columns(columns, body: str) -> list[str]:
    """A body's surface pressure-probe columns (<body>.<prefix>N), in order."""
    return [c for c in columns if c.startswith(body + ".") and re.fullmatch(r"[A-Za-z_-]+\d+", c[len(body) + 1:])]


def gauge_columns(columns) -> list[str]:
    """The strain-gauge columns (<gauge>.strain) of a series, in order."""
    return [c for c in columns if c.endswith(".strain")]


def strain_spectrum(time, strains: np.ndarray) -> dict | None:
    """Amplitude spectrum of gauge strains (T, G) after impact and its dominant frequency.

    Returns ``frequency`` (Hz), ``amplitude`` (summed over the gauges), ``dominant_hz`` (None where
    no peak lies above the drift limit), ``cycles`` (dominant_hz times the window), ``drift_limit_hz``,
    ``warning`` (a sentence, or None), ``impact_time`` and ``window_s``; None without a usable record.

    The rule, and why:

    * the window starts where any gauge first exceeds IMPACT_FRACTION of the largest |strain| and
      runs to the end of the record, T = N dt long on the series' (resampled, uniform) clock;
    * each gauge's drift over it, a least-squares cubic in time (the quasi-static strain that decays
      after the impact, the slow deflection of a decelerating body), is removed and a Hann window
      applied; the gauges' amplitude spectra are summed (a mode that every gauge sees stands out);
    * the drift limit is f_low = DRIFT_CYCLES / T: whatever the cubic leaves of content slower than
      about 1.75 cycles per window peaks at 1.6-2.0 cycles (any phase), so a peak at or below 2
      cycles cannot be told from the drift. The slow deflection of the paper-resolution cylinder
      entry (15-35 Hz content decaying over a 0.1 s record) is drift by this rule; a 155 Hz ringing
      in a 0.03 s record (4.7 cycles) is not, where the former rule (five cycles: 167 Hz) skipped it;
    * the dominant frequency is the tallest local peak of the summed spectrum above f_low, located
      between the bins of the 4x zero-padded spectrum by a parabola through the log amplitudes of
      the peak bin and its neighbours (exact for a Gaussian lobe; well under 1 % of 1/T for Hann);
    * no other peak is put in its place: where the peak makes fewer than RESOLVED_CYCLES cycles in
      the window (it lies within the Hann main lobe, 2/T, of the drift limit, so the drift's leakage
      shares its bins) ``warning`` says the record is too short to resolve it; where no peak lies
      above f_low at all, or the tallest is lower than LEAKAGE_FRACTION of the spectrum at or below
      f_low (it may be the sidelobe of a ringing too slow for the record: a 155 Hz tone in 0.01 s
      leaves one at 416 Hz), ``dominant_hz`` and ``cycles`` are None and ``warning`` says why.
    """
    t = np.asarray(time, dtype=float)
    s = np.asarray(strains, dtype=float).reshape(len(t), -1)
    if len(t) < 8 or not np.all(np.isfinite(s)):
        return None
    peak = np.max(np.abs(s))
    if peak <= 0.0:
        return None
    start = int(np.argmax(np.any(np.abs(s) > IMPACT_FRACTION * peak, axis=1)))
    t, s = t[start:], s[start:]
    if len(t) < 8:
        return None
    # resample on a uniform clock (series rows may be uneven at the end of a run)
    dt = float(np.median(np.diff(t)))
    uniform = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    su = detrend_cubic(uniform, np.column_stack([np.interp(uniform, t, s[:, g]) for g in range(s.shape[1])]))
    window = np.hanning(len(uniform))[:, None]
    n = 4 * len(uniform)  # zero padding interpolates the spectrum between its bins
    amplitude = np.abs(np.fft.rfft(su * window, n=n, axis=0)).sum(axis=1) * 2.0 / window.sum()
    freqs = np.fft.rfftfreq(n, dt)
    duration = len(uniform) * dt
    f_low = DRIFT_CYCLES / duration
    out = {"frequency": freqs, "amplitude": amplitude, "dominant_hz": None, "cycles": None,
           "drift_limit_hz": float(f_low), "warning": None, "impact_time": float(t[0]),
           "window_s": float(duration)}
    a = amplitude
    k = np.arange(1, len(a) - 1)
    k = k[(a[k] > a[k - 1]) & (a[k] >= a[k + 1])]
    located = [(float(a[i]), _parabolic_peak(freqs, a, i)) for i in k]
    located = [(amp, f) for amp, f in located if f > f_low]
    if not located:
        out["warning"] = (f"no spectral peak above the drift limit {f_low:.0f} Hz ({DRIFT_CYCLES:g} cycles in the "
                          f"{1e3 * duration:.1f} ms after impact): the record is too short to resolve a ringing")
        return out
    height, f = max(located)
    cycles = f * duration
    drift = float(a[freqs <= f_low].max())
    if height < LEAKAGE_FRACTION * drift:
        out["warning"] = (f"the tallest spectral peak above the drift limit {f_low:.0f} Hz, {f:.0f} Hz, is "
                          f"{100 * height / drift:.1f} % of the drift below it, no more than that drift's leakage: "
                          f"the {1e3 * duration:.1f} ms after impact are too short to resolve a ringing")
        return out
    out["dominant_hz"], out["cycles"] = float(f), float(cycles)
    if cycles < RESOLVED_CYCLES:
        out["warning"] = (f"the dominant strain frequency {f:.0f} Hz makes only {cycles:.1f} cycles in the "
                          f"{1e3 * duration:.1f} ms after impact (fewer than {RESOLVED_CYCLES:g}: within the window's "
                          f"main lobe of the drift limit {f_low:.0f} Hz): the record is too short to resolve it")
    return out


def detrend_cubic(time, x: np.ndarray) -> np.ndarray:
    """x (T, G) less its least-squares cubic in time over the record (the drift of strain_spectrum)."""
    u = np.asarray(time, dtype=float)
    tau = (u - u[0]) / max(u[-1] - u[0], np.finfo(float).tiny) * 2.0 - 1.0
    basis = np.vander(tau, 4)  # cubic in the window's normalised time
    return x - basis @ np.linalg.lstsq(basis, x, rcond=None)[0]


def _parabolic_peak(freqs, amplitude, i: int) -> float:
    """The frequency of the peak at bin i, from a parabola through the log amplitudes of bins i-1, i, i+1."""
    lo, mid, hi = np.log(np.maximum(amplitude[i - 1:i + 2], np.finfo(float).tiny))
    curvature = lo - 2.0 * mid + hi
    shift = 0.5 * (lo - hi) / curvature if curvature < 0.0 else 0.0
    return float(freqs[i] + shift * (freqs[1] - freqs[0]))


def body_summary(run_dir) -> dict:
    """Numbers a user asks of a body run: dominant strain frequency (Hz), peak strain and gauge, deepest point.

    The strain frequency's entries (strain_spectrum's rule): ``strain_dominant_frequency_hz`` (null where the
    record cannot resolve one), ``strain_dominant_cycles`` (it times the window), ``strain_drift_limit_hz``,
    ``strain_window_s`` (the record after impact), ``strain_frequency_warning`` (a sentence, or null) and
    ``impact_time_s``.
    """
    data = read_series(Path(run_dir) / "series.csv")
    out: dict = {}
    gauges = gauge_columns(data)
    if gauges:
        s = np.column_stack([data[g] for g in gauges])
        spec = strain_spectrum(data["time"], s)
        if spec is not None:
            out["strain_dominant_frequency_hz"] = spec["dominant_hz"]
            out["strain_dominant_cycles"] = spec["cycles"]
            out["strain_drift_limit_hz"] = spec["drift_limit_hz"]
            out["strain_window_s"] = spec["window_s"]
            out["strain_frequency_warning"] = spec["warning"]
            out["impact_time_s"] = spec["impact_time"]
        i, g = np.unravel_index(int(np.argmax(np.abs(s))), s.shape)
        out["max_abs_strain"] = float(abs(s[i, g]))
        out["max_strain_signed"] = float(s[i, g])
        out["max_strain_gauge"] = gauges[g][:-len(".strain")]
        out["max_strain_time_s"] = float(data["time"][i])
    for body in body_names(data):
        key = f"{body}.y" if f"{body}.z" not in data else f"{body}.z"
        k = int(np.argmin(data[key]))
        out[f"{body}_deepest_centre_m"] = float(data[key][k])
        out[f"{body}_deepest_time_s"] = float(data["time"][k])
    return out


def plot_body_motion(run_dir: Path, out: Path) -> list[Path]:
    """Vertical position and velocity of each body's centre of gravity against time."""
    data = read_series(run_dir / "series.csv")
    made = []
    for body in body_names(data):
        up = "z" if f"{body}.z" in data else "y"
        plt = pyplot()
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.5, 5), sharex=True, layout="constrained")
        a1.plot(data["time"], data[f"{body}.{up}"], lw=1.5)
        a1.set_ylabel(f"{up} of centre of gravity (m)")
        a1.set_title(f"{body}: vertical motion")
        a2.plot(data["time"], data[f"{body}.v{up}"], lw=1.5, color="C1")
        a2.set_ylabel(f"v{up} (m/s)")
        a2.set_xlabel("time (s)")
        for a in (a1, a2):
            a.grid(alpha=0.3)
        path = out / f"{body}_motion.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made.append(path)
        probes = surface_pressure_columns(data, body)
        if probes:
            fig, ax = plt.subplots(figsize=(7.5, 4.2), layout="constrained")
            for k, c in enumerate(probes):
                ax.plot(data["time"], 1e-3 * data[c], lw=1.0, label=c.split(".", 1)[1], color=plt.cm.tab20(k % 20))
            ax.set_xlabel("time (s)")
            ax.set_ylabel("pressure (kPa)")
            ax.set_title(f"{body}: pressure on the surface (slamming)")
            ax.legend(fontsize=7, ncol=4)
            ax.grid(alpha=0.3)
            path = out / f"{body}_surface_pressure.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            made.append(path)
    return made


def plot_strains(run_dir: Path, out: Path) -> list[Path]:
    """Strain histories of every gauge, and their spectrum after impact with the dominant frequency."""
    data = read_series(run_dir / "series.csv")
    gauges = gauge_columns(data)
    if not gauges or len(data["time"]) < 2:
        return []
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2), layout="constrained")
    for k, g in enumerate(gauges):
        ax.plot(data["time"], 1e6 * data[g], lw=1.0, label=g[:-len(".strain")], color=plt.cm.tab20(k % 20))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("strain (micro-strain)")
    ax.set_title("gauge strains")
    ax.legend(fontsize=7, ncol=4)
    ax.grid(alpha=0.3)
    made = [out / "strain.png"]
    fig.savefig(made[0], dpi=110)
    plt.close(fig)
    spec = strain_spectrum(data["time"], np.column_stack([data[g] for g in gauges]))
    if spec is not None:
        fig, ax = plt.subplots(figsize=(7, 3.8), layout="constrained")
        ax.plot(spec["frequency"], 1e6 * spec["amplitude"], lw=1.3)
        ax.axvspan(0.0, spec["drift_limit_hz"], color="0.85", lw=0)  # the drift, below its limit
        if spec["dominant_hz"] is not None:
            ax.axvline(spec["dominant_hz"], color="C3", ls="--", lw=1)
            found = f"dominant {spec['dominant_hz']:.0f} Hz, {spec['cycles']:.1f} cycles"
        else:
            found = "no dominant frequency resolved"
        top = 8 * (spec["dominant_hz"] or spec["drift_limit_hz"])
        ax.set_xlim(0, min(spec["frequency"][-1], top))
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("amplitude, summed over gauges (micro-strain)")
        ax.set_title(f"strain spectrum after impact (t >= {spec['impact_time']:.4f} s): {found}"
                     + (" (record too short)" if spec["warning"] else ""), fontsize=10)
        ax.grid(alpha=0.3)
        made.append(out / "strain_spectrum.png")
        fig.savefig(made[-1], dpi=110)
        plt.close(fig)
    return made


def _entries(pvd: Path) -> dict[int, list[tuple[float, Path]]]:
    """The collection's datasets by part number: {part: [(time s, path), ...]}."""
    parts: dict[int, list[tuple[float, Path]]] = {}
    for e in ET.parse(pvd).getroot().iter("DataSet"):
        f = pvd.parent / e.get("file")
        if f.exists():
            parts.setdefault(int(e.get("part", "0")), []).append((float(e.get("timestep")), f))
    return parts


def _strain_colour(points: np.ndarray) -> tuple[str, str]:
    """(point array, label) to colour a body by: hoop strain for a ring (its particles keep clear of their
    centroid: none within 30 % of the farthest one's distance), else the largest principal strain."""
    r = np.linalg.norm(points[:, :2] - points[:, :2].mean(axis=0), axis=1)
    if len(r) and r.min() > 0.3 * r.max():
        return "hoop_strain", "hoop strain"
    return "max_principal_strain", "largest principal strain"


def plot_body_snapshots(run_dir: Path, out: Path, count: int = 4) -> list[Path]:
    """The splash around each body (liquid fraction) with its particles coloured by strain (:func:`_strain_colour`)."""
    pvd = run_dir / "fields" / "fluid.pvd"
    if not pvd.exists():
        return []
    parts = _entries(pvd)
    fluid = [(t, f) for t, f in parts.get(0, []) if f.suffix == ".vti"]
    made = []
    for part, entries in sorted(parts.items()):
        if part < 2 or not entries or not fluid:
            continue
        body = entries[0][1].stem.rsplit("_", 1)[0]
        pick = np.unique(np.linspace(0, len(entries) - 1, min(count, len(entries))).round().astype(int))
        plt = pyplot()
        fig, axes = plt.subplots(1, len(pick), figsize=(3.6 * len(pick) + 1.2, 3.9), squeeze=False,
                                 layout="constrained")
        scatter = None
        first_points, _ = read_vtp(entries[0][1])
        span = float(np.max(np.ptp(first_points[:, :2], axis=0)))
        quantity, label = _strain_colour(first_points)
        limit = max(np.max(np.abs(read_vtp(e[1])[1].get(quantity, np.zeros(1)))) for e in entries) or 1.0
        for ax, n in zip(axes[0], pick):
            t, f = entries[n]
            points, data = read_vtp(f)
            ft = min(fluid, key=lambda e: abs(e[0] - t))[1]
            origin, spacing, cells, fields = read_vti(ft)
            phi = fields["phi_liquid"][:, :, cells[2] // 2]
            extent = (origin[0], origin[0] + cells[0] * spacing[0], origin[1], origin[1] + cells[1] * spacing[1])
            ax.imshow(phi.T, origin="lower", extent=extent, cmap="Blues", vmin=0, vmax=1, aspect="equal")
            colour = data.get(quantity, np.zeros(len(points)))
            scatter = ax.scatter(points[:, 0], points[:, 1], c=1e6 * colour, s=4, cmap="RdBu_r",
                                 vmin=-1e6 * limit, vmax=1e6 * limit)
            c = points[:, :2].mean(axis=0)
            ax.set_xlim(c[0] - 1.6 * span, c[0] + 1.6 * span)
            ax.set_ylim(c[1] - 1.2 * span, c[1] + 1.2 * span)
            ax.set_title(f"t = {t:.4f} s", fontsize=10)
            ax.set_xlabel("x (m)")
        axes[0, 0].set_ylabel("y (m)")
        if scatter is not None:
            fig.colorbar(scatter, ax=axes[0].tolist(), label=f"{label} (micro-strain)", shrink=0.8)
        path = out / f"{body}_snapshots.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made.append(path)
    return made


def make_body_figures(run_dir) -> list[Path]:
    """Every body figure of a run (none when it has no bodies); returns the PNG paths."""
    run_dir = Path(run_dir)
    csv = run_dir / "series.csv"
    if not csv.exists():
        return []
    out = run_dir / "figures"
    out.mkdir(exist_ok=True)
    return plot_body_motion(run_dir, out) + plot_strains(run_dir, out) + plot_body_snapshots(run_dir, out)
