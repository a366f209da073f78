"""Algebraic multigrid (pyamg Ruge-Stuben) as CG preconditioner for docs/method.md M5.

The reference solver: it assembles the same matrix as :mod:`.operator`
(``assemble_matrix``) and builds a classical Ruge-Stuben hierarchy on every
call (the matrix changes every time step), then runs pyamg's CG-accelerated
V-cycles.  Singular problems are handled as in :mod:`.multigrid`: b is
projected onto zero mean and the zero-mean solution is returned.
"""
from __future__ import annotations

import time

import numpy as np

from .operator import assemble_matrix, check_shapes, is_singular, parse_bc
from .solver import SolveInfo


class PyAMGSolver:
    """pyamg ruge_stuben_solver(...).solve(..., accel='cg'), rebuilt on every call."""

    name = "pyamg"

    def __init__(self, **rs_options):
        """rs_options are passed to pyamg.ruge_stuben_solver (strength, max_coarse, ...)."""
        self.rs_options = rs_options

    def solve(self, beta_x, beta_y, beta_z, b, dx, bc, kappa=None, x0=None, rtol=1e-8, maxiter=200):
        """Solve A p = b to relative residual rtol (p in the units of b*dx^2/beta, Pa for M5).

        ``dx``: one spacing (m, cubic cells) or the cells' (hx, hy, hz).
        """
        import pyamg


        t0 = time.perf_counter()
        nx, ny, nz, threed = check_shapes(beta_x, beta_y, beta_z, b.shape)
        _, dirichlet = parse_bc(bc, threed)
        singular = is_singular(dirichlet, kappa)
        A = assemble_matrix(beta_x, beta_y, beta_z, dx, bc, kappa)
        ml = pyamg.ruge_stuben_solver(A, **self.rs_options)
        t1 = time.perf_counter()
        rhs = np.asarray(b, dtype=float).ravel().copy()
        if singular:
            rhs -= rhs.mean()
        bnorm = float(np.linalg.norm(rhs))
        if bnorm == 0.0:
            return SolveInfo(np.zeros((nx, ny, nz)), 0, 0.0, True, t1 - t0, time.perf_counter() - t1)
        start = np.zeros_like(rhs) if x0 is None else np.asarray(x0, dtype=float).ravel().copy()
        residuals: list[float] = []
        M = ml.aspreconditioner(cycle="V")
        if singular:
            # The V-cycle does not see the null space (the constants): its output can carry a
            # constant part that grows in the CG direction until p.Ap rounds to < 0 and pyamg's
            # CG aborts ("Indefinite matrix detected").  Remove the mean of z = M r, as MGPCG does.
            from scipy.sparse.linalg import LinearOperator
            V = M

            def zero_mean(r):
                z = V @ r
                return z - z.mean()
            M = LinearOperator(A.shape, matvec=zero_mean, dtype=float)
        x, _ = pyamg.krylov.cg(A, rhs, x0=start, tol=rtol, maxiter=maxiter, M=M, residuals=residuals)
        if singular:
            x = x - x.mean()
        res = float(np.linalg.norm(rhs - A @ x)) / bnorm
        t2 = time.perf_counter()
        return SolveInfo(x.reshape(nx, ny, nz), max(len(residuals) - 1, 0), res,
                         bool(res <= rtol * (1.0 + 1e-6)), t1 - t0, t2 - t1)
