"""What a pressure solver returns and provides: :class:`SolveInfo` and the :class:`PoissonSolver` protocol."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass
class SolveInfo:
    """Result of a solve: p, iteration count, relative residual, timings (s)."""

    p: np.ndarray
    iterations: int
    residual: float  # ||b - A p||_2 / ||b||_2 (b projected to zero mean if A is singular)
    converged: bool
    setup_seconds: float
    solve_seconds: float


class PoissonSolver(Protocol):
    """What every registered pressure solver provides."""

    def solve(self, beta_x, beta_y, beta_z, b, dx, bc, kappa=None, x0=None,
              rtol=1e-8, maxiter=200) -> SolveInfo:
        """Solve A p = b on the cell grid to relative residual rtol; dx is one spacing (m) or (hx, hy, hz)."""
        ...
