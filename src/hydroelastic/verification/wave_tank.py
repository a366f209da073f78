"""Verification of the wave tank: the tanker's wave made, carried and absorbed (docs/wave-tank.md).

The tank of ``cases/wave-tank.toml`` (lambda = 2 m, H = 0.12 m, depth 1 m, Fenton's stream-function wave)
with a generation zone of one wavelength at x = 0 and an absorption zone at the far end; gauges 1, 2, 3 and
4 wavelengths past the generation zone, and one a quarter wavelength past the second for the two-gauge
separation; cells five times longer than tall (:data:`ASPECT`). The tolerances are the wave-tank issue's,
at 40 cells per wavelength (12 per height): heights within 3 % of the target, periods within 1 %,
the second harmonic within 15 % of the theory's, the reflection coefficient at most 5 %, the liquid volume
within 0.5 % with the zones' exchange accounted.
"""
from __future__ import annotations

import functools
import math
import tempfile
from pathlib import Path

import numpy as np

from ..post.plotting import pyplot
from .base import Metric, VerificationResult, progress, register

LENGTH, HEIGHT, DEPTH = 2.0, 0.12, 1.0  # m: the tanker's wave at Lpp = 2 m (cases/wave-tank.toml)
CURRENT = 0.226 * math.sqrt(9.81 * LENGTH)  # m/s: Fr = 0.226 at Lpp = 2 m
GENERATION, WORKING, ABSORPTION = 1.0, 4.5, 2.0  # wavelengths
AIR = 0.3  # m of air above the still water
PAST = (1.0, 2.0, 3.0, 4.0)  # gauges, wavelengths past the generation zone
PAIR = (2.0, 2.25)  # the two-gauge separation's gauges (0.25 lambda apart)
ANALYSED = 5  # periods at the end of each record
HEIGHT_TOL, PERIOD_TOL, HARMONIC_TOL = 0.03, 0.01, 0.15
REFLECTION_TOL, VOLUME_TOL = 0.05, 0.005
#: quick runs end when the wave has run five periods at the farthest gauge (about 11 s to arrive); the
#: full runs last 20 periods (the issue's volume check)
QUICK_END, FULL_PERIODS = 18.0, 20
#: the cells are five times longer than tall: 40 per wavelength are then 12 per wave height, the issue's
#: "at least 10 per height" (the height, not the length, is what the surface needs: docs/notes/wave-tank.md)
ASPECT = 5.0
#: cells per wavelength: the quick runs', and the full runs' where the targets hold (with 20 and 80 beside
#: them for the loss of height against resolution)
QUICK_CELLS, TARGET_CELLS, FULL_CELLS = 20, 40, (20, 40, 80)


def _case(cells_per_wavelength: int, end: float, *, current: float = 0.0, across: int = 0,
          absorption: float = ABSORPTION, aspect: float = 1.0):
    """The verification tank as a validated Case: 2D, or 3D with ``across`` cells between a side wall and the
    symmetry plane (both free-slip walls); cells ``aspect`` times longer (and in 3D wider) than tall."""
    from ..config.loader import validate_case
    dx = LENGTH / cells_per_wavelength
    dz = dx / aspect
    length = (GENERATION + WORKING + absorption) * LENGTH
    three = across > 0
    lower = [0.0, 0.0, 0.0] if three else [0.0, 0.0]
    upper = [length, across * dx, DEPTH + AIR] if three else [length, DEPTH + AIR]
    gauges = sorted(set(PAST) | set(PAIR))
    probes = []
    for past in gauges:
        x = (GENERATION + past) * LENGTH
        if three:
            for j in range(across):
                probes.append({"name": f"eta_{past:g}_y{j}", "quantity": "surface_elevation",
                               "point": [x, (j + 0.5) * dx, DEPTH]})
        else:
            probes.append({"name": f"eta_{past:g}", "quantity": "surface_elevation", "point": [x, DEPTH]})
    probes.append({"name": "liquid_volume", "quantity": "liquid_volume"})
    wall = {"type": "wall", "slip": True}
    ends = {"type": "periodic"} if current else wall
    boundaries = {"x_low": ends, "x_high": ends, ("z_low" if three else "y_low"): wall,
                  ("z_high" if three else "y_high"): {"type": "outflow"}}
    if three:
        boundaries |= {"y_low": wall, "y_high": wall}
    data = {"name": "wave-verification", "domain": {"dimension": 3 if three else 2, "lower": lower, "upper": upper},
            "grid": {"dx": dx if aspect == 1.0 else ([dx, dx, dz] if three else [dx, dz])},
            "time": {"end": float(end), "max_dt": 0.01},
            "waves": {"theory": "stream-function", "height": HEIGHT, "length": LENGTH, "depth": DEPTH,
                      "current": float(current), "generation_length": GENERATION, "absorption_length": absorption},
            "fluids": [{"name": "air", "phase": "gas", "density": 1.2, "viscosity": 1.8e-5},
                       {"name": "water", "phase": "liquid", "density": 1000.0, "viscosity": 1e-3}],
            "boundaries": boundaries, "probes": probes,
            "output": {"interval": 0.02, "fields_interval": 0.0, "figures": False}}
    return validate_case(data, "wave verification tank")


def _run(cells_per_wavelength: int, end: float, *, current: float = 0.0, across: int = 0,
         absorption: float = ABSORPTION, aspect: float = ASPECT) -> tuple[dict, dict]:
    """(series, summary) of one tank run; cached, so problems that share a run make it once per process."""
    return _cached_run(int(cells_per_wavelength), float(end), float(current), int(across), float(absorption),
                       float(aspect))


@functools.lru_cache(maxsize=8)
def _cached_run(cells_per_wavelength: int, end: float, current: float, across: int,
                absorption: float, aspect: float) -> tuple[dict, dict]:
    """:func:`_run` with every argument positional, the cache's key."""
    import json

    from ..io.series import read_series
    from ..simulation import run_case
    case = _case(cells_per_wavelength, end, current=current, across=across, absorption=absorption, aspect=aspect)
    label = (f"lambda / {cells_per_wavelength}" + (f", cells {aspect:g}:1" if aspect != 1.0 else "")
             + (f", current {current:.3g} m/s" if current else "")
             + (f", 3D ({across} cells across)" if across else "") + f", absorption {absorption:g} lambda")
    progress(f"{label}: to t = {end:g} s")
    with tempfile.TemporaryDirectory() as tmp:
        run_case(case, Path(tmp), progress=False)
        progress(f"{label}: done")
        return read_series(Path(tmp) / "series.csv"), json.loads((Path(tmp) / "summary.json").read_text())


def _wave(current: float = 0.0):
    from ..waves.theory import make_wave
    return make_wave("stream-function", HEIGHT, DEPTH, length=LENGTH, current=current)


def _end(quick: bool, wave) -> float:
    """End time (s) of the 2D runs without current."""
    return QUICK_END if quick else FULL_PERIODS * wave.absolute_period


def _statistics(series: dict, name: str, period: float, until: float | None = None):
    """Zero-up-crossing height and period of the last ANALYSED periods of a gauge (up to ``until``, s)."""
    from ..waves.analysis import wave_height_period
    t, eta = series["time"], series[name]
    if until is not None:
        keep = t <= until + 1e-9
        t, eta = t[keep], eta[keep]
    return wave_height_period(t, eta, ANALYSED, period_guess=period)


def _heights(series: dict, wave) -> tuple[np.ndarray, np.ndarray]:
    """Heights (m) and periods (s) at the gauges PAST the generation zone."""
    stats = [_statistics(series, f"eta_{p:g}", wave.absolute_period) for p in PAST]
    return np.array([s.height for s in stats]), np.array([s.period for s in stats])


def _decay(heights: np.ndarray) -> float:
    """Relative height loss per wavelength (1): minus the slope of ln H against the gauges' x / lambda."""
    return float(-np.polyfit(np.array(PAST), np.log(heights), 1)[0])


def plot_wave_propagation(result: VerificationResult, path: str) -> None:
    """Height against distance past the generation zone at each resolution, with the target and its band."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    past = np.array(PAST)
    ax.axhspan(1 - HEIGHT_TOL, 1 + HEIGHT_TOL, color="0.88", label="target +-3 %")
    for run in result.data["runs"]:
        ax.plot(past, np.array(run["heights"]) / HEIGHT, "o-", label=run["label"])
    ax.set_xlabel("distance past the generation zone (wavelengths)")
    ax.set_ylabel("H / H_target")
    ax.set_title(f"the tanker's wave (lambda = {LENGTH:g} m, H = {HEIGHT:g} m) along the tank", fontsize=10)
    ax.grid(alpha=0.3); ax.legend(fontsize=8)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


def _volume_metric(result: VerificationResult, tag: str, series: dict, summary: dict, end: float) -> None:
    """The liquid volume balance: the change of the tank's liquid less what the zones added, over V(0)."""
    volume = series["liquid_volume"]
    balance = abs(volume[-1] - volume[0] - summary["liquid_relaxed"]) / volume[0]
    result.metrics[f"{tag}_volume_balance"] = Metric(
        float(balance), 0.0, VOLUME_TOL, note=f"|V(t) - V(0) - zones' exchange| / V(0) over {end:.3g} s")


@register("wave-propagation", "2D wave tank: the tanker's wave at 1-4 wavelengths past the generation zone, "
          "height, period, second harmonic, volume balance, decay with resolution", plot=plot_wave_propagation)
def wave_propagation(quick: bool) -> VerificationResult:
    """Heights within 3 %, periods within 1 %, second harmonic within 15 %, volume balance within 0.5 %."""
    from ..waves.analysis import harmonic_amplitudes
    result = VerificationResult("wave-propagation")
    wave = _wave()
    end = _end(quick, wave)
    decays = []
    for n in ((QUICK_CELLS,) if quick else FULL_CELLS):
        series, summary = _run(n, end)
        heights, measured = _heights(series, wave)
        tag = f"{n}_per_wavelength"
        decay = _decay(heights)
        decays.append(decay)
        result.notes.append(f"lambda / {n} ({n * HEIGHT / LENGTH * ASPECT:.3g} cells per H): H / H_target = "
                            f"{', '.join(f'{h / HEIGHT:.3f}' for h in heights)} at "
                            f"{', '.join(f'{p:g}' for p in PAST)} lambda; decay {100 * decay:.2f} % per wavelength")
        result.data.setdefault("runs", []).append({"label": f"lambda / {n} (cells {LENGTH / n:.4g} x "
                                                            f"{LENGTH / n / ASPECT:.4g} m)",
                                                   "heights": heights.tolist()})
        if n != (QUICK_CELLS if quick else TARGET_CELLS):
            continue  # the targets hold at 40 cells per wavelength; the others give the decay
        result.metrics[f"{tag}_height_error_max"] = Metric(
            float(np.max(np.abs(heights / HEIGHT - 1))), 0.0, HEIGHT_TOL, note="max |H / H_target - 1| at 1-4 lambda")
        result.metrics[f"{tag}_period_error_max"] = Metric(
            float(np.max(np.abs(measured / wave.absolute_period - 1))), 0.0, PERIOD_TOL, note="max |T / T_theory - 1|")
        t = series["time"]
        amplitudes = harmonic_amplitudes(t, series[f"eta_{PAST[0]:g}"], wave.absolute_period, 2, ANALYSED)
        second = wave.harmonics(2)[1]
        result.metrics[f"{tag}_second_harmonic_error"] = Metric(
            float(abs(amplitudes[1] / second - 1)), 0.0, HARMONIC_TOL,
            note=f"second harmonic at 1 lambda past the zone against the theory's {second:.4g} m")
        _volume_metric(result, tag, series, summary, end)
    if len(decays) > 1:
        result.metrics["decay_ratio_with_refinement"] = Metric(
            float(max(b / a for a, b in zip(decays, decays[1:]))), 0.0, (-1.0, 1.0), kind="range",
            note="decay per wavelength at dx / 2 over that at dx: must fall with refinement")
    return result


@register("wave-reflection", "2D wave tank: reflection coefficient of the absorption zone (Goda & Suzuki's "
          "two-gauge method) against the zone length")
def wave_reflection(quick: bool) -> VerificationResult:
    """K_r at most 5 % with an absorption zone of one to two wavelengths."""
    from ..waves.analysis import incident_reflected
    result = VerificationResult("wave-reflection")
    wave = _wave()
    end = _end(quick, wave)
    plan = [(QUICK_CELLS, ABSORPTION)] if quick else [(TARGET_CELLS, z) for z in (1.0, 1.5, 2.0)]
    for n, zone in plan:
        series, _ = _run(n, end, absorption=zone)
        a, b = (f"eta_{p:g}" for p in PAIR)
        r = incident_reflected(series["time"], series[a], series[b], (PAIR[1] - PAIR[0]) * LENGTH, LENGTH,
                               wave.absolute_period, ANALYSED)
        result.metrics[f"{n}_per_wavelength_zone_{zone:g}_reflection"] = Metric(
            r.coefficient, 0.0, REFLECTION_TOL, note=f"K_r = a_R / a_I, absorption zone {zone:g} lambda")
    return result


@register("wave-current", "2D wave tank on the towing current (Fr = 0.226): Doppler-shifted period and height "
          "at the gauges")
def wave_current(quick: bool) -> VerificationResult:
    """Period at the gauges within 1 % of lambda / (c + U), height within 5 %, volume balance within 0.5 %."""
    result = VerificationResult("wave-current")
    wave = _wave(CURRENT)
    n = QUICK_CELLS if quick else TARGET_CELLS
    end = 10.0 if quick else 20 * wave.absolute_period + 8.0
    series, summary = _run(n, end, current=CURRENT)
    heights, periods = _heights(series, wave)
    _volume_metric(result, f"{n}_per_wavelength", series, summary, end)
    result.metrics[f"{n}_per_wavelength_period_error_max"] = Metric(
        float(np.max(np.abs(periods / wave.absolute_period - 1))), 0.0, PERIOD_TOL,
        note=f"against the Doppler-shifted {wave.absolute_period:.4g} s (intrinsic {wave.period:.4g} s)")
    result.metrics[f"{n}_per_wavelength_height_error_max"] = Metric(
        float(np.max(np.abs(heights / HEIGHT - 1))), 0.0, 0.05, note="max |H / H_target - 1| at 1-4 lambda")
    return result
