"""The staggered (MAC) grid: cell and face locations, halos, and the arrays that live on them.

Layout and index conventions are drawn in ``docs/grid.md``: every array is 3D,
storage index = logical index + halo, cell ``I`` has its low faces at storage
``I`` and its high faces at ``I + 1``; a 2D grid has ``nz = 1``, no halo in z
and a z stride of 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..backend import FLOAT

HALO = 3  # CIP sweeps read two cells upwind beyond the rows they update in the halo

CENTRE, XFACE, YFACE, ZFACE = "centre", "x-face", "y-face", "z-face"
FACES = (XFACE, YFACE, ZFACE)


def spacing3(dx) -> tuple[float, float, float]:
    """Cell sizes (m) along x, y, z from one size (cubic cells), two (a 2D grid's x and y; z takes x's,
    never differenced there) or three (a grid's ``spacing``); each must be finite and > 0."""
    h = tuple(float(v) for v in np.atleast_1d(np.asarray(dx, dtype=float)))
    if len(h) == 1:
        h = h * 3
    elif len(h) == 2:
        h = h + (h[0],)
    if len(h) != 3 or not all(v > 0.0 and np.isfinite(v) for v in h):
        raise ValueError(f"cell sizes need one positive value or one per axis, got {dx!r}")
    return h


def uniform_spacing(h, sz) -> bool:
    """Whether the axes a kernel differences (x and y, and z when the z stride ``sz`` is 1) share one
    spacing in ``h`` = (hx, hy, hz): the cubic-cell expressions of before apply, bit for bit."""
    return len(set(h[:3 if sz else 2])) == 1


class AnisotropicGridError(ValueError):
    """A code path that takes one cell size was handed a grid whose cells differ in size per axis."""


@dataclass(frozen=True, init=False)
class StaggeredGrid:
    """A Cartesian MAC grid of ``cells`` box cells of sides ``spacing`` (m per axis) from ``origin`` (m).

    ``dx`` given to the constructor is one number (cubic cells) or one value per axis (cells
    longer than they are tall: a flume's 4:1 cells; a 2D grid takes two, or three as ``spacing`` gives
    them). The z spacing of a 2D grid is its x spacing (the unit depth of docs/grid.md); nothing
    differences along z there (stride 0).
    """

    cells: tuple[int, int, int]
    spacing: tuple[float, float, float]
    origin: tuple[float, float, float]
    dimension: int

    def __init__(self, cells, dx, origin=(0.0, 0.0, 0.0), dimension: int = 2):
        cells = tuple(int(c) for c in cells)
        if len(cells) == 2:
            cells = cells + (1,)
        origin = tuple(float(o) for o in origin) + (0.0,) * (3 - len(origin))
        if dimension == 2 and cells[2] != 1:
            raise ValueError("a 2D grid has exactly one cell in z")
        given = np.atleast_1d(np.asarray(dx, dtype=float)).size
        if given not in (1, dimension, 3):
            raise ValueError(f"dx needs one value or one per axis ({dimension}), got {given}")
        if min(cells) < 1 or not np.all((np.asarray(dx, dtype=float) > 0) & np.isfinite(dx)):
            raise ValueError("grid needs at least one cell per axis and dx > 0")
        h = spacing3(dx)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "spacing", h)
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "dimension", int(dimension))

    # --- cell sizes --------------------------------------------------------------------
    @property
    def isotropic(self) -> bool:
        """Whether the cells are cubes (squares in 2D): every axis' spacing equal."""
        return len(set(self.spacing[:self.dimension])) == 1

    @property
    def dx(self) -> float:
        """The one cell size (m) of a grid of cubic cells; an anisotropic grid raises (use ``spacing``)."""
        if not self.isotropic:
            raise AnisotropicGridError(
                f"this code path takes cubic cells; the grid's are {' x '.join(f'{h:g}' for h in self.spacing[:self.dimension])} m")
        return self.spacing[0]

    @property
    def min_spacing(self) -> float:
        """The smallest cell side (m) over the grid's axes (the CFL and length scales use it)."""
        return min(self.spacing[:self.dimension])

    @property
    def max_spacing(self) -> float:
        """The largest cell side (m) over the grid's axes."""
        return max(self.spacing[:self.dimension])

    # --- sizes -----------------------------------------------------------------------
    @property
    def halo(self) -> tuple[int, int, int]:
        """Halo width per axis (cells): HALO (3) in x and y, and in z only in 3D."""
        return (HALO, HALO, HALO if self.dimension == 3 else 0)

    @property
    def sz(self) -> int:
        """Stride of a z-neighbour in kernels: 1 in 3D, 0 in 2D (z differences vanish)."""
        return 1 if self.dimension == 3 else 0

    @property
    def ncells(self) -> int:
        """Number of interior cells."""
        return int(np.prod(self.cells))

    @property
    def lengths(self) -> tuple[float, float, float]:
        """Domain extent per axis (m); z extent of a 2D grid is one z spacing (unit depth per dx)."""
        return tuple(n * h for n, h in zip(self.cells, self.spacing))

    @property
    def cell_volume(self) -> float:
        """Volume of a cell (m^3 in 3D, m^2 per unit depth in 2D)."""
        if self.isotropic:
            return self.spacing[0] ** self.dimension  # as the cubic grid always did, bit for bit
        return float(np.prod(self.spacing[:self.dimension]))

    def shape(self, location: str = CENTRE) -> tuple[int, int, int]:
        """Storage shape (with halos) of an array at ``location``."""
        g = self.halo
        s = [n + 2 * h for n, h in zip(self.cells, g)]
        if location != CENTRE:
            s[FACES.index(location)] += 1
        return tuple(s)

    def interior(self, location: str = CENTRE) -> tuple[slice, slice, slice]:
        """Storage slices of the interior points (faces: including both boundary faces)."""
        g = self.halo
        sl = [slice(h, h + n) for n, h in zip(self.cells, g)]
        if location != CENTRE:
            a = FACES.index(location)
            sl[a] = slice(g[a], g[a] + self.cells[a] + 1)
        return tuple(sl)

    def bounds(self, location: str = CENTRE) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
        """Interior storage index range ``[lo, hi)`` per axis at ``location``, for kernels."""
        sl = self.interior(location)
        return tuple(s.start for s in sl), tuple(s.stop for s in sl)

    # --- arrays and coordinates ------------------------------------------------------------
    def zeros(self, location: str = CENTRE) -> np.ndarray:
        """A zero array at ``location`` with halos."""
        return np.zeros(self.shape(location), dtype=FLOAT)

    def coordinates(self, location: str = CENTRE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """1D coordinates (m) of the storage points along x, y, z at ``location`` (halos included)."""
        out = []
        for a in range(3):
            n = self.shape(location)[a]
            offset = 0.0 if location != CENTRE and FACES.index(location) == a else 0.5
            idx = np.arange(n) - self.halo[a] + offset
            out.append(self.origin[a] + idx * self.spacing[a])
        return tuple(out)

    def mesh(self, location: str = CENTRE, interior: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """3D coordinate arrays (m) of the points at ``location`` (interior only by default)."""
        xs = self.coordinates(location)
        if interior:
            sl = self.interior(location)
            xs = tuple(x[s] for x, s in zip(xs, sl))
        return np.meshgrid(*xs, indexing="ij")

    def cell_index(self, point) -> tuple[int, int, int]:
        """Storage index of the cell that contains ``point`` (m), clamped to the interior."""
        idx = []
        for a in range(3):
            x = point[a] if a < len(point) else self.origin[a] + 0.5 * self.spacing[a]
            i = int(np.floor((x - self.origin[a]) / self.spacing[a]))
            i = min(max(i, 0), self.cells[a] - 1)
            idx.append(i + self.halo[a])
        return tuple(idx)
