"""The suite itself: the same commit gives the same result (no randomness that is not seeded)."""
from __future__ import annotations

import importlib
import os

import hypothesis
import pytest

#: every test module with property-based tests
HYPOTHESIS_MODULES = ["test_config", "test_fuzz", "test_model", "test_rigid", "test_solid"]


def test_the_suite_profile_is_loaded():
    assert hypothesis.settings.default.derandomize is True
    assert hypothesis.settings.default.database is None
    assert hypothesis.settings.default.deadline is None


@pytest.mark.parametrize("module", HYPOTHESIS_MODULES)
def test_every_property_test_is_derandomized_without_deadline(module):
    """Each @given test, including those with their own @settings, draws the same examples on every run
    and has no per-example time limit (the settings a test runs with are kept on it by Hypothesis)."""
    if module == "test_fuzz" and int(os.environ.get("HYDROELASTIC_FUZZ_EXAMPLES", "0")):
        pytest.skip("HYDROELASTIC_FUZZ_EXAMPLES asks for long fuzzing with fresh examples (tests/test_fuzz.py)")
    mod = importlib.import_module(module)
    tests = {name: f for name, f in vars(mod).items() if name.startswith("test_") and hypothesis.is_hypothesis_test(f)}
    assert tests, f"{module} has no property-based test"
    for name, f in tests.items():
        used = getattr(f, "_hypothesis_internal_use_settings", hypothesis.settings.default)
        assert used.derandomize, f"{module}.{name} draws new examples each run"
        assert used.deadline is None, f"{module}.{name} has a deadline of {used.deadline}"
        assert used.database is None, f"{module}.{name} replays examples from a database"


def test_no_test_measures_its_own_speed():
    """Timings stay in benchmarks/ (machines are shared and noisy): no test reads a timer to assert on it.
    The monotonic clock is allowed only as a bound on waiting for another process (a hang guard)."""
    here = os.path.dirname(__file__)
    timers = ("perf_counter", "process_time", "time.time(")
    offenders = [f"{name}:{i}" for name in sorted(os.listdir(here)) if name.endswith(".py") and name != "test_suite.py"
                 for i, line in enumerate(open(os.path.join(here, name), encoding="utf-8"), 1)
                 if any(t in line for t in timers)]
    assert not offenders, f"tests that time themselves: {offenders}"
