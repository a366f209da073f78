"""The quick versions of every registered verification problem pass (the suite's coarse validation).

Parametrised over the expected problem names (EXPECTED, checked against the registry), so a problem
that fails to import or is dropped fails here, and one that is added must be listed.
Each metric carries its own reference and tolerance, stated where the problem is defined
(``src/hydroelastic/verification/``) with its source: Ghia et al. (1982) for the cavity,
the exact Taylor-Green decay, rho g h for the hydrostatic tank, exact translation for CIP.
"""
from __future__ import annotations

import pytest
from conftest import assert_metrics_pass, quick_result

from hydroelastic.verification import IMPORT_ERRORS, PROBLEMS

#: every problem the package must register, listed here by hand: a problem module that fails to import
#: (recorded in IMPORT_ERRORS, left out of PROBLEMS) or a problem that is dropped fails the registry test,
#: and its quick run below fails with a KeyError instead of silently leaving the parametrisation
EXPECTED = {
    "buoyancy", "channel-flow", "cip-advection", "colliding-rings", "cylinder-slamming", "dam-break",
    "dam-break-3d", "deformation-3d", "elastic-ring-wet", "floating-box", "hydrostatic", "lid-driven-cavity",
    "oscillating-plate", "plastic-bar", "rigid-body", "rigid-frame", "ring-in-air", "ring-vibration",
    "single-vortex", "sliding-block", "taylor-green", "two-bodies", "wall-bounce", "wave-current", "wave-propagation",
    "wave-reflection", "wave-theory", "wedge-slamming", "zalesak",
}

# cip-advection is run (and its numbers asserted one by one) in tests/test_cip.py
NAMES = sorted(EXPECTED - {"cip-advection"})

#: (problem, metric) of the quick runs that do not meet their target yet, with the issue that tracks them.
#: Only these are expected to fail, each strictly (it fails the suite once it passes, to be taken off
#: this list); every other metric of the same problem must pass, and a crash fails the problem's test.
KNOWN_FAILING = {
    ("zalesak", "100_shape_error_ratio"):
        "issue 3: CIP shape error with particles only 1.5x smaller (target 2x): the slot's inner corners",
    ("cylinder-slamming", "R20_compressible_max_deviation"):
        "issue 5: with the gas compressible C_s carries the slow oscillation of the gas film between the "
        "body and the water (+-0.5): 28 % from Campbell & Weynberg at s/R = 0.13-0.18 (target 25 %); the "
        "incompressible gas is within 13 % at R/dx = 20 and 18 % at 40 (docs/notes/momentum-transport.md)",
    ("cylinder-slamming", "R20_compressible_mlm_max_deviation"):
        "issue 5: the same oscillation, -29 % from the modified Logvinovich model at s/R = 0.13 (25 %); "
        "the incompressible gas is within 19 % at R/dx = 20",
    # issue 24: the quick tank has 20 cells per wavelength and 6 per wave height (cells 5:1); the wave loses
    # height at first order in the vertical cell size to the interface's momentum transport
    # (docs/notes/wave-tank.md); the targets are set at 40 cells per wavelength and 12 per height
    ("wave-propagation", "20_per_wavelength_height_error_max"):
        "issue 24: 32 % low at 4 wavelengths past the generation zone (target 3 %)",
    ("wave-propagation", "20_per_wavelength_period_error_max"):
        "issue 24: 1.08 % at the farthest gauge (target 1 %), within 0.1 % at the others",
    ("wave-propagation", "20_per_wavelength_second_harmonic_error"):
        "issue 24: the damped wave's second harmonic is 32 % off the theory's (target 15 %)",
    ("wave-current", "20_per_wavelength_height_error_max"):
        "issue 24: the same loss of height on the current: 31 % (target 5 %)",
}


def test_every_problem_module_imports_and_every_problem_is_registered():
    assert IMPORT_ERRORS == {}, f"verification modules that fail to import: {IMPORT_ERRORS}"
    assert set(PROBLEMS) - EXPECTED == set(), "registered but not in EXPECTED: add them here"
    assert EXPECTED - set(PROBLEMS) == set(), "expected but not registered"


@pytest.mark.parametrize("name", NAMES)
def test_quick_verification_passes(name, tmp_path):
    problem = PROBLEMS[name]
    result = quick_result(name)
    assert_metrics_pass(name, result, KNOWN_FAILING)
    if problem.plot is not None:
        png = tmp_path / f"{name}.png"
        problem.plot(result, str(png))
        assert png.stat().st_size > 10_000  # a real figure, not an empty canvas


@pytest.mark.parametrize("name, key", [pytest.param(n, k, marks=pytest.mark.xfail(strict=True, raises=AssertionError,
                                                                                  reason=why))
                                       for (n, k), why in sorted(KNOWN_FAILING.items())])
def test_known_failing_metric(name, key):
    """Expected to fail by its assertion only (an exception from the run is a failure), strictly."""
    metric = quick_result(name).metrics[key]
    assert metric.passed, f"{name}: {key} = {metric.value:.4g} (tolerance {metric.tolerance})"


def test_slamming_cylinder_gives_the_water_the_added_mass_of_2d_theory():
    # the part of cylinder-slamming that holds while its Campbell & Weynberg band does not (issue 5):
    # the integral of C_s up to s/R = 0.3 is the added mass (F = V^2 dm_a/ds at constant V), within
    # 10 % of the modified Logvinovich model's 0.928 (regression bound of verification/cylinder_slamming.py)
    metric = quick_result("cylinder-slamming").metrics["R20_compressible_added_mass_mlm_deviation"]
    assert metric.tolerance == 0.10
    assert metric.value <= metric.tolerance
