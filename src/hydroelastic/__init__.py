"""hydroelastic: hydroelasticity under water impact (C-CUP fluid, free-surface particles, SPH solid)."""
__version__ = "0.1.0"

from hydroelastic.config.loader import CaseError, dump_case, load_case  # noqa: E402
from hydroelastic.config.schema import Case  # noqa: E402

__all__ = ["__version__", "Case", "CaseError", "load_case", "dump_case"]
