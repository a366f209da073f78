"""hydroelastic: hydroelasticity under water impact (C-CUP fluid, free-surface particles, SPH solid).

The public Python API (docs/api.md), SI units throughout:

* :func:`load_case` (name or .toml path, ``--set``-style overrides) -> :class:`Case`; :class:`CaseError`;
* :func:`run` (a case, into a directory or a temporary one) -> :class:`RunResult`;
* :func:`open_run` (a run directory, by the CLI or :func:`run`) -> :class:`RunResult`;
* :func:`dump_case`: a case as TOML text.

``run``, ``open_run`` and ``RunResult`` are imported on first use, so that ``import hydroelastic`` stays light.
"""
__version__ = "0.1.0"

from hydroelastic.config.loader import CaseError, dump_case, load_case  # noqa: E402
from hydroelastic.config.schema import Case  # noqa: E402

__all__ = ["__version__", "Case", "CaseError", "load_case", "dump_case", "run", "open_run", "RunResult"]

#: the names imported from hydroelastic.api on first use
_LAZY = ("run", "open_run", "RunResult")


def __getattr__(name: str):
    """``run``, ``open_run`` and ``RunResult`` from :mod:`hydroelastic.api`, imported when first asked for."""
    if name in _LAZY:
        from hydroelastic import api
        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hydroelastic' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
