"""Verification of the wave theories (waves/theory.py): the stream-function wave against itself and Stokes.

``wave-theory``: the tank's wave (lambda = 2 m, H = 0.12 m, d = 1 m, on the towing current) converged in
the number of Fourier modes and satisfying the free-surface conditions between the collocation points; a
low wave (H / lambda = 0.005) against second-order Stokes and Fenton's (1985) third-order coefficients; the
phase speed of steep deep-water waves against Fenton's (1985) fifth-order deep-water expansion.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..post.plotting import pyplot
from ..waves.theory import THEORIES, make_wave
from .base import Metric, VerificationResult, register

GRAVITY = 9.81
#: the tank's wave (docs/method.md section 8 at Lpp = 2 m, cases/wave-tank.toml): lambda / Lpp = 1,
#: H / Lpp = 0.06, depth lambda / 2, towing speed Fr = U / sqrt(g Lpp) = 0.226
TANKER = dict(height=0.12, depth=1.0, length=2.0)
TANKER_CURRENT = 0.226 * math.sqrt(GRAVITY * 2.0)
#: the low wave for the comparison with Stokes: H / lambda = 0.005 at d = lambda / 4 (k d = pi / 2)
LOW = dict(height=0.01, depth=0.5, length=2.0)
#: steep deep-water waves for the phase speed (d = 20 lambda: k d = 126)
DEEP_STEEPNESS = (0.06, 0.1)


def _fenton_third_order(kd: float) -> tuple[float, float]:
    """Fenton (1985), with S = sech 2kd: B31 (first harmonic of k eta at eps^3, eps = kH/2) and C2
    (phase speed sqrt(g/k)(C0 + C2 eps^2), Stokes' first definition)."""
    s = 1.0 / math.cosh(2.0 * kd)
    b31 = -3.0 * (1 + 3 * s + 3 * s * s + 2 * s ** 3) / (8.0 * (1 - s) ** 3)
    c2 = math.sqrt(math.tanh(kd)) * (2 + 7 * s * s) / (4.0 * (1 - s) ** 2)
    return b31, c2


def surface_residuals(wave) -> tuple[float, float]:
    """Largest kinematic and dynamic free-surface residuals midway between the stream function's 2N collocation
    points over a wavelength: (u - c) eta_x - w relative to c k H / 2, and the spread of Bernoulli's
    (u - c)^2 / 2 + w^2 / 2 + g eta relative to g H (eta_x by a fourth-order difference, h = lambda / 2000)."""
    n = wave.order
    x = (np.arange(2 * n) + 0.5) * wave.length / (2 * n)
    h = wave.length / 2000
    eta = wave.elevation(x, 0.0)
    slope = (-wave.elevation(x + 2 * h, 0.0) + 8 * wave.elevation(x + h, 0.0) - 8 * wave.elevation(x - h, 0.0)
             + wave.elevation(x - 2 * h, 0.0)) / (12 * h)
    u, w = wave.velocity(x, eta, 0.0)
    c = wave.celerity
    kinematic = np.max(np.abs((u - c) * slope - w)) / (c * wave.wavenumber * wave.height / 2)
    bernoulli = 0.5 * ((u - c) ** 2 + w ** 2) + wave.gravity * eta
    return float(kinematic), float(np.ptp(bernoulli) / (wave.gravity * wave.height))


def plot_wave_theory(result: VerificationResult, path: str) -> None:
    """eta over one wavelength for the three theories (tanker wave); the change of c and of eta with N."""
    plt = pyplot()
    d = result.data
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    for theory, style in zip(THEORIES, ("C0--", "C1-.", "k-")):
        ax.plot(d["x"], d["eta"][theory], style, label=theory)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("x (m)"); ax.set_ylabel("eta (m)"); ax.grid(alpha=0.3); ax.legend(fontsize=8)
    ax.set_title(f"tanker wave: lambda = {TANKER['length']} m, H = {TANKER['height']} m, d = {TANKER['depth']} m",
                 fontsize=9)
    ax = axes[1]
    orders = np.array(d["orders"])
    ax.semilogy(orders[:-1], np.maximum(d["c_change"], 1e-17), "o-", label="|c(N) - c(N_ref)| / c")
    ax.semilogy(orders[:-1], np.maximum(d["eta_change"], 1e-17), "s-", label="max |eta(N) - eta(N_ref)| / H")
    ax.axvline(d["default_order"], color="k", ls=":", lw=0.8, label=f"default N = {d['default_order']}")
    ax.set_xlabel("Fourier modes N"); ax.set_ylabel("change against N_ref = 40"); ax.grid(alpha=0.3)
    ax.legend(fontsize=8); ax.set_title("stream function: convergence with N", fontsize=9)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("wave-theory", "stream-function wave: converged in N, surface conditions between collocation points, "
          "Stokes agreement at low steepness, deep-water phase speed vs fifth order", plot=plot_wave_theory)
def wave_theory(quick: bool) -> VerificationResult:
    """The wave theories against themselves and the Stokes expansions (quick: the same, it takes ~0.1 s)."""
    result = VerificationResult("wave-theory")
    m = result.metrics

    # --- the tanker wave: order, convergence in N, the surface conditions (and the time to make it, noted)
    start = time.perf_counter()
    wave = make_wave("stream-function", **TANKER, current=TANKER_CURRENT)
    elapsed = time.perf_counter() - start
    doubled = make_wave("stream-function", **TANKER, current=TANKER_CURRENT, order=2 * wave.order)
    m["tanker_order"] = Metric(wave.order, None, (10, 32), kind="range", unit="1",
                               note="default N for H/lambda = 0.06 (the brief's 10-32)")
    m["tanker_c_change_N_to_2N"] = Metric(abs(doubled.intrinsic_celerity / wave.intrinsic_celerity - 1), 0.0, 1e-8,
                                          unit="1", note="geometric convergence in N: the brief's bound 1e-8")
    xs = np.arange(512) * TANKER["length"] / 512
    m["tanker_eta_change_N_to_2N"] = Metric(float(np.max(np.abs(doubled.elevation(xs, 0.0) - wave.elevation(xs, 0.0))))
                                            / wave.height, 0.0, 1e-6, unit="1",
                                            note="largest over a wavelength, relative to H; the default order "
                                                 "targets ~1e-6 in eta")
    kinematic, dynamic = surface_residuals(wave)
    # converged to ~1e-7 in eta (the truncation estimate), so the residuals between the points are of that size
    m["tanker_kinematic_residual"] = Metric(kinematic, 0.0, 1e-6, unit="1",
                                            note="(u - c) eta_x - w over c k H/2, midway between collocation points")
    m["tanker_dynamic_residual"] = Metric(dynamic, 0.0, 1e-6, unit="1",
                                          note="spread of Bernoulli along the surface over g H, between the points")
    m["tanker_mean_level"] = Metric(abs(float(np.mean(wave.elevation(np.arange(1024) * 2.0 / 1024, 0.0))))
                                    / wave.height, 0.0, 1e-13, unit="1", note="exact trigonometric mean: round-off")
    # the solve's wall time is reported, not judged: a timing bound would fail on a busy machine, and
    # the suite runs this problem (speed is measured in benchmarks/)
    result.notes.append(f"tanker wave: N = {wave.order}, T = {wave.period:.9f} s (intrinsic), celerity "
                        f"{wave.celerity:.9f} m/s with U = {TANKER_CURRENT:.4f} m/s, absolute period "
                        f"{wave.absolute_period:.9f} s, made in {elapsed * 1e3:.1f} ms ({wave.newton_iterations} "
                        f"Newton iterations), truncation estimate {wave.truncation:.1e}")

    # convergence history for the figure: each order against N = 40
    orders = [4, 6, 8, 10, 12, 14, 16, 20, 40]
    waves = [make_wave("stream-function", **TANKER, order=n) for n in orders]
    ref = waves[-1]
    result.data.update(
        orders=orders, default_order=wave.order,
        c_change=[abs(w.intrinsic_celerity / ref.intrinsic_celerity - 1) for w in waves[:-1]],
        eta_change=[float(np.max(np.abs(w.elevation(xs, 0.0) - ref.elevation(xs, 0.0)))) / ref.height
                    for w in waves[:-1]])
    x = np.linspace(0.0, TANKER["length"], 401)
    result.data["x"] = x
    result.data["eta"] = {theory: make_wave(theory, **TANKER).elevation(x, 0.0) for theory in THEORIES}

    # --- a low wave against second-order Stokes and the third-order coefficients (Fenton 1985)
    sf, s2 = make_wave("stream-function", **LOW), make_wave("stokes2", **LOW)
    k = sf.wavenumber
    kd, eps = k * LOW["depth"], k * LOW["height"] / 2
    b31, c2 = _fenton_third_order(kd)
    a_sf, a_s2 = sf.harmonics(2), s2.harmonics(2)
    # the first harmonic differs by Stokes' third-order term B31 eps^2 (relative); 10 % for the next order
    m["low_first_harmonic_rel_diff"] = Metric(abs(a_sf[0] / a_s2[0] - 1), None, 1.1 * abs(b31) * eps ** 2, unit="1",
                                              note="vs stokes2; bound 1.1 |B31| eps^2, Fenton (1985) third order")
    # the second harmonic's first correction is of fourth order: O(eps^2) relative, bound 2 eps^2
    m["low_second_harmonic_rel_diff"] = Metric(abs(a_sf[1] / a_s2[1] - 1), None, 2 * eps ** 2, unit="1",
                                               note="vs stokes2; its next term is O(eps^4): bound 2 eps^2")
    u_sf = sf.velocity(0.0, sf.elevation(0.0, 0.0), 0.0)[0]
    u_s2 = s2.velocity(0.0, s2.elevation(0.0, 0.0), 0.0)[0]
    m["low_crest_velocity_rel_diff"] = Metric(abs(u_sf / u_s2 - 1), None, 2 * eps ** 2, unit="1",
                                              note="u at the crest vs stokes2: third-order terms, bound 2 eps^2")
    # the coefficients recovered from the solution: remainders O(eps^2) relative, ~1e-3 here
    m["low_B31"] = Metric((k * a_sf[0] / eps - 1) / eps ** 2, b31, 0.005, kind="abs", unit="1",
                          note="Fenton (1985) B31 = -3(1+3S+3S^2+2S^3)/(8(1-S)^3), S = sech 2kd")
    m["low_C2"] = Metric((sf.intrinsic_celerity / math.sqrt(GRAVITY / k) - math.sqrt(math.tanh(kd))) / eps ** 2, c2,
                         0.005, kind="abs", unit="1", note="Fenton (1985) C2 = C0 (2 + 7S^2) / (4 (1 - S)^2)")

    # --- steep deep-water waves: phase speed against the fifth-order expansion
    for steepness in DEEP_STEEPNESS:
        lam = 2.0
        w = make_wave("stream-function", steepness * lam, 20 * lam, length=lam)
        e = w.wavenumber * w.height / 2
        stokes5 = 1 + e ** 2 / 2 + e ** 4 / 8
        # Fenton (1985) deep water: c sqrt(k/g) = 1 + eps^2/2 + eps^4/8 + O(eps^6); bound: eps^6 (unit coefficient)
        m[f"deep_{steepness:g}_phase_speed"] = Metric(w.intrinsic_celerity / math.sqrt(GRAVITY / w.wavenumber),
                                                      stokes5, e ** 6, kind="abs", unit="1",
                                                      note="c / sqrt(g/k) vs Fenton (1985) fifth order, "
                                                           "eps = kH/2; tolerance eps^6")
        a1 = w.wavenumber * w.harmonics(1)[0]
        result.notes.append(f"deep H/lambda = {steepness:g}: c/sqrt(g/k) = {m[f'deep_{steepness:g}_phase_speed'].value:.9f}"
                            f" (fifth order {stokes5:.9f}); c^2 k/g - (1 + (ka1)^2 + 5/4 (ka1)^4) = "
                            f"{m[f'deep_{steepness:g}_phase_speed'].value ** 2 - (1 + a1 ** 2 + 1.25 * a1 ** 4):.2e}"
                            f" with k a1 = {a1:.5f}")
    return result
