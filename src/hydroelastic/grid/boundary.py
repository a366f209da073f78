"""Boundary conditions as data, and the one function that fills halos from them.

Stencils never look at boundary conditions (DESIGN.md principle 3): before a
kernel runs, :func:`fill_halos` writes every halo value — and the normal
velocity on boundary faces — from the condition on each of the six faces.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..backend import serial_kernel
from .staggered import CENTRE, FACES, StaggeredGrid

SIDES = ("low", "high")
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Wall:
    """A solid wall: no-slip (tangential velocity = ``velocity``, m/s) or free-slip; no flow through it."""

    slip: bool = False
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Inflow:
    """A face where fluid enters with a prescribed velocity ``velocity(t)`` (m/s, 3 components)."""

    velocity: Callable[[float], Sequence[float]] = field(default=lambda t: (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Outflow:
    """An open face: zero normal gradient of velocity and a fixed pressure ``pressure`` (Pa).

    ``absorb_liquid``: liquid that reaches the face leaves the domain: the liquid fraction is
    set to 0 in the ``ABSORB_CELLS`` cells next to it (:func:`absorb_liquid`). For an open lid
    over a splash; not for a face the liquid is meant to flow out through.
    """

    pressure: float = 0.0
    absorb_liquid: bool = False


@dataclass(frozen=True)
class Periodic:
    """The face wraps onto the opposite face (set on both sides of the axis)."""


@dataclass(frozen=True)
class BoundaryConditions:
    """The conditions on the six faces, ``faces[axis][side]`` with side 0 = low, 1 = high."""

    faces: tuple[tuple[object, object], ...]

    @classmethod
    def closed(cls, slip: bool = True) -> "BoundaryConditions":
        """All six faces walls (free-slip by default)."""
        w = Wall(slip=slip)
        return cls(((w, w), (w, w), (w, w)))

    def periodic(self, axis: int) -> bool:
        """Whether ``axis`` is periodic."""
        return isinstance(self.faces[axis][0], Periodic)

    def pressure_bc(self, dimension: int) -> tuple[tuple[str, str], ...]:
        """Boundary kinds for the pressure equation per axis: neumann, dirichlet or periodic."""
        out = []
        for a in range(3):
            if a >= dimension:
                out.append(("neumann", "neumann"))
                continue
            row = []
            for s in range(2):
                bc = self.faces[a][s]
                row.append("periodic" if isinstance(bc, Periodic) else
                           "dirichlet" if isinstance(bc, Outflow) else "neumann")
            out.append(tuple(row))
        return tuple(out)

    def normal_face_range(self, grid: StaggeredGrid, axis: int) -> tuple[int, int]:
        """Storage range [lo, hi) of the faces normal to ``axis`` that the momentum equation updates.

        Wall and inflow faces carry a prescribed normal velocity and are skipped;
        an outflow face is an unknown; a periodic axis updates face ``lo`` and copies it to the far side.
        """
        g = grid.halo[axis]
        n = grid.cells[axis]
        lo_bc, hi_bc = self.faces[axis]
        if isinstance(lo_bc, Periodic):
            return g, g + n
        lo = g if isinstance(lo_bc, Outflow) else g + 1
        hi = g + n + 1 if isinstance(hi_bc, Outflow) else g + n
        return lo, hi

    def validate(self, dimension: int) -> None:
        """Raise ValueError when a periodic face has no periodic partner."""
        for a in range(dimension):
            p0, p1 = (isinstance(b, Periodic) for b in self.faces[a])
            if p0 != p1:
                raise ValueError(f"periodic boundary on one side of {AXES[a]} only")


def _ax(arr_ndim: int, axis: int, index) -> tuple:
    sl = [slice(None)] * arr_ndim
    sl[axis] = index
    return tuple(sl)


_MODE = {"even": 0, "odd": 1, "copy": 2, "periodic": 3}


@serial_kernel
def _set_plane(a, axis, dst, src, odd, val):
    """a[dst] = a[src] on the planes normal to axis (3D array); odd: a[dst] = 2 val - a[src]."""
    n0, n1, n2 = a.shape
    for i in range(n0 if axis != 0 else 1):
        for j in range(n1 if axis != 1 else 1):
            for k in range(n2 if axis != 2 else 1):
                di, dj, dk = (dst if axis == 0 else i), (dst if axis == 1 else j), (dst if axis == 2 else k)
                si, sj, sk = (src if axis == 0 else i), (src if axis == 1 else j), (src if axis == 2 else k)
                a[di, dj, dk] = 2.0 * val - a[si, sj, sk] if odd else a[si, sj, sk]


@serial_kernel
def _fill_axis_3d(a, axis, g, n, on_axis, mode0, mode1, val0, val1):
    """Compiled _fill_axis for a 3D array (modes as _MODE numbers), the same values bit for bit."""
    if on_axis:
        first, last = g, g + n
        if mode1 == 3:
            _set_plane(a, axis, last, first, False, 0.0)
        for m in range(1, g + 1):
            for side in range(2):
                mode, val = (mode0, val0) if side == 0 else (mode1, val1)
                if side == 0:
                    dst, src, wrap, b = first - m, first + m, last - m, first
                else:
                    dst, src, wrap, b = last + m, last - m, first + m, last
                _halo_value(a, axis, mode, val, dst, src, wrap, b)
    else:
        first, last = g, g + n - 1
        for m in range(g):
            for side in range(2):
                mode, val = (mode0, val0) if side == 0 else (mode1, val1)
                if side == 0:
                    dst, src, wrap, b = first - 1 - m, first + m, last - m, first
                else:
                    dst, src, wrap, b = last + 1 + m, last - m, first + m, last
                _halo_value(a, axis, mode, val, dst, src, wrap, b)


@serial_kernel
def _halo_value(a, axis, mode, val, dst, src, wrap, b):
    """One halo plane dst from its mode: periodic wrap, odd 2 val - a[src], even a[src], copy a[b]."""
    if mode == 3:
        _set_plane(a, axis, dst, wrap, False, 0.0)
    elif mode == 1:
        _set_plane(a, axis, dst, src, True, val)
    elif mode == 0:
        _set_plane(a, axis, dst, src, False, 0.0)
    else:
        _set_plane(a, axis, dst, b, False, 0.0)


def _fill_axis(a: np.ndarray, axis: int, g: int, n: int, on_axis: bool, modes, values) -> None:
    """Fill the halo of ``a`` along ``axis``: modes per side are even, odd, copy or periodic.

    ``on_axis``: the array lives on faces normal to ``axis`` (boundary at a point index),
    otherwise at centres along it (boundary half-way between two points).
    For odd mode, ``values[side]`` is the boundary value the reflection is about.
    The layers are filled from the boundary outwards, both sides at each depth: on an axis of fewer
    points than the halo is wide, a layer's mirror or periodic source lies in a halo layer nearer
    the boundary, which is then already filled (with the sides one after the other, the low side
    read the high side's stale values).
    """
    if g == 0:
        return
    nd = a.ndim
    if nd == 3 and a.dtype == np.float64:
        # one compiled call instead of 2 g numpy slice assignments (the halo fill took 9 % of
        # a 96 x 96 dam-break step in Python overhead)
        _fill_axis_3d(a, axis, g, n, on_axis, _MODE[modes[0]], _MODE[modes[1]],
                      float(values[0]), float(values[1]))
    else:
        _fill_axis_numpy(a, axis, g, n, on_axis, modes, values)


def _fill_axis_numpy(a: np.ndarray, axis: int, g: int, n: int, on_axis: bool, modes, values) -> None:
    """_fill_axis with numpy slices, for any dimension and dtype (the reference of the compiled one)."""
    nd = a.ndim
    if on_axis:
        first, last = g, g + n  # boundary face indices
        if modes[1] == "periodic":
            # faces g and g + n are one face: the far copy is a halo value, refreshed with the rest
            a[_ax(nd, axis, last)] = a[_ax(nd, axis, first)]
        for m in range(1, g + 1):
            for side in range(2):
                mode, val = modes[side], values[side]
                if side == 0:
                    dst, src, wrap = first - m, first + m, last - m
                    b = first
                else:
                    dst, src, wrap = last + m, last - m, first + m
                    b = last
                if mode == "periodic":
                    a[_ax(nd, axis, dst)] = a[_ax(nd, axis, wrap)]
                elif mode == "odd":
                    a[_ax(nd, axis, dst)] = 2.0 * val - a[_ax(nd, axis, src)]
                elif mode == "even":
                    a[_ax(nd, axis, dst)] = a[_ax(nd, axis, src)]
                else:  # copy: constant extension of the boundary value
                    a[_ax(nd, axis, dst)] = a[_ax(nd, axis, b)]
    else:
        first, last = g, g + n - 1  # first and last interior points
        for m in range(g):
            for side in range(2):
                mode, val = modes[side], values[side]
                if side == 0:
                    dst, src, wrap, b = first - 1 - m, first + m, last - m, first
                else:
                    dst, src, wrap, b = last + 1 + m, last - m, first + m, last
                if mode == "periodic":
                    a[_ax(nd, axis, dst)] = a[_ax(nd, axis, wrap)]
                elif mode == "odd":
                    a[_ax(nd, axis, dst)] = 2.0 * val - a[_ax(nd, axis, src)]
                elif mode == "even":
                    a[_ax(nd, axis, dst)] = a[_ax(nd, axis, src)]
                else:
                    a[_ax(nd, axis, dst)] = a[_ax(nd, axis, b)]


def _velocity_modes(bcs: BoundaryConditions, comp: int, axis: int, t: float):
    """Halo modes and reflection values of velocity component ``comp`` across the faces of ``axis``."""
    modes, values = [], []
    for side in range(2):
        bc = bcs.faces[axis][side]
        if isinstance(bc, Periodic):
            modes.append("periodic"); values.append(0.0)
        elif isinstance(bc, Wall):
            if comp == axis:
                modes.append("odd"); values.append(0.0)
            elif bc.slip:
                modes.append("even"); values.append(0.0)
            else:
                modes.append("odd"); values.append(float(bc.velocity[comp]))
        elif isinstance(bc, Inflow):
            vel = bc.velocity(t)
            modes.append("copy" if comp == axis else "odd"); values.append(float(vel[comp]))
        else:  # Outflow
            modes.append("copy"); values.append(0.0)
    return modes, values


def set_boundary_normal_velocity(grid: StaggeredGrid, bcs: BoundaryConditions, comp_array: np.ndarray,
                                 axis: int, t: float) -> None:
    """Write the prescribed normal velocity (m/s) on the boundary faces of ``axis`` (walls 0, inflow U(t))."""
    g, n = grid.halo[axis], grid.cells[axis]
    nd = comp_array.ndim
    for side, idx in ((0, g), (1, g + n)):
        bc = bcs.faces[axis][side]
        if isinstance(bc, Wall):
            comp_array[_ax(nd, axis, idx)] = 0.0
        elif isinstance(bc, Inflow):
            comp_array[_ax(nd, axis, idx)] = float(bc.velocity(t)[axis])
        elif isinstance(bc, Outflow):
            # zero normal gradient: the open face takes the value of its inner neighbour
            inner = g + 1 if side == 0 else g + n - 1
            comp_array[_ax(nd, axis, idx)] = comp_array[_ax(nd, axis, inner)]
        elif isinstance(bc, Periodic) and side == 1:
            comp_array[_ax(nd, axis, idx)] = comp_array[_ax(nd, axis, g)]


def fill_velocity_halos(grid: StaggeredGrid, bcs: BoundaryConditions, vel: Sequence[np.ndarray], t: float,
                        grads: Sequence[np.ndarray] | None = None, set_normal: bool = True) -> None:
    """Fill the halos of the face velocities (m/s) — and of their carried CIP gradients — from the BCs.

    ``vel[c]`` lives on faces normal to axis ``c``; ``grads[c]`` has shape (3, *vel[c].shape).
    With ``set_normal`` the prescribed normal velocity on wall and inflow faces is written first.
    """
    for c in range(grid.dimension):
        if set_normal:
            set_boundary_normal_velocity(grid, bcs, vel[c], c, t)
        for axis in range(grid.dimension):
            modes, values = _velocity_modes(bcs, c, axis, t)
            g, n = grid.halo[axis], grid.cells[axis]
            _fill_axis(vel[c], axis, g, n, c == axis, modes, values)
            if grads is not None:
                for d in range(grid.dimension):
                    # a reflection flips the sign of the derivative along the axis for an even
                    # extension and of the others for an odd one; copy keeps them as they are
                    gm = []
                    for m in modes:
                        if m == "even":
                            gm.append("odd" if d == axis else "even")
                        elif m == "odd":
                            gm.append("even" if d == axis else "odd")
                        else:
                            gm.append(m)
                    _fill_axis(grads[c][d], axis, g, n, c == axis, gm, (0.0, 0.0))


def fill_scalar_halos(grid: StaggeredGrid, bcs: BoundaryConditions, a: np.ndarray,
                      grad: np.ndarray | None = None) -> None:
    """Fill the halos of a cell-centred scalar with zero normal gradient (periodic axes wrap)."""
    for axis in range(grid.dimension):
        per = bcs.periodic(axis)
        modes = ("periodic", "periodic") if per else ("even", "even")
        g, n = grid.halo[axis], grid.cells[axis]
        _fill_axis(a, axis, g, n, False, modes, (0.0, 0.0))
        if grad is not None:
            for d in range(grid.dimension):
                gm = modes if per else (("odd", "odd") if d == axis else ("even", "even"))
                _fill_axis(grad[d], axis, g, n, False, gm, (0.0, 0.0))


#: Cells next to an absorbing open face (``Outflow(absorb_liquid=True)``) whose liquid is removed.
ABSORB_CELLS = 2


def absorbs_liquid(bcs: BoundaryConditions) -> bool:
    """Whether any face is an open face that absorbs liquid."""
    return any(isinstance(bc, Outflow) and bc.absorb_liquid for row in bcs.faces for bc in row)


def absorb_liquid(grid: StaggeredGrid, bcs: BoundaryConditions, phi: np.ndarray,
                  grad: np.ndarray | None = None) -> float:
    """Set the liquid fraction to 0 in the ABSORB_CELLS interior cells next to each absorbing open face.

    Returns the liquid volume removed (m^3, per metre of depth in 2D). Why: spray that reached
    the open lid of the cylinder-entry tank could not leave through the zero-gradient face; the
    light, smeared mixture next to the fixed-pressure face then took a pressure of -17 kPa
    beside the lid's 0, the air next to it ran up to 600 m/s and the step fell to 4e-6 s (paper
    preset with the footprint's gas incompressible, t = 0.085-0.1 s). Removing it there kept
    the run at its 5e-5 s step to the end. Call before filling the halos; CIP's gradient is
    cleared with the value.
    """
    removed = 0.0
    for axis in range(grid.dimension):
        g, n = grid.halo[axis], grid.cells[axis]
        for side, bc in enumerate(bcs.faces[axis]):
            if not (isinstance(bc, Outflow) and bc.absorb_liquid):
                continue
            sl = list(grid.interior())
            sl[axis] = slice(g, g + ABSORB_CELLS) if side == 0 else slice(g + n - ABSORB_CELLS, g + n)
            sl = tuple(sl)
            removed += float(np.sum(phi[sl]))
            phi[sl] = 0.0
            if grad is not None:
                grad[(slice(None),) + sl] = 0.0
    return removed * grid.cell_volume


__all__ = ["Wall", "Inflow", "Outflow", "Periodic", "BoundaryConditions", "fill_velocity_halos",
           "fill_scalar_halos", "absorb_liquid", "absorbs_liquid", "ABSORB_CELLS",
           "set_boundary_normal_velocity", "CENTRE", "FACES"]
