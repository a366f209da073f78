"""Wave theories (waves/theory.py): dispersion, mean level and height, the velocity field, the stream
function's surface conditions and convergence, agreement with Stokes' expansions, the current, bad input.

References for the numbers: Fenton (1985), "A fifth-order Stokes theory for steady waves", J. Waterway Port
Coastal Ocean Eng. 111, 216-234 (coefficients B31, C0, C2 and the deep-water C4 quoted where used); Fenton (1990),
"Nonlinear wave theories", The Sea 9A (the highest-wave fit); Dean & Dalrymple (1991) for Airy and second
order. Every bound says where it comes from.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from hydroelastic.waves.theory import THEORIES, breaking_height, make_wave

G = 9.81
#: the tank's wave (docs/method.md section 8 at Lpp = 2 m): H / lambda = 0.06 in k d = pi
TANKER = dict(height=0.12, depth=1.0, length=2.0)
#: the towing speed of Fr = U / sqrt(g Lpp) = 0.226 at Lpp = 2 m
U_TANKER = 0.226 * math.sqrt(G * 2.0)


def _fenton_b31(kd: float) -> float:
    """Fenton (1985): B31 = -3 (1 + 3S + 3S^2 + 2S^3) / (8 (1 - S)^3), S = sech 2kd (-3/8 deep)."""
    s = 1.0 / math.cosh(2.0 * kd)
    return -3.0 * (1 + 3 * s + 3 * s * s + 2 * s ** 3) / (8.0 * (1 - s) ** 3)


def _fenton_c2(kd: float) -> float:
    """Fenton (1985): C2 = C0 (2 + 7 S^2) / (4 (1 - S)^2), C0 = sqrt(tanh kd) (1/2 deep)."""
    s = 1.0 / math.cosh(2.0 * kd)
    return math.sqrt(math.tanh(kd)) * (2 + 7 * s * s) / (4.0 * (1 - s) ** 2)


def _d4(f, x, h):
    """Fourth-order central first difference of f at x with step h."""
    return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)


# --- dispersion -----------------------------------------------------------------------------------

def test_airy_dispersion_relation_and_its_deep_and_shallow_limits():
    for period, depth in ((1.0, 0.5), (2.0, 3.0), (8.0, 10.0), (1.1, 1.0)):
        w = make_wave("airy", 0.01, depth, period=period)
        k = w.wavenumber
        # Newton on x tanh x = omega^2 d / g to round-off
        assert w.omega ** 2 == pytest.approx(G * k * math.tanh(k * depth), rel=1e-13)
    deep = make_wave("airy", 0.01, 100.0, period=1.0)  # k d = 400: tanh = 1 to all digits
    assert deep.length == pytest.approx(G / (2 * math.pi), rel=1e-13)
    assert deep.intrinsic_celerity == pytest.approx(G / (2 * math.pi), rel=1e-13)
    shallow = make_wave("airy", 0.001, 0.01, period=20.0)
    kd = shallow.wavenumber * 0.01
    assert kd < 0.02
    # c / sqrt(g d) = sqrt(tanh(kd) / kd) = 1 - (kd)^2 / 6 + O((kd)^4)
    assert shallow.intrinsic_celerity / math.sqrt(G * 0.01) == pytest.approx(1 - kd * kd / 6, abs=kd ** 4)


@pytest.mark.parametrize("theory", THEORIES)
@pytest.mark.parametrize("current", [0.0, U_TANKER])
def test_period_and_length_round_trip(theory, current):
    w = make_wave(theory, **TANKER, current=current)
    v = make_wave(theory, 0.12, 1.0, period=w.period, current=current)
    # airy/stokes2: the same closed relation both ways (round-off); stream function: two Newton solutions,
    # each to residuals below 1e-12 in k eta and c sqrt(k/g)
    assert v.length == pytest.approx(2.0, rel=1e-10)
    assert v.period == pytest.approx(w.period, rel=1e-12)
    assert v.celerity == pytest.approx(w.celerity, rel=1e-10)


def test_the_stream_function_wave_is_faster_than_the_linear_one():
    # amplitude dispersion: c = sqrt(g/k) (C0 + C2 eps^2 + ...), C2 > 0; the tanker's wave is ~1.8 % faster
    lin, sf = make_wave("airy", **TANKER), make_wave("stream-function", **TANKER)
    assert sf.period < lin.period
    assert 0.01 < sf.intrinsic_celerity / lin.intrinsic_celerity - 1 < 0.03


# --- mean level and height ------------------------------------------------------------------------

CASES = [
    ("tanker", dict(TANKER), 0.0),
    ("tanker on the current, t = 0.37 s", dict(TANKER, current=U_TANKER), 0.37),
    ("deep, k d = 94", dict(height=0.12, depth=30.0, length=2.0), 0.0),
    ("shallow, H = 0.4 d", dict(height=0.08, depth=0.2, length=2.0), 0.2),
]


# stokes2 is double-crested in the shallow case (refused there: see BAD below)
MEAN_CASES = [pytest.param(theory, case, t, id=f"{theory}, {label}") for label, case, t in CASES for theory in THEORIES
              if not (theory == "stokes2" and label.startswith("shallow"))]


@pytest.mark.parametrize("theory, case, t", MEAN_CASES)
def test_eta_averages_to_zero_and_spans_the_height(theory, case, t):
    w = make_wave(theory, **case)
    m = 4096
    x = w.celerity * t + np.arange(m) * w.length / m  # the crest at the first point
    eta = w.elevation(x, t)
    # the mean over a period of equally spaced samples is exact for cosines of degree < m: round-off only
    assert abs(eta.mean()) < 1e-13 * w.height
    # stream function: k(eta_0 - eta_N) = kH holds to the Newton residual (< 1e-12 / kH relative)
    assert eta.max() - eta.min() == pytest.approx(w.height, rel=1e-10)
    assert np.argmax(eta) == 0 and np.argmin(eta) == m // 2


# --- the velocity field ---------------------------------------------------------------------------

@pytest.mark.parametrize("theory", THEORIES)
def test_velocity_is_divergence_free_irrotational_and_tangent_to_the_bed(theory):
    w = make_wave(theory, **TANKER, current=U_TANKER)
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 2.0, 200)
    t = 0.3
    # half below the trough (-0.057 m), half in the crest region just under the local surface
    z = np.concatenate([rng.uniform(-1.0, -0.06, 100), w.elevation(x[100:], t) - rng.uniform(0.005, 0.03, 100)])
    h = 2e-3  # m: k h = 0.006, the fourth-order difference's error (k h)^4 / 30 ~ 5e-11 of k u
    scale = w.wavenumber * 0.5 * w.height * w.omega  # k |u0| at the surface
    dudx = _d4(lambda s: w.velocity(s, z, t)[0], x, h)
    dwdz = _d4(lambda s: w.velocity(x, s, t)[1], z, h)
    dudz = _d4(lambda s: w.velocity(x, s, t)[0], z, h)
    dwdx = _d4(lambda s: w.velocity(s, z, t)[1], x, h)
    assert np.max(np.abs(dudx + dwdz)) < 1e-8 * scale
    assert np.max(np.abs(dudz - dwdx)) < 1e-8 * scale
    assert np.max(np.abs(w.velocity(x, -1.0, t)[1])) < 1e-15 * w.omega * w.height  # w = 0 on the bed
    # u includes the current: its mean over a phase at the bed is U (all three have zero Eulerian mean)
    phase = np.arange(64) * 2.0 / 64
    assert w.velocity(phase, -1.0, 0.0)[0].mean() == pytest.approx(U_TANKER, rel=1e-12)


def _surface_residuals(w):
    """Largest kinematic and dynamic residuals midway between the 2N collocation points of a wavelength.

    Kinematic: in the frame of the crests the surface is a streamline, (u - c) eta_x - w = 0 on it,
    relative to c k H / 2. Dynamic: Bernoulli's (u - c)^2 / 2 + w^2 / 2 + g eta is constant along it,
    its spread relative to g H. eta_x by a fourth-order difference (h = lambda / 2000: error ~1e-10).
    """
    n = getattr(w, "order", 16)
    x = (np.arange(2 * n) + 0.5) * w.length / (2 * n)
    eta = w.elevation(x, 0.0)
    slope = _d4(lambda s: w.elevation(s, 0.0), x, w.length / 2000)
    u, v = w.velocity(x, eta, 0.0)
    c = w.celerity
    kinematic = ((u - c) * slope - v) / (c * w.wavenumber * w.height / 2)
    bernoulli = 0.5 * ((u - c) ** 2 + v ** 2) + G * eta
    return np.max(np.abs(kinematic)), np.ptp(bernoulli) / (G * w.height)


@pytest.mark.parametrize("case", [dict(TANKER, current=U_TANKER), dict(height=0.12, depth=30.0, length=2.0),
                                  dict(height=0.1, depth=0.2, length=2.0)], ids=["tanker", "deep", "shallow"])
def test_stream_function_satisfies_the_surface_conditions_between_collocation_points(case):
    w = make_wave("stream-function", **case)
    kinematic, dynamic = _surface_residuals(w)
    # the default order is converged to ~1e-7 in eta (its truncation estimate; measured residuals 1e-9 for
    # the tanker, 5e-8 in shallow water): bound 1e-6, the brief's accuracy
    assert w.truncation < 1e-6
    assert kinematic < 1e-6 and dynamic < 1e-6
    # the same test fails a truncated series: with 6 modes the residuals are ~5e-5 (tanker) to 4e-2
    coarse = make_wave("stream-function", **case, order=6)
    assert max(_surface_residuals(coarse)) > 1e-5
    # and a linear wave is no steady solution at this steepness (residuals ~0.2)
    assert max(_surface_residuals(make_wave("airy", **case))) > 1e-3


# --- small steepness: Stokes' expansions ----------------------------------------------------------

@pytest.mark.parametrize("depth", [0.5, 6.0], ids=["d = lambda / 4", "deep"])
def test_a_low_stream_function_wave_is_the_stokes_wave(depth):
    lam, steep = 2.0, 0.005
    height = steep * lam
    sf = make_wave("stream-function", height, depth, length=lam)
    s2 = make_wave("stokes2", height, depth, length=lam)
    k = 2 * math.pi / lam
    kd, eps = k * depth, k * height / 2
    b31 = _fenton_b31(kd)
    # the difference is Stokes' third order at fixed H: k eta_3 = B31 eps^3 (cos theta - cos 3 theta)
    # (Fenton 1985), at most 2 |B31| eps^2 of H/2; 10 % for the fifth-order remainder (eps^2 = 2.5e-4)
    x = np.linspace(0.0, lam, 801)
    diff = np.max(np.abs(sf.elevation(x, 0.0) - s2.elevation(x, 0.0)))
    assert diff <= 1.1 * 2 * abs(b31) * eps ** 2 * height / 2
    assert diff > 0.5 * abs(b31) * eps ** 2 * height / 2  # ... and it is that term, not zero
    # u at the crest: the third-order velocity terms, O(eps^2) relative (measured 1.0 and 0.49 eps^2)
    u_sf = sf.velocity(0.0, sf.elevation(0.0, 0.0), 0.0)[0]
    u_s2 = s2.velocity(0.0, s2.elevation(0.0, 0.0), 0.0)[0]
    assert abs(u_sf / u_s2 - 1) < 2 * eps ** 2
    # the third-order coefficients themselves: first harmonic (H/2)(1 + B31 eps^2) and phase speed
    # sqrt(g/k)(C0 + C2 eps^2), each with an O(eps^2) relative remainder (measured < 1e-3 here)
    a1 = sf.harmonics(1)[0]
    assert (k * a1 / eps - 1) / eps ** 2 == pytest.approx(b31, abs=0.005)
    c0 = math.sqrt(math.tanh(kd))
    assert (sf.intrinsic_celerity / math.sqrt(G / k) - c0) / eps ** 2 == pytest.approx(_fenton_c2(kd), abs=0.005)
    # the second harmonics agree to O(eps^2) relative (their next term is of fourth order; measured
    # 0.27 eps^2 at d = lambda / 4 and 0.66 eps^2 deep)
    assert sf.harmonics(2)[1] == pytest.approx(s2.harmonics(2)[1], rel=2 * eps ** 2)


@pytest.mark.parametrize("steepness", [0.02, 0.06, 0.1])
def test_deep_water_phase_speed_is_stokes_fifth_order(steepness):
    # Fenton (1985), deep water (S = 0): c sqrt(k/g) = 1 + eps^2 / 2 + eps^4 / 8 + O(eps^6), eps = k H / 2;
    # equivalently c^2 k / g = 1 + (k a1)^2 + (5/4)(k a1)^4 with a1 the first harmonic. Bound: the first
    # neglected term with a unit coefficient (measured 0.06 eps^6 to -0.01 eps^6); at 0.06 the eps^4 term
    # (1.6e-4) is 4 times the bound, so the test sees it.
    lam = 2.0
    w = make_wave("stream-function", steepness * lam, 20 * lam, length=lam)
    k = w.wavenumber
    eps = k * w.height / 2
    c = w.intrinsic_celerity / math.sqrt(G / k)
    assert abs(c - (1 + eps ** 2 / 2 + eps ** 4 / 8)) < eps ** 6


def test_stream_function_converges_with_order():
    orders = (4, 6, 8, 10, 12, 14)
    waves = [make_wave("stream-function", **TANKER, order=n) for n in orders]
    x = np.arange(512) * 2.0 / 512
    eta = np.array([w.elevation(x, 0.0) for w in waves])
    c = np.array([w.celerity for w in waves])
    d_eta = np.max(np.abs(np.diff(eta, axis=0)), axis=1) / TANKER["height"]
    d_crest = np.abs(np.diff(eta[:, 0])) / TANKER["height"]
    d_c = np.abs(np.diff(c)) / c[-1]
    # geometric convergence: two more modes cut the change of eta by ~17 (measured 16-22; bound 5); the
    # crest (a collocation point) and c converge faster still, c to round-off by N = 8
    assert np.all(d_eta[1:] < d_eta[:-1] / 5), d_eta
    assert np.all(d_crest[1:4] < d_crest[:3] / 5), d_crest
    assert d_c[1] < d_c[0] / 100 and np.all(d_c[2:] < 1e-13), d_c
    default = make_wave("stream-function", **TANKER)
    fine = make_wave("stream-function", **TANKER, order=2 * default.order)
    assert abs(default.celerity / fine.celerity - 1) < 1e-12  # measured < 1e-15
    # eta: the brief's ~1e-6 (measured 2.7e-10 at the default N = 14)
    assert np.max(np.abs(default.elevation(x, 0.0) - fine.elevation(x, 0.0))) < 1e-7 * TANKER["height"]


def test_a_steep_wave_near_breaking_still_solves():
    # 90 % of the highest deep-water wave: the conditioning bound on N (e^{N k H} < 1e12) leaves ~1e-6
    h = 0.9 * breaking_height(4.0, 2.0)
    w = make_wave("stream-function", h, 4.0, length=2.0)
    assert w.truncation < 1e-5
    x = np.arange(512) * 2.0 / 512
    eta = w.elevation(x, 0.0)
    assert eta.max() - eta.min() == pytest.approx(h, rel=1e-10)
    assert max(_surface_residuals(w)) < 1e-5


# --- harmonics ------------------------------------------------------------------------------------

@pytest.mark.parametrize("theory", THEORIES)
def test_harmonics_are_the_cosine_series_of_eta(theory):
    w = make_wave(theory, **TANKER)
    m = 256
    x = np.arange(m) * w.length / m
    spectrum = 2.0 * np.fft.rfft(w.elevation(x, 0.0)).real / m
    a = w.harmonics(20)
    np.testing.assert_allclose(a, spectrum[1:21], atol=1e-14)
    assert a[0] == pytest.approx(w.height / 2, rel=0.05)
    if theory == "airy":
        assert np.all(a[1:] == 0.0)
    if theory == "stokes2":
        kd = w.wavenumber * w.depth
        f = math.cosh(kd) * (2 + math.cosh(2 * kd)) / math.sinh(kd) ** 3
        assert a[1] == pytest.approx(w.wavenumber * w.height ** 2 / 16 * f, rel=1e-13)
        assert np.all(a[2:] == 0.0)
    assert len(w.harmonics(3)) == 3 and len(w.harmonics(200)) == 200


# --- deep water without overflow ------------------------------------------------------------------

@pytest.mark.parametrize("theory", THEORIES)
def test_deep_water_without_overflow(theory):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow or invalid-value warning fails the test
        waves = [make_wave(theory, 0.12, d, length=2.0, current=0.3) for d in (30 / math.pi, 100.0, 1e4)]
        x = np.linspace(0.0, 2.0, 41)
        for w in waves:
            for z in (-w.depth, -5.0, -0.5, 0.0, 0.3, 10.0):  # 10 m: far above the crest (continuation)
                u, v = w.velocity(x, z, 0.1)
                assert np.all(np.isfinite(u)) and np.all(np.isfinite(v))
        # k d = 30 is deep already: the fields agree with k d = 3e4 to round-off
        ref = waves[-1]
        for w in waves[:-1]:
            np.testing.assert_allclose(w.elevation(x, 0.1), ref.elevation(x, 0.1), atol=1e-12)
            np.testing.assert_allclose(np.array(w.velocity(x, -0.5, 0.1)), np.array(ref.velocity(x, -0.5, 0.1)),
                                       atol=1e-12)
    if theory == "airy":
        # deep-water Airy: u = U + (H/2) omega e^{kz} cos theta
        w = waves[-1]
        u, _ = w.velocity(x, -0.5, 0.1)
        expected = 0.3 + 0.06 * w.omega * math.exp(-0.5 * w.wavenumber) * np.cos(w.phase(x, 0.1))
        np.testing.assert_allclose(u, expected, rtol=1e-13)


# --- the current ----------------------------------------------------------------------------------

@pytest.mark.parametrize("theory", THEORIES)
@pytest.mark.parametrize("current", [U_TANKER, -0.5])
def test_the_current_is_a_galilean_transformation(theory, current):
    still = make_wave(theory, **TANKER)
    w = make_wave(theory, **TANKER, current=current)
    assert w.current == current
    assert w.length == still.length and w.period == still.period  # the intrinsic wave is unchanged
    assert w.celerity == pytest.approx(still.celerity + current, rel=1e-14)
    assert w.absolute_period == pytest.approx(w.length / w.celerity, rel=1e-14)
    assert (w.absolute_period < w.period) == (current > 0)  # a following current shortens it
    rng = np.random.default_rng(1)
    x, t, z = rng.uniform(-3, 5, 50), rng.uniform(0, 4, 50), rng.uniform(-1, -0.06, 50)
    np.testing.assert_allclose(w.elevation(x, t), still.elevation(x - current * t, t), atol=1e-13)
    u, v = w.velocity(x, z, t)
    u0, v0 = still.velocity(x - current * t, z, t)
    np.testing.assert_allclose(u, current + u0, atol=1e-13)
    np.testing.assert_allclose(v, v0, atol=1e-13)
    # the crest passes x = 0 at t = 0, and x = c T_abs one absolute period later
    assert w.elevation(0.0, 0.0) == pytest.approx(w.elevation(w.celerity * 1.7, 1.7), abs=1e-13)
    assert w.elevation(0.0, w.absolute_period) == pytest.approx(w.elevation(0.0, 0.0), abs=1e-13)


def test_a_current_that_blocks_the_wave_is_refused():
    with pytest.raises(ValueError, match="current"):
        make_wave("airy", **TANKER, current=-2.0)  # intrinsic phase speed 1.76 m/s


# --- bad input ------------------------------------------------------------------------------------

BAD = [
    (dict(theory="cnoidal"), "theory"),
    (dict(height=0.0), "height"),
    (dict(height=-0.1), "height"),
    (dict(height=float("nan")), "height"),
    (dict(depth=0.0), "depth"),
    (dict(depth=float("inf")), "depth"),
    (dict(period=1.0), "period"),                  # both given
    (dict(length=None), "period"),                 # neither given
    (dict(length=-2.0), "length"),
    (dict(length=None, period=0.0), "period"),
    (dict(gravity=0.0), "gravity"),
    (dict(current=float("nan")), "current"),
    (dict(height=0.29), "breaking"),               # H_max = 0.2815 m at lambda = 2 m, d = 1 m
    # T = 1.1 s: H = 0.30 m solves (lambda = 2.23 m, 96 % of its H_max), 0.36 m has no steady solution
    (dict(theory="stream-function", height=0.36, length=None, period=1.1), "breaking"),
    (dict(theory="stream-function", order=1), "order"),
    (dict(theory="stream-function", order=2.5), "order"),
    (dict(theory="stokes2", height=0.1, depth=0.2), "stokes2"),  # Ursell number 25: double crest
]


@pytest.mark.parametrize("change, word", BAD, ids=[f"{w}: {c}" for c, w in BAD])
def test_bad_input_is_a_one_line_value_error_naming_it(change, word):
    kwargs = dict(theory="airy", height=0.12, depth=1.0, length=2.0)
    kwargs.update(change)
    theory = kwargs.pop("theory")
    with pytest.raises(ValueError) as info:
        make_wave(theory, **kwargs)
    message = str(info.value)
    assert word in message and "\n" not in message


def test_breaking_height_tends_to_the_deep_and_shallow_limits():
    # Fenton (1990): deep water H/lambda -> 0.141063 (Williams 1981); long waves H/d -> 0.833
    assert breaking_height(1000.0, 2.0) / 2.0 == pytest.approx(0.141063, rel=1e-3)
    assert breaking_height(1.0, 1e4) == pytest.approx(0.0077829 / 0.0093407, rel=1e-3)
    assert 0.78 < breaking_height(1.0, 50.0) < 0.84
    lengths = np.geomspace(0.1, 100.0, 30)
    h = np.array([breaking_height(1.0, lam) for lam in lengths])
    assert np.all(np.diff(h) > 0)  # longer waves can be higher in the same depth
    with pytest.raises(ValueError, match="depth"):
        breaking_height(0.0, 2.0)


def test_the_tanker_wave_solves_at_a_moderate_order():
    w = make_wave("stream-function", **TANKER, current=U_TANKER)
    assert 10 <= w.order <= 32
