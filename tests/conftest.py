"""Shared test helpers and the suite-wide Hypothesis profile."""
from __future__ import annotations

import functools

from hypothesis import settings

# Every property-based test draws the same examples on every run of the same commit: derandomize seeds
# Hypothesis from each test function, no example database carries failures from one run into the next,
# and no per-example deadline (a loaded machine must not fail a correct test). Registered and loaded here,
# before the test modules are imported, so the ``@settings(...)`` of a test (which take their unset
# values from the loaded profile when they are created) inherit it too; tests/test_suite.py checks that.
settings.register_profile("hydroelastic", derandomize=True, database=None, deadline=None, print_blob=True)
settings.load_profile("hydroelastic")


@functools.lru_cache(maxsize=None)
def quick_result(name: str):
    """The quick verification result of problem ``name``, run once per test session (treat as read-only)."""
    from hydroelastic.verification import PROBLEMS
    return PROBLEMS[name].run(True)


def assert_metrics_pass(name: str, result, known_failing) -> None:
    """Every metric of a verification result is finite and passes, but those ``known_failing`` lists for ``name``.

    ``known_failing``: {(problem, metric): reason}. A known-failing metric that is no longer measured fails too
    (it was renamed or dropped: take it off the list), so the list cannot hide a failure.
    """
    import math

    assert result.metrics, f"{name} measured nothing"
    for key, metric in result.metrics.items():
        assert math.isfinite(metric.value), f"{name}: {key} is not finite"
    known = {k for n, k in known_failing if n == name}
    missing = known - set(result.metrics)
    assert not missing, f"{name}: known-failing metrics no longer measured: {missing}"
    failed = {k: (m.value, m.tolerance) for k, m in result.metrics.items() if not m.passed and k not in known}
    assert not failed, f"{name}: {failed}"
