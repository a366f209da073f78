"""Shared test helpers."""
from __future__ import annotations

import functools


@functools.lru_cache(maxsize=None)
def quick_result(name: str):
    """The quick verification result of problem ``name``, run once per test session (treat as read-only)."""
    from hydroelastic.verification import PROBLEMS
    return PROBLEMS[name].run(True)
