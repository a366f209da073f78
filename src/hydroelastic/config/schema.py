"""Typed case files: the pydantic schema of a case (physics apart from numerics), SI units throughout.

Every field states its unit in its description (and in ``json_schema_extra["unit"]``) and carries its
default and range, so the case-file reference can be generated from the schema. All models forbid
unknown keys. Checks that need more than one field (vector lengths against ``domain.dimension``, whole
cell counts, periodic pairs, probes inside the domain) run in ``Case``'s validator and raise
:class:`CaseProblems`, which carries one ``(key, value, message)`` per problem so the loader can print
one line for each.
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import Field, field_validator, model_validator

from .bodies import BodySpec, body_problems
from .common import AXES, NO_VALUE, CaseProblems, SpecModel, short_float, spec_field
from .datasets import load_reference
from .numerics import NumericsSpec
from .records import OutputSpec, ProbeSpec, ProfileSpec, ReferenceSpec
from .waves import WavesSpec, wave_problems


FACES = ("x_low", "x_high", "y_low", "y_high", "z_low", "z_high")
SHAPE_KEYS = {"box": ("lower", "upper"), "circle": ("center", "radius"), "sphere": ("center", "radius"),
              "polygon": ("points",), "half-space": ("point", "normal")}
GEOMETRY_KEYS = ("lower", "upper", "center", "radius", "points", "point", "normal")
DEFAULT_GRAVITY = {2: [0.0, -9.81], 3: [0.0, 0.0, -9.81]}
CELL_TOLERANCE = 1e-6  # relative distance of length/dx from a whole number
MIN_CELLS = 2  # cells along each axis at least (line probes and gradients need two)
MAX_DENSITY_RATIO = 1e5  # largest density ratio between phases (bodies included) a case may ask for
MAX_CELLS_LIMIT = 1_000_000_000  # grid.max_cells may be raised up to this, never further
MAX_ASPECT_RATIO = 8.0  # longest over shortest cell side: the pressure solver's iteration bound is tested to 8:1


class DomainSpec(SpecModel):
    """The box the grid fills, and gravity."""

    dimension: Literal[2, 3] = spec_field(unit="1", doc="number of space dimensions: 2 or 3")
    lower: list[float] = spec_field(unit="m", doc="lower corner of the domain, one coordinate per dimension")
    upper: list[float] = spec_field(unit="m", doc="upper corner of the domain, each coordinate above lower's")
    gravity: list[float] | None = spec_field(
        None, unit="m/s^2", doc="gravitational acceleration vector; default (0, -9.81) in 2D, (0, 0, -9.81) in 3D")

    @field_validator("dimension", mode="before")
    @classmethod
    def _integer_dimension(cls, value: Any) -> Any:
        """Reject 2.0 or true: the dimension is the integer 2 or 3."""
        if not isinstance(value, int) or isinstance(value, bool):
            raise CaseProblems([("", value, "must be the integer 2 or 3")])
        return value

    @model_validator(mode="after")
    def _check(self) -> DomainSpec:
        """Vector lengths match the dimension, upper > lower, gravity filled in."""
        d, problems = self.dimension, []
        for key in ("lower", "upper", "gravity"):
            vec = getattr(self, key)
            if vec is not None and len(vec) != d:
                problems.append((key, vec, f"needs {d} components (domain.dimension = {d}), got {len(vec)}"))
        if not problems:
            for axis, (lo, hi) in enumerate(zip(self.lower, self.upper)):
                if not hi > lo:
                    problems.append(("upper", self.upper, f"upper {AXES[axis]} ({short_float(hi)} m) must exceed "
                                                          f"lower {AXES[axis]} ({short_float(lo)} m)"))
                elif not math.isfinite(hi - lo):
                    problems.append(("upper", self.upper, "domain size is not a finite number"))
        if problems:
            raise CaseProblems(problems)
        if self.gravity is None:
            self.gravity = list(DEFAULT_GRAVITY[d])
        return self

    @property
    def lengths(self) -> list[float]:
        """Domain size along each axis (m)."""
        return [hi - lo for lo, hi in zip(self.lower, self.upper)]


class GridSpec(SpecModel):
    """The uniform Cartesian staggered grid."""

    dx: float | list[float] = spec_field(
        unit="m", doc="cell size: one number for cubic cells, or one per axis for box cells (e.g. [0.04, 0.01], a "
                      f"flume's 4:1 cells; aspect ratio at most {MAX_ASPECT_RATIO:g}); each > 0; each domain length / its "
                      f"cell size must be whole, with at least {MIN_CELLS} cells along each axis")

    @field_validator("dx", mode="before")
    @classmethod
    def _sizes(cls, value: Any) -> Any:
        """A number or a list of numbers, every one > 0: one message, whichever form was given."""
        sizes = value if isinstance(value, list) else [value]
        if not sizes or not all(isinstance(h, (int, float)) and not isinstance(h, bool) for h in sizes):
            shown = NO_VALUE if isinstance(value, dict) else value  # a table prints as its key alone
            raise CaseProblems([("", shown, "must be a number (m), or one per axis as a list of numbers")])
        if not all(h > 0 for h in sizes):
            raise CaseProblems([("", value, "must be greater than 0 (m)")])
        return [float(h) for h in value] if isinstance(value, list) else float(value)

    def spacing(self, dimension: int) -> list[float]:
        """The cell size along each of ``dimension`` axes (m) (a list of the wrong length, which the case
        refuses, reads as its smallest size on every axis so that the other checks can still run)."""
        if isinstance(self.dx, list):
            return list(self.dx) if len(self.dx) == dimension else [min(self.dx)] * dimension
        return [self.dx] * dimension

    @property
    def isotropic(self) -> bool:
        """Whether the cells are cubes (one size, or one repeated per axis)."""
        return not isinstance(self.dx, list) or len(set(self.dx)) <= 1

    max_cells: int = spec_field(50_000_000, unit="1", doc="guard: refuse a grid with more cells than this (about 0.5 kB "
                            "of memory per cell)", gt=0, le=MAX_CELLS_LIMIT)


class TimeSpec(SpecModel):
    """End time and time-step control."""

    end: float = spec_field(unit="s", doc="end time of the run", gt=0)
    cfl: float = spec_field(0.25, unit="1", doc="advective CFL number, 0 < cfl <= 1", gt=0, le=1)
    gas_cfl: float | None = spec_field(None, unit="1", doc="advective CFL number on the faces of pure gas (neither "
                                   "neighbouring cell at least half liquid or solid); default: time.cfl. Fast air "
                                   "(a cushion escaping under a slamming body, spray) then sets a longer step than "
                                   "the liquid's own; CIP needs the departure point in the upwind cell, so at most "
                                   "0.9 (0.5 with numerics.phi_scheme = 'thinc')", gt=0, le=0.9)
    max_dt: float = spec_field(1e-3, unit="s", doc="largest time step allowed", gt=0)
    min_dt: float = spec_field(1e-10, unit="s", doc="time-step floor: a step below it counts as divergence", gt=0)
    adaptive: bool = spec_field(True, unit="", doc="adapt the step to the CFL, viscous and gravity limits")

    @model_validator(mode="after")
    def _check(self) -> TimeSpec:
        """The floor lies below the ceiling."""
        if not self.min_dt < self.max_dt:
            raise CaseProblems([("min_dt", self.min_dt, f"must be smaller than time.max_dt = {short_float(self.max_dt)} s")])
        return self


class FluidSpec(SpecModel):
    """One fluid phase: at most one gas and one liquid per case."""

    name: str = spec_field(unit="", doc="a name for the fluid, e.g. 'water'", min_length=1, max_length=64)
    phase: Literal["gas", "liquid"] = spec_field(unit="", doc="which phase the fluid is: 'gas' or 'liquid'")
    density: float = spec_field(unit="kg/m^3", doc="density", gt=0)
    viscosity: float = spec_field(unit="Pa s", doc="dynamic viscosity", ge=0)
    sound_speed: float | None = spec_field(
        None, unit="m/s", doc="speed of sound, gas only: enables C-CUP's compressibility term (M5)", gt=0)

    @model_validator(mode="after")
    def _check(self) -> FluidSpec:
        """Only a gas may have a sound speed."""
        if self.sound_speed is not None and self.phase == "liquid":
            raise CaseProblems([("sound_speed", self.sound_speed,
                                 "only a gas may have a sound speed (the liquid is incompressible)")])
        return self


class RegionSpec(SpecModel):
    """A shape filled with one phase at t = 0; later regions overwrite earlier ones.

    A shape may reach past the domain (the part outside is cut off) but must overlap it.
    """

    phase: Literal["gas", "liquid"] = spec_field(unit="", doc="the phase that fills the shape")
    shape: Literal["box", "circle", "sphere", "polygon", "half-space"] = spec_field(unit="", doc="kind of shape")
    lower: list[float] | None = spec_field(None, unit="m", doc="box: lower corner")
    upper: list[float] | None = spec_field(None, unit="m", doc="box: upper corner")
    center: list[float] | None = spec_field(None, unit="m", doc="circle (2D) or sphere (3D): centre")
    radius: float | None = spec_field(None, unit="m", doc="circle or sphere: radius", gt=0)
    points: list[list[float]] | None = spec_field(None, unit="m", doc="polygon (2D): vertices [[x, y], ...], >= 3")
    point: list[float] | None = spec_field(None, unit="m", doc="half-space: a point on its bounding plane")
    normal: list[float] | None = spec_field(
        None, unit="1", doc="half-space: plane normal; the phase fills where (x - point).normal < 0")
    velocity: list[float] | None = spec_field(None, unit="m/s", doc="initial velocity inside the region")

    @model_validator(mode="after")
    def _check(self) -> RegionSpec:
        """The keys the shape needs are given; keys of other shapes are not."""
        needed, problems = SHAPE_KEYS[self.shape], []
        for key in GEOMETRY_KEYS:
            value = getattr(self, key)
            if key in needed and value is None:
                problems.append((key, NO_VALUE, f"missing: shape '{self.shape}' needs {', '.join(needed)}"))
            elif key not in needed and value is not None:
                problems.append((key, value, f"not used by shape '{self.shape}' (it takes {', '.join(needed)})"))
        if problems:
            raise CaseProblems(problems)
        return self


class WallBoundarySpec(SpecModel):
    """A solid wall: no-slip (default) or free-slip, optionally moving along itself."""

    type: Literal["wall"] = spec_field("wall", unit="", doc="boundary kind")
    slip: bool = spec_field(False, unit="", doc="free-slip (true) or no-slip (false)")
    velocity: list[float] | None = spec_field(
        None, unit="m/s", doc="tangential wall velocity (e.g. a moving lid); its normal component must be 0")


class InflowBoundarySpec(SpecModel):
    """A prescribed inflow velocity: constant (with a ramp) or a table in time."""

    type: Literal["inflow"] = spec_field(unit="", doc="boundary kind")
    velocity: list[float] | None = spec_field(None, unit="m/s", doc="inflow velocity vector (or give table)")
    ramp_time: float = spec_field(0.0, unit="s", doc="linear ramp of velocity from 0 over this time", ge=0)
    table: list[list[float]] | None = spec_field(
        None, unit="s, m/s", doc="rows [t, u, v(, w)], piecewise-linear in time (or give velocity)")

    @model_validator(mode="after")
    def _check(self) -> InflowBoundarySpec:
        """Exactly one of velocity and table; table times increase."""
        if self.velocity is None and self.table is None:
            raise CaseProblems([("", NO_VALUE, "an inflow needs either velocity or table (exactly one)")])
        if self.velocity is not None and self.table is not None:
            raise CaseProblems([("table", NO_VALUE, "an inflow takes either velocity or table, not both: remove "
                                                    "table for a constant velocity, or velocity for a table in time")])
        if self.table is not None:
            if not self.table:
                raise CaseProblems([("table", self.table, "needs at least one row [t, u, v(, w)]")])
            times = [row[0] if row else math.nan for row in self.table]
            if any(not b > a for a, b in zip(times, times[1:])):
                raise CaseProblems([("table", NO_VALUE, "times (first column) must increase strictly")])
        return self


class OutflowBoundarySpec(SpecModel):
    """An open boundary held at a reference pressure."""

    type: Literal["outflow"] = spec_field(unit="", doc="boundary kind")
    pressure: float = spec_field(0.0, unit="Pa", doc="reference pressure at the boundary")
    absorb_liquid: bool = spec_field(False, unit="",
                                 doc="liquid reaching the face leaves the domain: its fraction is set to 0 in the two "
                                     "cells next to it (an open lid over a splash; the volume taken is in "
                                     "summary.json as liquid_absorbed). Not for a face water should flow out through")


class PeriodicBoundarySpec(SpecModel):
    """Periodic: must be set on both faces of an axis."""

    type: Literal["periodic"] = spec_field(unit="", doc="boundary kind")


BoundarySpec = Annotated[Union[WallBoundarySpec, InflowBoundarySpec, OutflowBoundarySpec, PeriodicBoundarySpec],
                     Field(discriminator="type")]
BOUNDARY_TYPES = {"wall": WallBoundarySpec, "inflow": InflowBoundarySpec, "outflow": OutflowBoundarySpec,
                  "periodic": PeriodicBoundarySpec}
DEFAULT_FACE = {"type": "wall", "slip": True}


def _free_slip_wall() -> WallBoundarySpec:
    """The default face: a free-slip wall."""
    return WallBoundarySpec(slip=True)


def _face(axis: str, side: str) -> Any:
    """Field for one face; default free-slip wall."""
    return Field(default_factory=_free_slip_wall, description=f"the {side} {axis} face; default free-slip wall",
                 json_schema_extra={"unit": ""})


class BoundariesSpec(SpecModel):
    """Boundary condition on each face of the domain, chosen by ``type``."""

    x_low: BoundarySpec = _face("x", "low")
    x_high: BoundarySpec = _face("x", "high")
    y_low: BoundarySpec = _face("y", "low")
    y_high: BoundarySpec = _face("y", "high")
    z_low: BoundarySpec | None = Field(None, description="the low z face (3D only); default free-slip wall",
                                   json_schema_extra={"unit": ""})
    z_high: BoundarySpec | None = Field(None, description="the high z face (3D only); default free-slip wall",
                                    json_schema_extra={"unit": ""})


def _cell_counts(lengths: list[float], dx: float | list[float]) -> list[float]:
    """Domain lengths / dx (one size or one per axis), as floats (inf when the ratio overflows)."""
    out = []
    sizes = dx if isinstance(dx, list) else [dx] * len(lengths)
    for length, h in zip(lengths, sizes):
        try:
            out.append(length / h)
        except (OverflowError, ZeroDivisionError):
            out.append(math.inf)
    return out


def _whole(n: float) -> bool:
    """Whether a cell count is a whole number >= MIN_CELLS within CELL_TOLERANCE."""
    return math.isfinite(n) and round(n) >= MIN_CELLS and abs(n - round(n)) <= CELL_TOLERANCE * max(n, 1.0)


def _count_text(n: float) -> str:
    """A (possibly huge or fractional) cell count as short text: 7200000000, 57.15, 1.2e+30."""
    if math.isinf(n):
        return "more than 1e+308"
    if math.isnan(n) or n >= 1e15:
        return f"{n:.3g}"
    return str(int(round(n))) if abs(n - round(n)) <= CELL_TOLERANCE * max(n, 1.0) else short_float(n)


def suggest_dx(lengths: list[float], dx: float, tries: int = 20000) -> float | None:
    """The dx closest to ``dx`` that divides every domain length into a whole number of cells (None if none)."""
    n0 = lengths[0] / dx
    if not math.isfinite(n0) or n0 > 1e9:
        return None
    base = max(MIN_CELLS, int(n0))
    for step in range(tries):
        for n in (base + step, base - step + 1) if step else (base, base + 1):
            if n >= MIN_CELLS:
                d = lengths[0] / n
                if all(_whole(c) for c in _cell_counts(lengths, d)):
                    return d
    return None


class Case(SpecModel):
    """A complete case: domain, grid, time, fluids and initial regions, boundaries, numerics, probes, output."""

    name: str = spec_field(unit="", doc="case name (run directory runs/<name>)", pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$",
                       max_length=100)
    description: str = spec_field("", unit="", doc="what the case is; the first line is its summary")
    expected_runtime: str = spec_field("", unit="", doc="rough wall time, e.g. '40 s on 2 cores'")
    preset: str | None = spec_field(None, unit="", doc="name of the [presets.<name>] table applied over the file's "
                                "keys (e.g. --set preset=paper); a resolved case keeps it as a record",
                                max_length=64)
    presets: dict[str, dict[str, Any]] = spec_field(
        default_factory=dict, unit="", doc="named sets of overrides: [presets.<name>] tables of "
                                           "\"dotted.key\" = value")
    domain: DomainSpec = Field(description="the box domain and gravity", json_schema_extra={"unit": ""})
    grid: GridSpec = Field(description="the grid", json_schema_extra={"unit": ""})
    time: TimeSpec = Field(description="end time and time-step control", json_schema_extra={"unit": ""})
    fluids: list[FluidSpec] = Field(default_factory=list, max_length=2,
                                description="the fluids, at most one per phase; none: a solid-only case (bodies in "
                                            "vacuum, the grid unused)",
                                json_schema_extra={"unit": ""})
    regions: list[RegionSpec] = Field(default_factory=list, description="initial phase regions, later overwrite earlier",
                                  json_schema_extra={"unit": ""})
    bodies: list[BodySpec] = Field(default_factory=list, description="solid bodies: SPH particles coupled to the "
                               "fluid (docs/method.md sections 4, 5)", json_schema_extra={"unit": ""})
    boundaries: BoundariesSpec = Field(default_factory=BoundariesSpec, description="boundary conditions per face",
                                   json_schema_extra={"unit": ""})
    numerics: NumericsSpec = Field(default_factory=NumericsSpec, description="numerical settings",
                               json_schema_extra={"unit": ""})
    waves: WavesSpec | None = Field(None, description="a wave tank: still water to a depth, a regular wave made "
                                "at x_low and absorbed at x_high by relaxation zones, an optional current",
                                json_schema_extra={"unit": ""})
    probes: list[ProbeSpec] = Field(default_factory=list, description="time series to record",
                                json_schema_extra={"unit": ""})
    references: list[ReferenceSpec] = Field(default_factory=list, description="data to draw probe series "
                                        "against (a figure, and the deviation in summary.json)",
                                        json_schema_extra={"unit": ""})
    profiles: list[ProfileSpec] = Field(default_factory=list, description="data to draw a field along a line against "
                                    "at the run's end (a figure, and the deviation in summary.json)",
                                    json_schema_extra={"unit": ""})
    output: OutputSpec = Field(default_factory=OutputSpec, description="output settings", json_schema_extra={"unit": ""})

    @field_validator("presets")
    @classmethod
    def _finite_presets(cls, value: dict) -> dict:
        """A preset not applied is kept as written: its numbers must be finite like every other number."""
        def walk(node, key):
            if isinstance(node, float) and not math.isfinite(node):
                raise CaseProblems([(key, node, "must be a finite number")])
            for k, v in (node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list)
                         else ()):
                walk(v, f"{key}.{k}")
        for name, table in value.items():
            walk(table, name)
        return value

    @model_validator(mode="after")
    def _check(self) -> Case:
        """Cross-section checks: cell counts, fluids, regions, boundaries, probes; fill 3D z faces."""
        if not self.fluids and not self.bodies:
            # nothing to simulate: the regions' and probes' complaints about missing phases would only echo it
            raise CaseProblems(self._fluid_problems())
        problems = (self._grid_problems() + self._fluid_problems() + self._region_problems()
                    + self._boundary_problems() + self._probe_problems() + self._reference_problems()
                    + self._profile_problems()
                    + self._stability_problems() + wave_problems(self)
                    + body_problems(self.bodies, self.domain.dimension, self.domain.lower, self.domain.upper,
                                    min(self.spacing), len(set(self.spacing)) == 1))
        if problems:
            raise CaseProblems(problems)
        if self.domain.dimension == 3:
            for face in ("z_low", "z_high"):
                if getattr(self.boundaries, face) is None:
                    setattr(self.boundaries, face, _free_slip_wall())
        return self

    @property
    def cells(self) -> tuple[int, int, int]:
        """Cells along x, y, z (nz = 1 in 2D)."""
        n = [int(round(c)) for c in _cell_counts(self.domain.lengths, self.spacing)]
        return (n[0], n[1], n[2] if len(n) == 3 else 1)

    @property
    def phases(self) -> dict[str, FluidSpec]:
        """The fluids by phase name."""
        return {f.phase: f for f in self.fluids}

    def _grid_problems(self) -> list[tuple[str, Any, str]]:
        """At least 2 cells along each axis (MIN_CELLS), at most grid.max_cells in all, whole cell counts."""
        lengths, dx, limit = self.domain.lengths, self.grid.dx, self.grid.max_cells
        if isinstance(dx, list):
            return self._box_cell_problems()
        counts = _cell_counts(lengths, dx)
        text = ", ".join(short_float(v) for v in lengths)

        def tip() -> str:
            hint = suggest_dx(lengths, dx)
            if hint is None:
                return "no nearby dx divides them all: adjust domain.upper"
            shape = " x ".join(str(int(round(c))) for c in _cell_counts(lengths, hint))
            return f"try dx = {hint:.10g} ({shape} cells)"

        if min(counts) < MIN_CELLS * (1 - CELL_TOLERANCE):
            what = "larger than the domain" if min(counts) < 1 else "too large"
            return [("grid.dx", dx, f"{what} (lengths {text} m): a grid needs at least {MIN_CELLS} cells along "
                                    f"each axis, dx <= {short_float(min(lengths) / MIN_CELLS)} m; {tip()}")]
        total = math.prod(counts)
        if total > limit * (1 + CELL_TOLERANCE):
            shape = " x ".join(_count_text(c) for c in counts)
            room = (f", or raise grid.max_cells (at most {MAX_CELLS_LIMIT}) if the memory allows"
                    if limit < MAX_CELLS_LIMIT else "")
            return [("grid.dx", dx, f"gives {_count_text(total)} cells, more than grid.max_cells = {limit} "
                                    f"(too many cells: {shape}); use a larger dx{room}")]
        if all(_whole(c) for c in counts):
            return []
        ratio = ", ".join(short_float(c) for c in counts)
        return [("grid.dx", dx, f"domain lengths {text} m are not whole multiples of dx ({ratio} cells); {tip()}")]

    def _box_cell_problems(self) -> list[tuple[str, Any, str]]:
        """grid.dx given per axis: one value per axis, aspect ratio bounded, whole cell counts on each axis."""
        d, dx, lengths, limit = self.domain.dimension, self.grid.dx, self.domain.lengths, self.grid.max_cells
        if len(dx) != d:
            return [("grid.dx", dx, f"needs one cell size or {d} (one per axis, domain.dimension = {d}), "
                                    f"got {len(dx)}")]
        if max(dx) > MAX_ASPECT_RATIO * min(dx):
            return [("grid.dx", dx, f"cells {max(dx) / min(dx):.3g}:1 exceed the aspect ratio "
                                    f"{MAX_ASPECT_RATIO:g}:1 the pressure solver is tested to")]
        problems = []
        counts = _cell_counts(lengths, dx)
        for axis, (n, h, length) in enumerate(zip(counts, dx, lengths)):
            if not _whole(n):
                near = max(MIN_CELLS, int(round(n))) if math.isfinite(n) else MIN_CELLS
                problems.append(("grid.dx", dx, f"the {AXES[axis]} length {short_float(length)} m is not a whole "
                                 f"number (at least {MIN_CELLS}) of cells of {short_float(h)} m "
                                 f"({short_float(n)}); try {AXES[axis]} size {length / near:.10g} m ({near} cells)"))
        total = math.prod(counts)
        if not problems and total > limit * (1 + CELL_TOLERANCE):
            problems.append(("grid.dx", dx, f"gives {_count_text(total)} cells, more than grid.max_cells = {limit}; "
                                            "use larger cells"))
        return problems

    @property
    def spacing(self) -> list[float]:
        """The cell size along each axis (m)."""
        return self.grid.spacing(self.domain.dimension)

    def _stability_problems(self) -> list[tuple[str, Any, str]]:
        """A time step that can never be stable; a density ratio beyond what the pressure solver is tested for."""
        problems: list[tuple[str, Any, str]] = []
        d, t = self.domain.dimension, self.time
        dx = min(self.spacing)
        nus = [f.viscosity / f.density for f in self.fluids if f.viscosity > 0]
        if nus:
            # the explicit viscous limit of Model.stable_dt: 0.8 dx^2 / (2 d nu) on cubic cells,
            # 0.8 / (2 nu sum_a 1 / h_a^2) on box cells
            if self.grid.isotropic:
                limit = 0.8 * dx * dx / (2 * d * max(nus))
            else:
                limit = 0.8 / (2 * max(nus) * sum(1.0 / (h * h) for h in self.spacing))
            if t.adaptive and limit < t.min_dt:
                problems.append(("time.min_dt", t.min_dt, f"the explicit viscous step limit on this grid is "
                                 f"{limit:.3g} s, below the floor: the step can never be stable; use a larger "
                                 "grid.dx or a smaller time.min_dt"))
            if not t.adaptive and t.max_dt > limit:
                problems.append(("time.max_dt", t.max_dt, f"exceeds the explicit viscous limit {limit:.3g} s of "
                                 "this grid, and time.adaptive = false keeps it: the run can never be stable; "
                                 "lower time.max_dt or set time.adaptive = true"))
        g = math.sqrt(sum(c * c for c in self.domain.gravity or [])) if self.fluids else 0.0
        if not t.adaptive and g > 0 and t.max_dt > math.sqrt(dx / g):
            problems.append(("time.max_dt", t.max_dt, f"exceeds the gravity-wave limit sqrt(dx / g) = "
                             f"{math.sqrt(dx / g):.3g} s of this grid with time.adaptive = false: the run can "
                             "never be stable; lower time.max_dt or set time.adaptive = true"))
        open_faces = [f for f in FACES
                      if getattr(getattr(self.boundaries, f, None), "type", "wall") in ("inflow", "outflow")]
        if self.numerics.particle_conservation == "enclosed" and open_faces:
            problems.append(("numerics.particle_conservation", "enclosed", "holds the liquid volume of a "
                             f"closed domain, but {', '.join(open_faces)} let fluid in or out; use \"none\""))
        if self.numerics.phi_scheme == "thinc":
            for key, value in (("time.cfl", t.cfl), ("time.gas_cfl", t.gas_cfl)):
                if value is not None and value > 0.5:
                    problems.append((key, value, "THINC keeps phi in [0, 1] only for a CFL number up to "
                                     f"0.5; lower {key} or use numerics.phi_scheme = 'cip'"))
        densities = [f.density for f in self.fluids] + ([b.body_density for b in self.bodies] if self.fluids else [])
        if len(densities) > 1 and max(densities) / min(densities) > MAX_DENSITY_RATIO:
            problems.append(("fluids", NO_VALUE, f"density ratio {max(densities) / min(densities):.3g} between the "
                             f"phases exceeds {MAX_DENSITY_RATIO:.0e}: the pressure solve is tested up to 1e4 "
                             "(water-air 830, steel-air 6500); raise the lightest density"))
        return problems

    def _fluid_problems(self) -> list[tuple[str, Any, str]]:
        """At most one fluid per phase, unique names; a case without fluids needs a body."""
        problems, seen, names = [], set(), set()
        if not self.fluids and not self.bodies:
            problems.append(("fluids", NO_VALUE, "missing: a case needs [[fluids]] (or, solid only, [[bodies]])"))
        for i, f in enumerate(self.fluids):
            if f.phase in seen:
                problems.append((f"fluids.{i}.phase", f.phase, f"a second {f.phase}: at most one fluid per phase"))
            if f.name in names:
                problems.append((f"fluids.{i}.name", f.name, "duplicate fluid name"))
            seen.add(f.phase)
            names.add(f.name)
        return problems

    def _region_problems(self) -> list[tuple[str, Any, str]]:
        """Vectors and shapes fit the dimension; the phase is defined; the region overlaps the domain."""
        d, problems, phases = self.domain.dimension, [], {f.phase for f in self.fluids}
        for i, r in enumerate(self.regions):
            at = f"regions.{i}"
            if r.phase not in phases:
                problems.append((f"{at}.phase", r.phase, f"no {r.phase} is defined in [[fluids]]"))
            if r.shape == "circle" and d != 2:
                problems.append((f"{at}.shape", r.shape, "a circle is 2D: use 'sphere' in 3D"))
            if r.shape == "sphere" and d != 3:
                problems.append((f"{at}.shape", r.shape, "a sphere is 3D: use 'circle' in 2D"))
            if r.shape == "polygon" and d != 2:
                problems.append((f"{at}.shape", r.shape, "polygons exist only in 2D"))
            for key in ("lower", "upper", "center", "point", "normal", "velocity"):
                vec = getattr(r, key)
                if vec is not None and len(vec) != d:
                    problems.append((f"{at}.{key}", vec, f"needs {d} components (domain.dimension = {d})"))
            if r.points is not None:
                if len(r.points) < 3:
                    problems.append((f"{at}.points", r.points, "a polygon needs at least 3 points"))
                if any(len(p) != 2 for p in r.points):
                    problems.append((f"{at}.points", NO_VALUE, "each polygon point needs 2 components [x, y]"))
            box_ok = r.shape == "box" and len(r.lower) == d and len(r.upper) == d
            if box_ok and any(not hi > lo for lo, hi in zip(r.lower, r.upper)):
                problems.append((f"{at}.upper", r.upper, "each coordinate must exceed lower's"))
            if r.normal is not None and not any(c != 0 for c in r.normal):
                problems.append((f"{at}.normal", r.normal, "the normal must not be zero"))
            elif not any(key.startswith(at + ".") for key, _, _ in problems):
                outside = self._region_outside(r)
                if outside:
                    problems.append((at, NO_VALUE, outside))
        return problems

    def _region_outside(self, r: RegionSpec) -> str:
        """Why a (well-formed) region fills no part of the domain, or '' when it overlaps it."""
        lo, hi, d = self.domain.lower, self.domain.upper, self.domain.dimension
        box = ", ".join(f"{AXES[k]} in [{short_float(a)}, {short_float(b)}]" for k, (a, b) in enumerate(zip(lo, hi)))
        if r.shape == "half-space":
            corners = [[(hi if (m >> k) & 1 else lo)[k] for k in range(d)] for m in range(2 ** d)]
            if min(sum((c[k] - r.point[k]) * r.normal[k] for k in range(d)) for c in corners) < 0:
                return ""
            return (f"the half-space (point = {[*r.point]}, normal = {[*r.normal]}) fills no part of the domain "
                    f"({box} m): it fills where (x - point).normal < 0; flip the normal or move the point")
        if r.shape == "box":
            low, high, where = r.lower, r.upper, f"lower = {[*r.lower]}, upper = {[*r.upper]}"
        elif r.shape in ("circle", "sphere"):
            nearest = [min(max(c, a), b) for c, a, b in zip(r.center, lo, hi)]
            if math.dist(nearest, r.center) < r.radius:
                return ""
            low = high = []
            where = f"center = {[*r.center]}, radius = {short_float(r.radius)}"
        else:
            low = [min(p[k] for p in r.points) for k in range(2)]
            high = [max(p[k] for p in r.points) for k in range(2)]
            where = "points spanning " + ", ".join(f"{AXES[k]} in [{short_float(a)}, {short_float(b)}]"
                                                   for k, (a, b) in enumerate(zip(low, high)))
        if low and all(min(b, bh) > max(a, al) for a, b, al, bh in zip(lo, hi, low, high)):
            return ""
        return (f"the {r.shape} ({where}) lies outside the domain ({box} m): a region must overlap the domain "
                "(the part outside is cut off)")

    def _boundary_problems(self) -> list[tuple[str, Any, str]]:
        """z faces only in 3D, periodic on both sides, vector lengths, tangential wall velocity."""
        d, b, problems = self.domain.dimension, self.boundaries, []
        if d == 2:
            for face in ("z_low", "z_high"):
                if getattr(b, face) is not None:
                    problems.append((f"boundaries.{face}", NO_VALUE, "z boundaries exist only in 3D "
                                                                     "(domain.dimension = 2)"))
        for axis_index, axis in enumerate(AXES[:d]):
            low, high = getattr(b, f"{axis}_low"), getattr(b, f"{axis}_high")
            if low is None or high is None:
                continue
            if (low.type == "periodic") != (high.type == "periodic"):
                one = f"{axis}_low" if low.type == "periodic" else f"{axis}_high"
                problems.append((f"boundaries.{one}.type", "periodic",
                                 f"periodic must be set on both {axis}_low and {axis}_high"))
            for side, face in (("low", low), ("high", high)):
                at = f"boundaries.{axis}_{side}"
                vec = getattr(face, "velocity", None)
                if vec is not None and len(vec) != d:
                    problems.append((f"{at}.velocity", vec, f"needs {d} components (domain.dimension = {d})"))
                elif isinstance(face, WallBoundarySpec) and vec is not None and vec[axis_index] != 0:
                    problems.append((f"{at}.velocity", vec, f"a wall moves only along itself: the {axis} "
                                                            "component must be 0"))
                table = getattr(face, "table", None)
                if table is not None and any(len(row) != d + 1 for row in table):
                    problems.append((f"{at}.table", NO_VALUE, f"each row needs {d + 1} numbers [t, "
                                                              f"{', '.join('uvw'[:d])}]"))
        return problems

    def _reference_problems(self) -> list[tuple[str, Any, str]]:
        """Each reference names a probe of the case and a data set that exists and reads as numbers."""
        problems: list[tuple[str, Any, str]] = []
        names = [p.name for p in self.probes]
        for i, r in enumerate(self.references):
            at = f"references.{i}"
            if r.x_range is not None and not r.x_range[0] < r.x_range[1]:
                problems.append((f"{at}.x_range", r.x_range, "needs low < high"))
            if r.probe not in names:
                problems.append((f"{at}.probe", r.probe, f"no such probe; the case's probes are "
                                 f"{', '.join(names) or 'none'}"))
            try:
                load_reference(r.data)
            except (OSError, ValueError) as error:
                problems.append((f"{at}.data", r.data, str(error)))
        return problems

    def _profile_problems(self) -> list[tuple[str, Any, str]]:
        """Unique names; the line exists in this dimension and crosses the domain; the data reads; fields are written."""
        d, problems, names = self.domain.dimension, [], set()
        for i, p in enumerate(self.profiles):
            at = f"profiles.{i}"
            if p.name in names:
                problems.append((f"{at}.name", p.name, "duplicate profile name"))
            names.add(p.name)
            if d == 2 and (p.axis == "z" or p.quantity == "velocity_z"):
                problems.append((f"{at}.axis" if p.axis == "z" else f"{at}.quantity",
                                 p.axis if p.axis == "z" else p.quantity, "exists only in 3D"))
            problems += self._point_problems(f"{at}.point", p.point)
            try:
                load_reference(p.data, tuple(p.columns) if p.columns else (0, 1))
            except (OSError, ValueError) as error:
                problems.append((f"{at}.data", p.data, str(error)))
            if p.quantity.startswith("velocity") and not self.fluids:
                problems.append((f"{at}.quantity", p.quantity, "needs a fluid in [[fluids]]"))
        if self.profiles and self.output.fields_interval == 0:
            problems.append(("output.fields_interval", 0.0, "[[profiles]] sample the last field output: "
                             "fields must be written (fields_interval > 0)"))
        return problems

    def _probe_problems(self) -> list[tuple[str, Any, str]]:
        """Unique names; points inside the domain with the right length; quantities that exist."""
        d, problems, names = self.domain.dimension, [], set()
        for i, p in enumerate(self.probes):
            at = f"probes.{i}"
            if p.name in names:
                problems.append((f"{at}.name", p.name, "duplicate probe name"))
            names.add(p.name)
            if p.quantity == "velocity_z" and d != 3:
                problems.append((f"{at}.quantity", p.quantity, "velocity_z exists only in 3D"))
            if (p.quantity.startswith("liquid") or p.quantity == "phi_liquid") and "liquid" not in self.phases:
                problems.append((f"{at}.quantity", p.quantity, "needs a liquid in [[fluids]]"))
            if p.point is not None:
                problems += self._point_problems(f"{at}.point", p.point)
        return problems

    def _point_problems(self, key: str, point) -> list[tuple[str, Any, str]]:
        """A point (m) with one component per dimension, inside the domain (to rounding)."""
        d, lo, hi = self.domain.dimension, self.domain.lower, self.domain.upper
        if len(point) != d:
            return [(key, point, f"needs {d} components (domain.dimension = {d})")]
        slack = [1e-9 * (b - a) for a, b in zip(lo, hi)]
        if any(not (a - s <= x <= b + s) for x, a, b, s in zip(point, lo, hi, slack)):
            box = ", ".join(f"{AXES[k]} in [{short_float(a)}, {short_float(b)}]" for k, (a, b) in enumerate(zip(lo, hi)))
            return [(key, point, f"outside the domain ({box} m)")]
        return []
