"""One place for the compiled-kernel settings (Numba jit flags, float type, threads).

Kernels are written in two levels: a per-cell (or per-particle) function
decorated with :func:`cell_kernel`, and a loop driver decorated with
:func:`loop_driver` that visits the cells with :data:`prange`. Swapping the
loop driver (for a GPU one, say) touches only this module. The per-cell or
per-row functions of the hottest loops (multigrid rows, the CIP sweep point,
the viscous cell) use :func:`plane_kernel` instead, which inlines them into
the driver (2-10x faster loops, measured; see its comment).
"""
from __future__ import annotations

import os

# libgomp (Numba's OpenMP threading layer) spin-waits idle threads by default.  With the many short
# parallel loops of the MGPCG V-cycle that makes 2 threads slower than 1 on a 2-core machine, and
# 20x slower when another process shares a core.  Must be set before the OpenMP runtime starts.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np

#: Floating-point type of every field and particle array.
FLOAT = np.float64

#: Whether loop drivers run their outer loop in parallel threads.
PARALLEL = os.environ.get("HYDROELASTIC_PARALLEL", "1") not in ("0", "false", "no")

#: fastmath changes rounding; off by default so runs are reproducible bit for bit.
FASTMATH = os.environ.get("HYDROELASTIC_FASTMATH", "0") in ("1", "true", "yes")

prange = numba.prange

#: Cast of a prange index passed to a cell kernel. Numba types a parallel loop twice, first with
#: the index an int64 and then, in the threaded body, a uint64: a kernel given the raw index is
#: compiled twice (measured: 18 kernels of the cylinder-entry case). Cast, it is compiled once,
#: for the uint64 index the threads run with; a serial twin of the loop casts its index too.
loop_index = numba.uint64

#: Runs on fewer cells than this use one thread unless ``numerics.threads`` says otherwise. Measured
#: on 2 vCPUs (benchmarks/README.md): a 400 x 300 step takes 0.145 s on one thread and 0.245 s on
#: two (the multigrid launches hundreds of short parallel loops per solve), while 128^3 takes
#: 3.8 s on one and 2.6 s on two.
SERIAL_BELOW_CELLS = 250_000
#: Coupled runs whose bodies hold fewer SPH particles than this in all run the solid's sub-steps on one
#: thread too (unless ``numerics.threads`` says otherwise): each sub-step is five short parallel loops,
#: and waking the second thread for each costs more than it takes over: on 2 vCPUs both cylinder-entry
#: presets' rings (707 and 1,809 particles) ran their solid phase faster on one thread (benchmarks/README.md,
#: "the SPH solid's kernels inlined, small bodies on one thread").
SERIAL_BELOW_PARTICLES = 2_000


def cell_kernel(fn):
    """Compile a per-cell / per-particle function (scalars and arrays in, scalars out)."""
    # no IR-level inline="always": IR inlining of every call site made the multigrid's first compile
    # several times slower. LLVM does not inline them all either: where a body called per cell or per
    # particle is hot, use plane_kernel or particle_kernel
    return numba.njit(cache=True, fastmath=FASTMATH)(fn)


def plane_kernel(fn):
    """Compile a per-row (plane, line) function that is inlined into its loop driver."""
    # Numba IR inlining: called out of line, a row function cannot prove its indices
    # non-negative, so every load keeps Numba's negative-index wrap-around and the row loop
    # does not vectorise (measured: a 96-cell row loop 13x slower than the same loop inlined).
    # Used for the few row functions of the hot loops only, which keeps the first compile short.
    return numba.njit(cache=True, inline="always", fastmath=FASTMATH)(fn)


def particle_kernel(fn):
    """Compile a per-particle (per-cell) body that is inlined into its loop driver."""
    # Numba IR inlining, as plane_kernel: called out of line, the SPH solid's per-particle bodies
    # (15-20 array arguments) ran several times slower than inlined (the stress update of 1,800 particles
    # about six times; benchmarks/README.md)
    return plane_kernel(fn)


def loop_driver(fn):
    """Compile a loop driver that visits cells or particles (parallel when enabled)."""
    return numba.njit(cache=True, parallel=PARALLEL, fastmath=FASTMATH)(fn)


def serial_kernel(fn):
    """Compile a kernel that must run serially (ordered sweeps, reductions with state)."""
    return numba.njit(cache=True, fastmath=FASTMATH)(fn)


def kernels_cached(kernel) -> bool | None:
    """Whether a compiled kernel has a valid entry in Numba's on-disk cache (None: cannot tell)."""
    try:
        # Numba's cache index: empty when missing, written by another Numba version, or stale
        return bool(kernel._cache._cache_file._load_index())
    except Exception:  # a private API of Numba's: unknown rather than wrong
        return None


def set_threads(n: int | None) -> int:
    """Set the number of kernel threads (None: leave Numba's default); return the count in use."""
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    return numba.get_num_threads()
