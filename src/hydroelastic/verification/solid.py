"""Verification of the SPH solid alone (M7-M11): cantilever plate, free ring, J2 bar in tension.

- ``oscillating-plate``: Gray, Monaghan & Swift (2001) cantilever, started in its first
  mode by the beam-theory velocity profile; first period and tip amplitude against
  thin-plate theory (plane strain), 0.2541 s and V_f c0 / omega.
- ``ring-vibration``: free thin ring started in its n = 2 (and n = 3) inextensional
  ovalling mode; frequency against Hoppe's in-vacuo formula, plane strain. Then the paper's
  PVC ring (docs/method.md section 8: outer diameter 0.15 m, wall 15 mm, h / R = 0.22), whose
  n = 2 and n = 3 frequencies are reported against thin-ring (Hoppe) and thick-ring
  (Timoshenko-type: extension, shear, rotary inertia; :mod:`hydroelastic.solid.ring_theory`)
  theory, and checked against the thick one. :func:`pvc_ring_frequency` gives the predictions.
- ``plastic-bar``: 3D bar pulled by frictionless grips past yield and unloaded; the
  stress-strain path at the bar's centre against the exact uniaxial response of the
  same J2 law with linear hardening, integrated along the measured strain path.
"""
from __future__ import annotations

import math

import numpy as np

from ..solid import Material, ParticleSet, SPHSolid, annulus, box
from ..solid.ring_theory import hoppe_frequency, timoshenko_ring_frequency
from ..post.plotting import pyplot
from .base import Metric, VerificationResult, fitted_order, register

# --- shared ---------------------------------------------------------------------------------

RUBBER = Material(density=1000.0, youngs_modulus=2.0e6, poisson_ratio=0.3975)


def zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times (s) where the sampled signal y(t) changes sign, by linear interpolation."""
    s = np.nonzero(y[:-1] * y[1:] < 0.0)[0]
    return t[s] - y[s] * (t[s + 1] - t[s]) / (y[s + 1] - y[s])


def _period_from_crossings(crossings: np.ndarray) -> float:
    # a signal ~ sin(omega t) from t = 0: the second sign change closes the first period
    return float(crossings[1]) if len(crossings) >= 2 else float("nan")


# --- oscillating plate (Gray, Monaghan & Swift 2001) -----------------------------------------

PLATE_LENGTH = 0.2       # m, free length L
PLATE_THICKNESS = 0.02   # m, H
PLATE_KL = 1.875         # first cantilever mode, k L


def plate_theory() -> tuple[float, float]:
    """(omega in rad/s, c0 in m/s): thin-plate first-mode frequency and the bulk sound speed."""
    m, k = RUBBER, PLATE_KL / PLATE_LENGTH
    omega = math.sqrt(m.youngs_modulus * PLATE_THICKNESS ** 2 * k ** 4
                      / (12.0 * m.density * (1.0 - m.poisson_ratio ** 2)))
    return omega, m.sound_speed


def plate_mode_velocity(x: np.ndarray, v_f: float) -> np.ndarray:
    """Initial transverse velocity (m/s) along the plate, x (m) from the clamped root (zero inside it)."""
    kl = PLATE_KL
    k = kl / PLATE_LENGTH
    M, N = math.sin(kl) + math.sinh(kl), math.cos(kl) + math.cosh(kl)
    Q = 2.0 * (math.cos(kl) * math.sinh(kl) - math.sin(kl) * math.cosh(kl))
    xs = np.clip(x, 0.0, None)
    shape = (M * (np.cos(k * xs) - np.cosh(k * xs)) - N * (np.sin(k * xs) - np.sinh(k * xs))) / Q
    return np.where(x > 0.0, v_f * RUBBER.sound_speed * shape, 0.0)


def plate_solid(layers: int, v_f: float, **options) -> tuple[SPHSolid, np.ndarray]:
    """The cantilever with ``layers`` particles across H, clamped over L/4; returns (solid, tip particle indices)."""
    dx = PLATE_THICKNESS / layers
    clamp_layers = int(round(0.25 * PLATE_LENGTH / dx))
    pos, vol = box([-clamp_layers * dx, -0.5 * PLATE_THICKNESS], [PLATE_LENGTH, 0.5 * PLATE_THICKNESS], dx)
    particles = ParticleSet.from_positions(pos, vol, RUBBER.density, dx)
    particles.clamp(pos[:, 0] < 0.0)
    particles.velocities[:, 1] = plate_mode_velocity(pos[:, 0], v_f)
    tip = np.nonzero(pos[:, 0] > PLATE_LENGTH - dx)[0]
    return SPHSolid(particles, RUBBER, **options), tip


def run_plate(layers: int, v_f: float, periods: float = 1.25, **options) -> dict:
    """Tip deflection history of the cantilever; first period (s) and first-peak amplitude (m)."""
    omega, c0 = plate_theory()
    period = 2.0 * math.pi / omega
    solid, tip = plate_solid(layers, v_f, **options)
    p = solid.particles
    sample = period / 400.0
    times, tip_y = [0.0], [0.0]
    while solid.time < periods * period - 1e-12:
        solid.advance(sample)
        times.append(solid.time)
        tip_y.append(float(np.mean(p.positions[tip, 1] - p.reference_positions[tip, 1])))
    t, y = np.array(times), np.array(tip_y)
    measured = _period_from_crossings(zero_crossings(t, y))
    first = t <= (measured if np.isfinite(measured) else periods * period)
    return {"layers": layers, "v_f": v_f, "t": t, "y": y, "period": measured,
            "amplitude": float(np.max(np.abs(y[first]))), "amplitude_theory": v_f * c0 / omega,
            "period_theory": period, "particles": p.n, "substeps": solid.step_count}


def plot_plate(result: VerificationResult, path: str) -> None:
    """Tip deflection against time, with the thin-plate period marked; convergence when measured."""
    plt = pyplot()
    runs = result.data["runs"]
    conv = result.data.get("convergence")
    fig, axes = plt.subplots(1, 2 if conv else 1, figsize=(10 if conv else 6, 4), squeeze=False)
    ax = axes[0, 0]
    for run in runs:
        ax.plot(run["t"], run["y"] / run["amplitude_theory"], label=f"H/{run['layers']}, V_f = {run['v_f']:g}")
    period = runs[0]["period_theory"]
    for k in (0.5, 1.0):
        ax.axvline(k * period, color="k", ls="--", lw=0.8)
    ax.axhline(1.0, color="0.5", lw=0.5); ax.axhline(-1.0, color="0.5", lw=0.5)
    ax.set_xlabel("t (s)"); ax.set_ylabel("tip deflection / (V_f c0 / omega)")
    ax.set_title(f"oscillating plate; theory period {period:.4f} s (dashed: T/2, T)")
    ax.grid(alpha=0.3); ax.legend(fontsize=7)
    if conv:
        ax = axes[0, 1]
        ax.loglog(conv["layers"], conv["errors"], "o-", label=f"|T - T_theory| / T_theory, order {conv['order']:.2f}")
        ax.set_xlabel("particles across H"); ax.set_ylabel("relative period error")
        ax.grid(alpha=0.3, which="both"); ax.legend(fontsize=7)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("oscillating-plate", "SPH cantilever plate (Gray, Monaghan & Swift 2001): period and amplitude vs plate theory",
          plot=plot_plate)
def oscillating_plate(quick: bool) -> VerificationResult:
    """First period within 5 % of 0.2541 s and tip amplitude within 10 % of V_f c0 / omega."""
    result = VerificationResult("oscillating-plate")
    layers = 5 if quick else 10
    for v_f in (0.001, 0.01):
        run = run_plate(layers, v_f)
        tag = f"H{layers}_Vf{v_f:g}"
        # thin-plate theory neglects shear and rotary inertia (+0.7 % period at L/H = 10) and the
        # clamp's compliance; 5 % and 10 % are the tolerances the issue sets
        result.metrics[f"{tag}_period"] = Metric(run["period"], run["period_theory"], 0.05, kind="rel", unit="s")
        result.metrics[f"{tag}_amplitude"] = Metric(run["amplitude"], run["amplitude_theory"], 0.10, kind="rel",
                                                    unit="m")
        result.notes.append(f"H/{layers}, V_f {v_f:g}: period {run['period']:.4f} s (theory "
                            f"{run['period_theory']:.4f}), amplitude {1e3 * run['amplitude']:.3f} mm (theory "
                            f"{1e3 * run['amplitude_theory']:.3f}), {run['particles']} particles, "
                            f"{run['substeps']} sub-steps")
        result.data.setdefault("runs", []).append(run)
    if not quick:
        levels = [5, 10, 20]
        periods = {r["layers"]: r["period"] for r in result.data["runs"] if r["v_f"] == 0.001}
        for n in levels:
            if n not in periods:
                periods[n] = run_plate(n, 0.001)["period"]
        period_theory = result.data["runs"][0]["period_theory"]
        errors = [abs(periods[n] - period_theory) / period_theory for n in levels]
        order = fitted_order(levels, errors)
        result.data["convergence"] = {"layers": levels, "errors": errors, "order": order}
        # the error must fall with refinement: a positive fitted order (first order or better expected)
        result.metrics["period_convergence_order"] = Metric(order, None, 0.5, kind="min")
        result.metrics["H20_period"] = Metric(periods[20], period_theory, 0.03, kind="rel", unit="s")
        result.notes.append("period error at H/5, H/10, H/20: " + ", ".join(f"{e:.4f}" for e in errors))
    return result


# --- free ring (Hoppe) ------------------------------------------------------------------------

RING_RADIUS = 0.1      # m, mean radius R
RING_THICKNESS = 0.01  # m, wall thickness h


def ring_frequency(n: int, material: Material = RUBBER) -> float:
    """Hoppe's in-vacuo frequency (Hz) of the thin ring's flexural mode n, plane strain E' = E / (1 - nu^2)."""
    e_plane = material.youngs_modulus / (1.0 - material.poisson_ratio ** 2)
    inertia = RING_THICKNESS ** 3 / 12.0
    omega2 = (e_plane * inertia * n ** 2 * (n ** 2 - 1) ** 2
              / (material.density * RING_THICKNESS * RING_RADIUS ** 4 * (n ** 2 + 1)))
    return math.sqrt(omega2) / (2.0 * math.pi)


# the paper's PVC ring (docs/method.md section 8)
PVC = Material(density=1700.0, youngs_modulus=3.4e9, poisson_ratio=0.38)
PVC_OUTER_RADIUS = 0.075   # m (outer diameter 0.15 m)
PVC_THICKNESS = 0.015      # m
PVC_RADIUS = PVC_OUTER_RADIUS - 0.5 * PVC_THICKNESS  # m, mean radius 0.0675


def pvc_ring_frequency(n: int, thick: bool = True) -> float:
    """In-vacuo frequency (Hz) of the paper's PVC ring's flexural mode n, plane strain.

    ``thick``: the Timoshenko-type ring (extension, shear deformation with k = 5/6, rotary inertia;
    :func:`hydroelastic.solid.ring_theory.timoshenko_ring_frequency`): n = 2: 596.8 Hz, n = 3:
    1615.8 Hz. Otherwise Hoppe's thin ring: n = 2: 620.5 Hz, n = 3: 1755.1 Hz.
    """
    args = (n, PVC.youngs_modulus, PVC.poisson_ratio, PVC.density, PVC_RADIUS, PVC_THICKNESS)
    return timoshenko_ring_frequency(*args) if thick else hoppe_frequency(*args)


def run_ring(layers: int, n: int, periods: float = 1.15, speed: float = 0.02, stagger: bool = False,
             material: Material = RUBBER, radius: float = RING_RADIUS, thickness: float = RING_THICKNESS,
             f_theory: float | None = None, **options) -> dict:
    """Free ring started in mode n (radial velocity ``speed`` m/s); its modal coordinate and frequency (Hz).

    Default: the rubber ring (R = 0.1 m, h = 0.01 m) against Hoppe; ``material``, ``radius`` (mean, m),
    ``thickness`` (m) and the reference ``f_theory`` (Hz, sets the sampling) give another ring.
    """
    dx = thickness / layers
    pos, vol = annulus([0.0, 0.0], radius - 0.5 * thickness, radius + 0.5 * thickness, dx, stagger=stagger)
    particles = ParticleSet.from_positions(pos, vol, material.density, dx)
    theta = np.arctan2(pos[:, 1], pos[:, 0])
    radial = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    hoop = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    # inextensional mode: w = A cos(n theta), u_theta = -(A / n) sin(n theta)
    particles.velocities[:] = speed * (np.cos(n * theta)[:, None] * radial - np.sin(n * theta)[:, None] * hoop / n)
    solid = SPHSolid(particles, material, **options)
    if f_theory is None:
        f_theory = (ring_frequency(n) if (material is RUBBER and radius == RING_RADIUS and thickness == RING_THICKNESS)
                    else hoppe_frequency(n, material.youngs_modulus, material.poisson_ratio, material.density, radius,
                                         thickness))
    sample = 1.0 / (f_theory * 200.0)
    weight = particles.mass * np.cos(n * theta)
    r0 = np.linalg.norm(pos, axis=1)
    times, modal = [0.0], [0.0]
    while solid.time < periods / f_theory - 1e-12:
        solid.advance(sample)
        rel = particles.positions - particles.centre_of_mass()
        times.append(solid.time)
        # the cos(n theta) component of the radial displacement: other modes are orthogonal to it
        modal.append(float(np.sum(weight * (np.linalg.norm(rel, axis=1) - r0)) / np.sum(weight * np.cos(n * theta))))
    t, a = np.array(times), np.array(modal)
    period = _period_from_crossings(zero_crossings(t, a))
    return {"n": n, "layers": layers, "t": t, "modal": a, "frequency": 1.0 / period, "frequency_theory": f_theory,
            "particles": particles.n, "substeps": solid.step_count}


def plot_ring(result: VerificationResult, path: str) -> None:
    """Modal radial displacement against time and measured against Hoppe frequencies."""
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    for run in result.data["runs"]:
        ax.plot(run["t"] * run["frequency_theory"], run["modal"] / np.max(np.abs(run["modal"])),
                label=f"n = {run['n']}, {run['layers']} layers")
    for k in (0.5, 1.0):
        ax.axvline(k, color="k", ls="--", lw=0.8)
    ax.set_xlabel("t f_theory"); ax.set_ylabel("cos(n theta) radial displacement (normalised)")
    ax.set_title("free ring, theory period dashed"); ax.grid(alpha=0.3); ax.legend(fontsize=7)
    ns = np.array([2, 3, 4])
    bx.plot(ns, [ring_frequency(int(n)) for n in ns], "k--", label="Hoppe, plane strain, in vacuo")
    for run in result.data["runs"]:
        bx.plot(run["n"], run["frequency"], "o", label=f"SPH n = {run['n']}: {run['frequency']:.2f} Hz")
    bx.set_xlabel("mode n"); bx.set_ylabel("frequency (Hz)"); bx.grid(alpha=0.3); bx.legend(fontsize=7)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("ring-vibration", "free elastic ring, n = 2 and 3 ovalling frequencies vs thin-ring theory (Hoppe)",
          plot=plot_ring)
def ring_vibration(quick: bool) -> VerificationResult:
    """n = 2 frequency within 5 % of 6.01 Hz, n = 3 within 7 % of 16.99 Hz; PVC ring within 3 % of thick theory."""
    result = VerificationResult("ring-vibration")
    layers = 4 if quick else 8
    for n, tol in ((2, 0.05), (3, 0.07)):
        run = run_ring(layers, n)
        # thin-ring theory neglects shear and rotary inertia, which lower f_n by ~ (n h / R)^2 / 12 or so:
        # more for n = 3, hence its wider tolerance
        result.metrics[f"n{n}_frequency"] = Metric(run["frequency"], run["frequency_theory"], tol, kind="rel",
                                                   unit="Hz")
        result.notes.append(f"n = {n}, {layers} layers: {run['frequency']:.3f} Hz (theory "
                            f"{run['frequency_theory']:.3f}), {run['particles']} particles, {run['substeps']} sub-steps")
        result.data.setdefault("runs", []).append(run)
    # the paper's PVC ring, h / R = 0.22: the thick-ring correction is -3.8 % at n = 2, -7.9 % at n = 3
    for n in (2, 3):
        thin, thick = pvc_ring_frequency(n, thick=False), pvc_ring_frequency(n)
        run = run_ring(layers, n, material=PVC, radius=PVC_RADIUS, thickness=PVC_THICKNESS, f_theory=thick,
                       speed=0.05)
        # the SPH ring has all of extension, shear and rotary inertia: it is checked against the thick theory
        result.metrics[f"pvc_n{n}_frequency"] = Metric(run["frequency"], thick, PVC_TOLERANCE[n], kind="rel",
                                                       unit="Hz", note=f"thin-ring (Hoppe) {thin:.1f} Hz")
        result.notes.append(f"PVC ring n = {n}, {layers} layers: SPH {run['frequency']:.1f} Hz; thick-ring theory "
                            f"{thick:.1f} Hz, thin-ring (Hoppe) {thin:.1f} Hz; {run['particles']} particles")
        result.data.setdefault("pvc_runs", []).append(run)
    return result


#: tolerance of the PVC ring's SPH frequency against the thick-ring theory, per mode
#: (measured at 4 layers: -0.3 % at n = 2, +0.9 % at n = 3, where the thin theory is off by 4 % and 7 %)
PVC_TOLERANCE = {2: 0.03, 3: 0.03}


# --- J2 bar in uniaxial tension -----------------------------------------------------------------

STEEL = Material(density=7850.0, youngs_modulus=200.0e9, poisson_ratio=0.3, yield_stress=250.0e6,
                 hardening_modulus=20.0e9)


def uniaxial_response(strain: np.ndarray, material: Material) -> np.ndarray:
    """Exact uniaxial stress (Pa) of the J2 linear-hardening law along a strain path (1D return map)."""
    E, H = material.youngs_modulus, material.hardening_modulus
    sigma, alpha, out = 0.0, 0.0, np.zeros(len(strain))
    for k in range(1, len(strain)):
        trial = sigma + E * (strain[k] - strain[k - 1])
        excess = abs(trial) - (material.yield_stress + H * alpha)
        if excess > 0.0:
            d_alpha = excess / (E + H)
            trial -= math.copysign(E * d_alpha, trial)
            alpha += d_alpha
        sigma = out[k] = trial
    return out


def run_bar(cross: int, peak_yields: float = 4.0, transits: float = 12.0, **options) -> dict:
    """Pull a 3D bar (``cross`` particles across, 5 widths long) to ``peak_yields`` yield strains and unload."""
    m = STEEL
    width = 0.01
    dx = width / cross
    free = 5 * cross
    grip = 3
    half = 0.5 * (free + 2 * grip) * dx
    pos, vol = box([-half, -0.5 * width, -0.5 * width], [half, 0.5 * width, 0.5 * width], dx)
    particles = ParticleSet.from_positions(pos, vol, m.density, dx)
    grips = np.abs(pos[:, 0]) > 0.5 * free * dx
    particles.clamp(grips, axes=0)  # frictionless grips: only the axial motion is imposed
    eps_peak = peak_yields * m.yield_stress / m.youngs_modulus
    sigma_peak = m.yield_stress + m.tangent_modulus * (eps_peak - m.yield_stress / m.youngs_modulus)
    eps_back = sigma_peak / m.youngs_modulus  # elastic unloading to about zero stress
    t_load = transits * free * dx / m.wave_speed
    t_unload = 0.5 * t_load

    def strain_rate(t):
        # cosine ramps start and stop each leg smoothly, so the bar is loaded without ringing
        if t < t_load:
            return 0.5 * eps_peak * math.pi / t_load * math.sin(math.pi * t / t_load)
        if t < t_load + t_unload:
            return -0.5 * eps_back * math.pi / t_unload * math.sin(math.pi * (t - t_load) / t_unload)
        return 0.0

    x_ref = pos[:, 0].copy()
    solid = SPHSolid(particles, m, prescribed_velocity=lambda t: np.stack(
        [x_ref * strain_rate(t)] + [np.zeros_like(x_ref)] * 2, axis=1), **options)
    centre = np.nonzero(np.abs(pos[:, 0]) < 0.75 * dx)[0]
    samples = 300
    t_end = t_load + t_unload
    strain, stress, lateral = [0.0], [0.0], [0.0]
    for k in range(samples):
        solid.advance(t_end / samples)
        eps = solid.strain()[centre]
        sig = solid.stress()[centre]
        # log strain: the Jaumann-rate law integrates the rate of deformation, d(ln stretch) in uniaxial tension
        strain.append(float(np.mean(np.log1p(eps[:, 0, 0]))))
        stress.append(float(np.mean(sig[:, 0, 0])))
        lateral.append(float(np.max(np.abs(np.mean(sig[:, 1:, 1:], axis=0)))))
    strain, stress = np.array(strain), np.array(stress)
    return {"cross": cross, "strain": strain, "stress": stress, "reference": uniaxial_response(strain, m),
            "lateral": np.array(lateral), "particles": particles.n, "substeps": solid.step_count,
            "peak_index": int(np.argmax(strain))}


def plot_bar(result: VerificationResult, path: str) -> None:
    """Stress-strain at the bar centre against the exact uniaxial J2 response."""
    plt = pyplot()
    run = result.data["run"]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(1e3 * run["strain"], 1e-6 * run["stress"], "o", ms=2.5, label=f"SPH, {run['cross']} particles across")
    ax.plot(1e3 * run["strain"], 1e-6 * run["reference"], "k-", lw=1, label="exact uniaxial J2, linear hardening")
    ax.plot(1e3 * run["strain"], 1e-6 * run["lateral"], "-", lw=0.8, label="|lateral stress| (SPH)")
    ax.set_xlabel("axial log strain (1e-3)"); ax.set_ylabel("axial stress (MPa)")
    ax.set_title("J2 bar: tension past yield, elastic unloading"); ax.grid(alpha=0.3); ax.legend(fontsize=7)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("plastic-bar", "3D J2 bar with linear hardening in tension and unloading vs the exact uniaxial response",
          plot=plot_bar)
def plastic_bar(quick: bool) -> VerificationResult:
    """Centre stress-strain path within 2 % of the exact one; unloading slope E within 2 %."""
    result = VerificationResult("plastic-bar")
    run = run_bar(4 if quick else 8)
    peak = run["peak_index"]
    scale = float(np.max(np.abs(run["reference"])))
    error = float(np.max(np.abs(run["stress"] - run["reference"]))) / scale
    result.metrics["stress_max_error"] = Metric(error, 0.0, 0.02, kind="max", note="relative to the peak stress")
    unload = slice(peak + 5, len(run["strain"]) - 5)
    slope = float(np.polyfit(run["strain"][unload], run["stress"][unload], 1)[0])
    result.metrics["unloading_modulus"] = Metric(slope, STEEL.youngs_modulus, 0.02, kind="rel", unit="Pa")
    plastic = run["strain"][peak] - run["stress"][peak] / STEEL.youngs_modulus
    result.notes.append(f"{run['cross']} across, {run['particles']} particles, {run['substeps']} sub-steps: peak "
                        f"strain {run['strain'][peak]:.5f}, stress {run['stress'][peak] / 1e6:.2f} MPa (exact "
                        f"{run['reference'][peak] / 1e6:.2f}), plastic strain {plastic:.5f}; max lateral stress "
                        f"{np.max(run['lateral']) / 1e6:.3f} MPa")
    result.data["run"] = run
    return result
