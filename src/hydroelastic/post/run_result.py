"""A run directory read once: the resolved case, the series, the summary, the bodies, the gauges, the field files.

:class:`RunResult` is what :func:`hydroelastic.run` returns and :func:`hydroelastic.open_run` opens; each
file is read on first use and kept (``series.csv``, ``summary.json``, ``case.toml``, the ``.pvd``
collection), and the field and particle files are read only when a snapshot is asked for, by time.
Units are SI throughout (m, s, kg, Pa, N; in 2D, forces per metre of depth).

A run directory (docs/getting-started.md) holds::

    case.toml           the fully resolved case
    series.csv          time (s) and one column per probe, body quantity (<body>.vy, ...) and gauge (<gauge>.strain)
    summary.json        steps, wall time, solver statistics; body, reference and profile numbers
    fields/fluid.pvd    the output times of fields/fluid_NNNNN.vti (part 0), fields/particles_NNNNN.vtp
                        (free-surface particles, part 1) and fields/<body>_NNNNN.vtp (each body, parts 2, ...)
"""
from __future__ import annotations

import json
import os
import shutil
import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ..io.series import read_series
from ..io.vtk import PvdCollection, read_vti, read_vtp
from .body_figures import body_names, gauge_columns

__all__ = ["RunResult", "FluidField", "PointSet", "Snapshots", "RunFileError"]

#: the .pvd part of the fluid fields and of the free-surface particles; bodies follow from 2 on
FLUID_PART, PARTICLES_PART = 0, 1


class RunFileError(FileNotFoundError):
    """A file the request needs is not in the run directory (a run that has not written it yet, or no run)."""


@dataclass(frozen=True)
class FluidField:
    """The fluid's cell fields at one output time, as written to ``fields/fluid_NNNNN.vti``.

    ``arrays`` maps a name to an array indexed [i, j, k] (and a last axis of 3 components for vectors):
    ``velocity`` (m/s, at the cell centres), ``pressure`` (Pa), ``phi_liquid``, ``phi_gas``, ``phi_solid``
    (volume fractions, 1) and ``density`` (kg/m^3). A 2D run has one cell in z (k = 0).
    """

    time: float                              #: s
    origin: tuple[float, float, float]       #: m, the lower corner of the grid's interior
    spacing: tuple[float, float, float]      #: m, the cell size in x, y, z
    cells: tuple[int, int, int]              #: cells in x, y, z
    arrays: dict[str, np.ndarray] = field(repr=False)
    path: Path | None = None                 #: the .vti file read

    def __getitem__(self, name: str) -> np.ndarray:
        """One cell array by name (KeyError naming the arrays there are)."""
        try:
            return self.arrays[name]
        except KeyError:
            raise KeyError(f"no cell array {name!r} in {self.path or 'the field'}; "
                           f"there are: {', '.join(self.arrays)}") from None

    def centres(self, axis: str) -> np.ndarray:
        """Cell-centre coordinates (m) along ``axis`` ('x', 'y' or 'z')."""
        d = "xyz".index(axis)
        return self.origin[d] + (np.arange(self.cells[d]) + 0.5) * self.spacing[d]


@dataclass(frozen=True)
class PointSet:
    """Particles at one output time: free-surface particles or a body's SPH particles (a ``.vtp`` file).

    ``positions`` is (N, 3) in m (z = 0 in 2D); ``arrays`` the per-particle data: for the free-surface
    particles ``radius`` (m) and ``phi_p``; for a body ``velocity`` (m/s), ``fluid_force`` (N, per metre
    of depth in 2D), ``density`` (kg/m^3) and, for an elastic body, ``von_mises`` and ``pressure`` (Pa),
    ``max_principal_strain``, ``hoop_strain`` (2D) and ``plastic_strain`` (1).
    """

    time: float                              #: s
    positions: np.ndarray = field(repr=False)
    arrays: dict[str, np.ndarray] = field(repr=False)
    path: Path | None = None                 #: the .vtp file read

    def __getitem__(self, name: str) -> np.ndarray:
        """One per-particle array by name (KeyError naming the arrays there are)."""
        try:
            return self.arrays[name]
        except KeyError:
            raise KeyError(f"no point array {name!r} in {self.path or 'the particles'}; "
                           f"there are: {', '.join(self.arrays)}") from None

    def __len__(self) -> int:
        """The number of particles."""
        return len(self.positions)


class Snapshots:
    """The output times of one kind of file (fluid fields, free-surface particles, one body), read lazily.

    ``snapshots.times`` is the array of output times (s); ``snapshots[i]`` reads the i-th file (negative
    indices count from the last), ``snapshots.at(t)`` the one nearest to time ``t`` (s); iterating reads
    them in time order. Nothing is read before it is asked for.
    """

    def __init__(self, what: str, entries: list[tuple[float, Path]], reader):
        self.what = what
        self._entries = sorted(entries, key=lambda e: e[0])
        self._reader = reader

    @property
    def times(self) -> np.ndarray:
        """The output times (s), ascending."""
        return np.array([t for t, _ in self._entries], dtype=float)

    @property
    def paths(self) -> list[Path]:
        """The files, in time order."""
        return [p for _, p in self._entries]

    def __len__(self) -> int:
        return len(self._entries)

    def __bool__(self) -> bool:
        return bool(self._entries)

    def __repr__(self) -> str:
        if not self._entries:
            return f"<Snapshots of {self.what}: none>"
        return (f"<Snapshots of {self.what}: {len(self)} from t = {self._entries[0][0]:g} s "
                f"to {self._entries[-1][0]:g} s>")

    def _none(self) -> RunFileError:
        return RunFileError(f"no {self.what} files in this run (fields/fluid.pvd lists none that exist)")

    def __getitem__(self, index: int):
        """Read the ``index``-th file in time order."""
        if not self._entries:
            raise self._none()
        try:
            t, path = self._entries[index]
        except IndexError:
            raise IndexError(f"{self.what}: index {index} out of range ({len(self)} output times)") from None
        return self._reader(t, path)

    def __iter__(self) -> Iterator:
        for t, path in self._entries:
            yield self._reader(t, path)

    def index(self, time: float) -> int:
        """The index of the output time nearest to ``time`` (s)."""
        if not self._entries:
            raise self._none()
        return int(np.argmin(np.abs(self.times - float(time))))

    def at(self, time: float, tolerance: float | None = None):
        """Read the file nearest to ``time`` (s); with ``tolerance`` (s), LookupError if none is that close."""
        k = self.index(time)
        t = self._entries[k][0]
        if tolerance is not None and abs(t - float(time)) > tolerance:
            raise LookupError(f"no {self.what} within {tolerance:g} s of t = {float(time):g} s "
                              f"(the nearest output is at t = {t:g} s)")
        return self[k]


def _read_fluid(time: float, path: Path) -> FluidField:
    origin, spacing, cells, arrays = read_vti(path)
    return FluidField(time=time, origin=origin, spacing=spacing, cells=cells, arrays=arrays, path=path)


def _read_points(time: float, path: Path) -> PointSet:
    positions, arrays = read_vtp(path)
    return PointSet(time=time, positions=positions, arrays=arrays, path=path)


class RunResult:
    """The files of one run directory, each read once on first use (SI units throughout).

    ``RunResult(path)`` opens a finished, stopped or running run; nothing is read until asked for.

    * :attr:`case`: the resolved case (:class:`hydroelastic.Case`) from ``case.toml``;
    * :attr:`series`: ``series.csv`` as {column: float64 array}, ``time`` (s) first;
      :meth:`to_dataframe` the same as a pandas DataFrame indexed by time;
    * :attr:`summary`: ``summary.json`` (steps, wall seconds, body and reference numbers);
    * :attr:`bodies` / :meth:`body`: each body's series (``x``, ``y``, ``vy`` ..., m and m/s);
      :attr:`gauges`: each strain gauge's strain (1);
    * :attr:`fields`, :meth:`particles`: the field and particle files by time (:class:`Snapshots`).

    A missing file raises :class:`RunFileError` (a FileNotFoundError) naming it.
    """

    def __init__(self, path: str | os.PathLike, *, case: Any = None, summary: dict | None = None,
                 temporary: bool = False):
        """Open the run directory ``path``; ``case`` and ``summary`` spare reading them when already known.

        ``temporary``: the directory is removed by :meth:`close` or when the result is garbage-collected.
        """
        self.path = Path(path)
        if not self.path.is_dir():
            raise RunFileError(f"{self.path} is not a directory: not a run directory")
        if not any((self.path / name).exists() for name in ("case.toml", "series.csv", "summary.json",
                                                                "fields/fluid.pvd")):
            raise RunFileError(f"{self.path} holds none of case.toml, series.csv, summary.json, fields/fluid.pvd: "
                               "not a run directory")
        self._case = case
        self._summary = summary
        self._series: dict[str, np.ndarray] | None = None
        self._pvd: list[tuple[float, int, Path]] | None = None
        self._remove = weakref.finalize(self, shutil.rmtree, str(self.path), True) if temporary else None

    def __repr__(self) -> str:
        return f"RunResult({str(self.path)!r})"

    # ------------------------------------------------------------------ the temporary directory
    def close(self) -> None:
        """Remove the run's directory if :func:`hydroelastic.run` made it temporary (``out=None``); else nothing."""
        if self._remove is not None:
            self._remove()

    def __enter__(self) -> "RunResult":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ files read once
    def _file(self, name: str, why: str) -> Path:
        path = self.path / name
        if not path.is_file():
            raise RunFileError(f"{path} does not exist ({why})")
        return path

    @property
    def case(self):
        """The resolved case (:class:`hydroelastic.Case`), from ``case.toml`` (CaseError if it no longer validates)."""
        if self._case is None:
            from ..config.loader import load_case
            self._case = load_case(self._file("case.toml", "the run writes it before its first step"))
        return self._case

    @property
    def series(self) -> dict[str, np.ndarray]:
        """``series.csv`` as {column: float64 array}: ``time`` (s), then probes (their quantity's SI unit),
        body columns ``<body>.<quantity>`` and gauge columns ``<gauge>.strain`` (1)."""
        if self._series is None:
            path = self._file("series.csv", "the run writes a row at every output interval")
            self._series = read_series(path)
            if "time" not in self._series:
                raise RunFileError(f"{path} holds no complete header line yet")
        return self._series

    @property
    def time(self) -> np.ndarray:
        """The series' output times (s)."""
        return self.series["time"]

    def to_dataframe(self):
        """The series as a pandas DataFrame indexed by ``time`` (s); ImportError when pandas is not installed."""
        try:
            import pandas
        except ImportError:
            raise ImportError("RunResult.to_dataframe needs pandas, which is not installed "
                              "(pip install pandas); RunResult.series holds the same columns as numpy arrays") from None
        frame = pandas.DataFrame({k: v for k, v in self.series.items() if k != "time"},
                                 index=pandas.Index(self.series["time"], name="time"))
        return frame

    @property
    def summary(self) -> dict:
        """``summary.json``: steps, final time (s), wall_seconds, solver statistics and the body, reference
        and profile numbers (written when the run ends: RunFileError before)."""
        if self._summary is None:
            path = self._file("summary.json", "the run writes it when it ends")
            self._summary = json.loads(path.read_text(encoding="utf-8"))
        return self._summary

    # ------------------------------------------------------------------ bodies and gauges
    @property
    def bodies(self) -> list[str]:
        """The names of the run's bodies (those with columns ``<body>.vy`` in the series), in case order."""
        return body_names(self.series)

    def body(self, name: str) -> dict[str, np.ndarray]:
        """One body's series: {'time': s, 'x', 'y'(, 'z'): m, 'vx', 'vy'(, 'vz'): m/s, 'fx', ...: N (N/m in 2D),
        'substeps', and its surface pressure probes (Pa)}, the column names without ``<body>.``."""
        if name not in self.bodies:
            raise KeyError(f"no body {name!r} in {self.path / 'series.csv'}; "
                           f"bodies: {', '.join(self.bodies) or 'none'}")
        prefix = name + "."
        return {"time": self.series["time"],
                **{c[len(prefix):]: v for c, v in self.series.items() if c.startswith(prefix)}}

    @property
    def gauges(self) -> dict[str, np.ndarray]:
        """Each strain gauge's strain history (1; the series' ``<gauge>.strain`` columns), by gauge name."""
        return {c[:-len(".strain")]: self.series[c] for c in gauge_columns(self.series)}

    # ------------------------------------------------------------------ fields and particles, by time
    def _entries(self) -> list[tuple[float, int, Path]]:
        if self._pvd is None:
            pvd = self.path / "fields" / "fluid.pvd"
            self._pvd = [] if not pvd.exists() else [
                (t, part, pvd.parent / f) for t, part, f in PvdCollection(pvd).entries if (pvd.parent / f).exists()]
        return self._pvd

    @property
    def fields(self) -> Snapshots:
        """The fluid fields by output time (:class:`Snapshots` of :class:`FluidField`), from fields/fluid.pvd."""
        entries = [(t, f) for t, part, f in self._entries() if part == FLUID_PART and f.suffix == ".vti"]
        return Snapshots("fluid field", entries, _read_fluid)

    def particles(self, body: str | None = None) -> Snapshots:
        """The free-surface particles (``body=None``) or one body's SPH particles by output time
        (:class:`Snapshots` of :class:`PointSet`); KeyError for a body that wrote no particle files."""
        vtp = [(t, part, f) for t, part, f in self._entries() if f.suffix == ".vtp"]
        if body is None:
            return Snapshots("free-surface particle", [(t, f) for t, part, f in vtp if part == PARTICLES_PART],
                             _read_points)
        mine = [(t, f) for t, part, f in vtp if part > PARTICLES_PART and f.stem.rsplit("_", 1)[0] == body]
        if not mine:
            written = sorted({f.stem.rsplit("_", 1)[0] for _, part, f in vtp if part > PARTICLES_PART})
            raise KeyError(f"no particle files of body {body!r} in {self.path / 'fields'}; "
                           f"bodies with particle files: {', '.join(written) or 'none'}")
        return Snapshots(f"{body} particle", mine, _read_points)

    # ------------------------------------------------------------------ figures
    def make_figures(self) -> list[Path]:
        """Draw (again) every figure of the run into ``figures/`` from its files; returns the PNG paths."""
        from .figures import make_run_figures
        return make_run_figures(self.path)
