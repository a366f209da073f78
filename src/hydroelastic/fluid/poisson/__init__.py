"""Variable-density pressure Poisson solvers (docs/method.md equation M5).

M5:  div(grad p / rho) = div u*/dt [+ (p - p^n)/(rho c^2 dt^2)],
discretised (see :mod:`.operator`) as the symmetric positive (semi-)definite
system A p = b with

    (A p)_c = (1/dx^2) sum_f beta_f (p_c - p_nb(f)) + kappa_c p_c,
    beta = 1/rho on faces, kappa = 1/(rho c^2 dt^2) >= 0.

Solvers register by name in :data:`SOLVERS` (tests are parametrised over it):
``"mgpcg"`` (geometric multigrid-preconditioned CG, the default) and
``"pyamg"`` (Ruge-Stuben AMG + CG, the reference).  When A is singular
(no dirichlet face and kappa == 0 everywhere) every solver projects the mean
out of b and returns the zero-mean solution.
"""
from __future__ import annotations

from ...backend import kernels_cached
from .multigrid import MGPCGSolver
from .multigrid_levels import colour_pass
from .operator import apply_operator, assemble_matrix
from .pyamg_solver import PyAMGSolver
from .solver import PoissonSolver, SolveInfo


#: Registered solvers by name; the first is the default.
SOLVERS: dict[str, type] = {"mgpcg": MGPCGSolver, "pyamg": PyAMGSolver}

DEFAULT_SOLVER = "mgpcg"


def register_solver(name: str):
    """Class decorator adding a solver to :data:`SOLVERS` under ``name``."""
    def wrap(cls):
        SOLVERS[name] = cls
        return cls
    return wrap


def make_solver(name: str = DEFAULT_SOLVER, **options) -> PoissonSolver:
    """Instantiate the registered solver ``name`` with its options."""
    try:
        cls = SOLVERS[name]
    except KeyError:
        raise ValueError(f"unknown Poisson solver {name!r}; known: {sorted(SOLVERS)}") from None
    return cls(**options)


__all__ = ["SOLVERS", "DEFAULT_SOLVER", "PoissonSolver", "SolveInfo", "apply_operator",
           "assemble_matrix", "make_solver", "register_solver"]


def solver_kernels_cached() -> bool | None:
    """Whether the multigrid smoother is in Numba's on-disk cache (None: cannot tell).

    Every fluid run compiles it, so False means the first run of this version of the code on this
    machine (or after an edit of that module).
    """
    return kernels_cached(colour_pass)
