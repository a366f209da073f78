"""The full-resolution verification problems as tests, marked ``slow``: excluded from the default run,
all of them run by ``python -m pytest -m slow`` (about 75 minutes on 2 cores; cylinder-slamming alone
takes about 40). Same rules as the quick run (tests/test_verification.py): every metric passes except
those listed below, each expected to fail strictly and by its assertion only.
"""
from __future__ import annotations

import functools

import pytest
from conftest import assert_metrics_pass
from test_verification import EXPECTED

from hydroelastic.verification import PROBLEMS

pytestmark = pytest.mark.slow

#: (problem, metric) of the full runs that do not meet their target yet (docs/verification.md, run of
#: 2026-12-20), with the issue or section that tracks them
KNOWN_FAILING = {
    **{("cylinder-slamming", m): "issue 5: binned C_s beyond 25 % of Campbell & Weynberg at s/R 0.2-0.4"
       for m in ("R20_compressible_max_deviation", "R20_incompressible_max_deviation",
                 "R40_compressible_max_deviation", "R40_incompressible_max_deviation")},
    **{("cylinder-slamming", m): "issue 5: beyond 25 % of the modified Logvinovich model at R/dx = 40"
       for m in ("R40_compressible_mlm_max_deviation", "R40_incompressible_mlm_max_deviation")},
    **{("ring-in-air", m): "the ring's ringing in air keeps 67-80 % of its amplitude (target 90 %)"
       for m in ("air_8_footprint_incompressible_amplitude_kept", "air_8_amplitude_kept", "air_32_amplitude_kept",
                 "air-incompressible_8_amplitude_kept")},
    **{("dam-break", m): "the front with particles at T = 1.5 is +15.1 % ahead of Martin & Moyce (band +15 %)"
       for m in ("40_per_a_particles_cip_front_T1.5", "40_per_a_particles_thinc_front_T1.5")},
    **{("zalesak", m): "issue 3: CIP shape error with particles only 1.3-1.5x smaller (target 2x)"
       for m in ("100_shape_error_ratio", "200_shape_error_ratio")},
    # issue 24, runs of 2026-12-22 on 5:1 cells (docs/notes/wave-tank.md): the wave loses height at first
    # order in the vertical cell size to the interface's momentum transport
    ("wave-propagation", "40_per_wavelength_height_error_max"):
        "issue 24: 17 % low at 4 wavelengths past the zone (target 3 %); 3.2 % per wavelength, 6.9 % at 20",
    ("wave-propagation", "40_per_wavelength_second_harmonic_error"):
        "issue 24: the damped wave's second harmonic 15.7 % off the theory's (target 15 %)",
    ("wave-current", "40_per_wavelength_height_error_max"):
        "issue 24: 9.1 % low on the towing current (target 5 %), the same loss of height",
    ("wave-current", "40_per_wavelength_volume_balance"):
        "issue 24: 0.60 % of the liquid over 20 periods on the current (target 0.5 %)",
}


@functools.lru_cache(maxsize=None)
def full_result(name: str):
    """The full verification result of problem ``name``, run once per session (treat as read-only)."""
    return PROBLEMS[name].run(False)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_full_verification_passes(name):
    result = full_result(name)
    assert_metrics_pass(name, result, KNOWN_FAILING)


@pytest.mark.parametrize("name, key", [pytest.param(n, k, marks=pytest.mark.xfail(strict=True, raises=AssertionError,
                                                                                  reason=why))
                                       for (n, k), why in sorted(KNOWN_FAILING.items())])
def test_known_failing_full_metric(name, key):
    metric = full_result(name).metrics[key]
    assert metric.passed, f"{name}: {key} = {metric.value:.4g} (tolerance {metric.tolerance})"
