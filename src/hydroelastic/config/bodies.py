"""Typed ``[[bodies]]`` tables of a case file: the solid bodies, their material, motion and gauges (SI units).

A body is a shape filled with SPH particles at ``spacing`` (docs/method.md sections 4 and 5). Its
``kind`` says how it moves: ``elastic`` (the SPH solid, M7-M11), ``rigid`` (Newton-Euler with
each DOF free or fixed) or ``prescribed`` (a given constant velocity and rotation rate). The
cross-checks against the domain (vector lengths, inside the walls) run in
:func:`body_problems`, called by ``Case``'s validator.
"""
from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import model_validator

from .common import AXES, NO_VALUE, CaseProblems, SpecModel, short_float, spec_field

BODY_SHAPE_KEYS = {"box": ("lower", "upper"), "circle": ("center", "radius"), "sphere": ("center", "radius"),
                   "annulus": ("center", "inner_radius", "outer_radius"), "polygon": ("points",), "stl": ("path",)}
BODY_GEOMETRY_KEYS = ("lower", "upper", "center", "radius", "inner_radius", "outer_radius", "points", "path")
MATERIAL_NAMES = ("pvc", "gms-rubber", "mild-steel")
DOF_NAMES = {2: ("x", "y", "angle"), 3: ("x", "y", "z", "roll", "pitch", "yaw")}
#: particles a body may hold (memory and run time guard)
MAX_BODY_PARTICLES = 5_000_000


class MaterialSpec(SpecModel):
    """An isotropic elastic(-plastic) material (docs/method.md M9-M11)."""

    density: float = spec_field(unit="kg/m^3", doc="density", gt=0)
    youngs_modulus: float = spec_field(unit="Pa", doc="Young's modulus E", gt=0)
    poisson_ratio: float = spec_field(unit="1", doc="Poisson's ratio nu", gt=-1, lt=0.5)
    yield_stress: float | None = spec_field(None, unit="Pa", doc="von Mises yield stress; none: elastic", gt=0)
    hardening_modulus: float = spec_field(0.0, unit="Pa", doc="linear isotropic hardening modulus H", ge=0)
    failure: Literal["max-principal-strain", "plastic-strain"] | None = spec_field(
        None, unit="", doc="failure criterion: particles past it lose their stress")
    failure_threshold: float | None = spec_field(None, unit="1", doc="strain at which the failure criterion trips",
                                             gt=0)

    @model_validator(mode="after")
    def _check(self) -> MaterialSpec:
        """A failure criterion comes with its threshold."""
        if (self.failure is None) != (self.failure_threshold is None):
            raise CaseProblems([("failure_threshold", self.failure_threshold,
                                 "failure and failure_threshold go together")])
        return self


class GaugeSpec(SpecModel):
    """A strain gauge: the body-frame small strain along a direction at the particle nearest a point."""

    name: str = spec_field(unit="", doc="column prefix: series.csv gets <name>.strain", pattern=r"^[A-Za-z0-9_-]+$",
                       max_length=64)
    point: list[float] = spec_field(unit="m", doc="where, in the initial configuration")
    direction: list[float] = spec_field(unit="1", doc="the measured direction (normalised)")


class RingGaugesSpec(SpecModel):
    """Hoop-strain gauges equally spaced on a circle about the body's centre (2D rings)."""

    prefix: str = spec_field("gauge", unit="", doc="gauge names are <prefix>1 ... <prefix>N",
                         pattern=r"^[A-Za-z0-9_-]+$", max_length=60)
    count: int = spec_field(unit="1", doc="number of gauges", ge=1, le=360)
    radius: float = spec_field(unit="m", doc="radius of the gauge circle (e.g. the inner face)", gt=0)
    start_angle: float = spec_field(-90.0, unit="deg", doc="angle of the first gauge from +x (-90: the lowest point)")


class MarkerSpec(SpecModel):
    """A point on a body whose position series.csv reports: <body>.<name>_x, _y (, _z) in m (a gate's tip)."""

    name: str = spec_field(unit="", doc="column prefix: <body>.<name>_x ...", pattern=r"^[A-Za-z][A-Za-z0-9-]*$",
                           max_length=60)
    point: list[float] = spec_field(unit="m", doc="where, in the initial configuration (it rides with the nearest "
                                                  "particle)")


class SurfaceProbesSpec(SpecModel):
    """Pressure probes that ride on a body's surface (slamming pressure): columns <prefix>1 ... <prefix>N (Pa)."""

    prefix: str = spec_field("p", unit="", doc="probe names are <body>.<prefix>1 ... <body>.<prefix>N",
                         pattern=r"^[A-Za-z0-9_-]+$", max_length=60)
    points: list[list[float]] | None = spec_field(None, unit="m", doc="probe points in the initial configuration")
    count: int | None = spec_field(None, unit="1", doc="or: this many points equally spaced on a circle about the "
                                                   "body's centre (2D)", ge=1, le=360)
    radius: float | None = spec_field(None, unit="m", doc="radius of that circle (e.g. the outer face)", gt=0)
    start_angle: float = spec_field(-90.0, unit="deg", doc="angle of the first point from +x (-90: the lowest)")
    offset: float | None = spec_field(None, unit="m", doc="circle probes read the pressure this far outside the "
                                  "radius; default the kernel reach 2h (closer in, the grid pressure is the one "
                                  "that moves the body itself)", ge=0)

    @model_validator(mode="after")
    def _check(self) -> SurfaceProbesSpec:
        """Either points, or count with radius."""
        if (self.points is None) == (self.count is None) or (self.count is None) != (self.radius is None):
            raise CaseProblems([("", NO_VALUE, "give either points, or count and radius")])
        return self


class DofMotionSpec(SpecModel):
    """A DOF prescribed at a constant rate from where it starts (a towed ship's surge, a forced entry)."""

    velocity: float = spec_field(unit="m/s or rad/s", doc="the DOF's constant rate")


class ClampSpec(SpecModel):
    """Particles whose initial position lies in a box are held: fixed, or moved at a constant velocity."""

    lower: list[float] = spec_field(unit="m", doc="lower corner of the box")
    upper: list[float] = spec_field(unit="m", doc="upper corner of the box")
    velocity: list[float] | None = spec_field(None, unit="m/s", doc="their prescribed velocity; none: held fixed")
    axes: list[Literal["x", "y", "z"]] | None = spec_field(None, unit="", doc="only these velocity components are "
                                                                          "held (e.g. a frictionless grip); "
                                                                          "default all")


class LoadSpec(SpecModel):
    """A force applied to the particles whose initial position lies in a box, shared by their mass."""

    lower: list[float] = spec_field(unit="m", doc="lower corner of the box")
    upper: list[float] = spec_field(unit="m", doc="upper corner of the box")
    force: list[float] = spec_field(unit="N", doc="total force on those particles (2D: N per metre of depth)")


#: hydroelastic.solid.contact's DEFAULT_RESTITUTION and MIN_RESTITUTION (exp(-2), critical damping), written out
#: here so that reading a case loads no solver (the solid package compiles kernels); tests/test_contact.py holds
#: them equal
DEFAULT_RESTITUTION = 0.5
MIN_RESTITUTION = math.exp(-2.0)


class ContactSpec(SpecModel):
    """How a body touches the tank's walls and the other bodies (hydroelastic.solid.contact): a penalty with damping."""

    friction: float = spec_field(0.0, unit="1", doc="Coulomb friction coefficient mu (0: frictionless); between two "
                                                "bodies the smaller of the two acts", ge=0, le=10)
    restitution: float = spec_field(DEFAULT_RESTITUTION, unit="1",
                                    doc="coefficient of restitution of one particle's contact (1: no damping; "
                                        "exp(-2) = 0.1353: critical damping, the least); a rigid body rebounds "
                                        "with it, an elastic body's rebound also depends on its vibration; "
                                        "between two bodies the smaller acts", ge=MIN_RESTITUTION, le=1)
    modulus: float | None = spec_field(None, unit="Pa", doc="contact modulus E_c of the penalty spring; default: the "
                                                        "Young's modulus of an elastic body, rho (100 m/s)^2 for a "
                                                        "rigid one", gt=0)


class BodySpec(SpecModel):
    """A solid body: shape, particles, material, kind of motion, initial velocity, gauges."""

    name: str = spec_field(unit="", doc="body name; series.csv columns <name>.x, <name>.fy, ...",
                       pattern=r"^[A-Za-z][A-Za-z0-9_-]*$", max_length=64)
    kind: Literal["elastic", "rigid", "prescribed"] = spec_field(
        unit="", doc="elastic: SPH solid; rigid: Newton-Euler, DOFs free or fixed; prescribed: given motion")
    shape: Literal["box", "circle", "sphere", "annulus", "polygon", "stl"] = spec_field(unit="", doc="kind of shape")
    lower: list[float] | None = spec_field(None, unit="m", doc="box: lower corner")
    upper: list[float] | None = spec_field(None, unit="m", doc="box: upper corner")
    center: list[float] | None = spec_field(None, unit="m", doc="circle, sphere, annulus: centre")
    radius: float | None = spec_field(None, unit="m", doc="circle or sphere: radius", gt=0)
    inner_radius: float | None = spec_field(None, unit="m", doc="annulus (2D ring): inner radius", gt=0)
    outer_radius: float | None = spec_field(None, unit="m", doc="annulus: outer radius", gt=0)
    points: list[list[float]] | None = spec_field(None, unit="m", doc="polygon (2D): vertices [[x, y], ...], >= 3")
    path: str | None = spec_field(None, unit="", doc="stl (3D): path of a closed surface mesh, relative to the "
                                                 "working directory")
    spacing: float = spec_field(unit="m", doc="particle spacing; at most 2 grid.dx (its smallest on box cells), typically 0.5-1 dx", gt=0)
    smoothing_ratio: float = spec_field(1.3, unit="1", doc="SPH smoothing length h / spacing", ge=1.0, le=2.0)
    material: Literal["pvc", "gms-rubber", "mild-steel"] | MaterialSpec | None = spec_field(
        None, unit="", doc="a registered material name or a [bodies.material] table; elastic bodies need one")
    density: float | None = spec_field(None, unit="kg/m^3", doc="rigid or prescribed bodies without a material: "
                                                            "their density", gt=0)
    velocity: list[float] | None = spec_field(None, unit="m/s", doc="initial velocity of every particle (prescribed: "
                                                                "the constant velocity of the motion)")
    angular_velocity: float | list[float] | None = spec_field(
        None, unit="rad/s", doc="initial rigid rotation rate about the centre of gravity (2D: a number; 3D: a "
                                "vector); prescribed: the constant rate")
    dofs: dict[str, Literal["free", "fixed"] | DofMotionSpec] = spec_field(
        default_factory=dict, unit="", doc="rigid bodies, per DOF (2D: x, y, angle; 3D: x, y, z, roll, pitch, "
                                           "yaw): 'free' (default), 'fixed', or { velocity = rate } prescribed")
    gauges: list[GaugeSpec] = spec_field(default_factory=list, unit="", doc="strain gauges (elastic bodies)")
    ring_gauges: RingGaugesSpec | None = spec_field(None, unit="", doc="hoop-strain gauges on a circle (elastic rings)")
    surface_probes: SurfaceProbesSpec | None = spec_field(None, unit="", doc="pressure probes riding on the body's "
                                                                     "surface")
    markers: list[MarkerSpec] = spec_field(default_factory=list, unit="", doc="points whose position series.csv "
                                                                      "reports (m)")
    clamps: list[ClampSpec] = spec_field(default_factory=list, unit="", doc="elastic bodies: particle regions held fixed "
                                                                    "or moved at a given velocity")
    loads: list[LoadSpec] = spec_field(default_factory=list, unit="", doc="elastic bodies: constant forces on particle "
                                                                  "regions")
    artificial_viscosity: float = spec_field(1.0, unit="1", doc="Monaghan's alpha (beta = alpha)", ge=0, le=10)
    artificial_stress: float = spec_field(0.0, unit="1", doc="Monaghan's artificial-stress eps (0: off; 0.3 typical)",
                                      ge=0, le=1)
    hourglass: float = spec_field(10.0, unit="1", doc="hourglass-control coefficient alpha_hg (0: off)", ge=0, le=100)
    cfl: float = spec_field(0.5, unit="1", doc="solid sub-step factor on h / (c_p + |v|)", gt=0, le=1)
    contact: ContactSpec = spec_field(default_factory=ContactSpec, unit="",
                                      doc="contact with the walls (faces of type 'wall') and the other bodies")

    @model_validator(mode="after")
    def _check(self) -> BodySpec:
        """The keys the shape needs are given, others are not; kind-specific keys match the kind."""
        needed, problems = BODY_SHAPE_KEYS[self.shape], []
        for key in BODY_GEOMETRY_KEYS:
            value = getattr(self, key)
            if key in needed and value is None:
                problems.append((key, NO_VALUE, f"missing: shape '{self.shape}' needs {', '.join(needed)}"))
            elif key not in needed and value is not None:
                problems.append((key, value, f"not used by shape '{self.shape}' (it takes {', '.join(needed)})"))
        if self.shape == "annulus" and self.inner_radius and self.outer_radius \
                and not self.outer_radius > self.inner_radius:
            problems.append(("outer_radius", self.outer_radius,
                             f"must exceed inner_radius = {short_float(self.inner_radius)} m"))
        if self.kind == "elastic" and self.material is None:
            problems.append(("material", NO_VALUE, "missing: an elastic body needs a material"))
        if self.material is None and self.density is None:
            problems.append(("density", NO_VALUE, "missing: give the body a material or a density"))
        if self.material is not None and self.density is not None:
            problems.append(("density", self.density, "the material already sets the density: give one of them"))
        if self.dofs and self.kind != "rigid":
            problems.append(("dofs", self.dofs, f"only rigid bodies have free or fixed DOFs (this one is {self.kind})"))
        if (self.clamps or self.loads) and self.kind != "elastic":
            problems.append(("clamps", NO_VALUE, "clamps and loads act on an elastic body's particles; a rigid "
                                                 "body takes dofs"))
        if (self.gauges or self.ring_gauges) and self.kind != "elastic":
            problems.append(("gauges", NO_VALUE, "strain gauges need an elastic body"))
        if problems:
            raise CaseProblems(problems)
        return self

    @property
    def body_density(self) -> float:
        """The body's density (kg/m^3), from its material or its own key."""
        if self.material is None:
            return float(self.density)
        if isinstance(self.material, str):
            from ..solid.materials import MATERIALS
            return MATERIALS[self.material].density
        return self.material.density

    def bounds(self) -> tuple[list[float], list[float]] | None:
        """Axis-aligned bounding box (lower, upper) of the shape (m), or None for an STL (read at build)."""
        if self.shape == "box":
            return list(self.lower), list(self.upper)
        if self.shape in ("circle", "sphere", "annulus"):
            r = self.radius if self.radius is not None else self.outer_radius
            return [c - r for c in self.center], [c + r for c in self.center]
        if self.shape == "polygon":
            return ([min(p[k] for p in self.points) for k in range(2)],
                    [max(p[k] for p in self.points) for k in range(2)])
        return None

    def volume(self) -> float | None:
        """The shape's volume (m^d), or None where it is not known before the build (polygon, STL)."""
        if self.shape == "box":
            return math.prod(b - a for a, b in zip(self.lower, self.upper))
        if self.shape == "circle":
            return math.pi * self.radius ** 2
        if self.shape == "sphere":
            return 4.0 / 3.0 * math.pi * self.radius ** 3
        if self.shape == "annulus":
            return math.pi * (self.outer_radius ** 2 - self.inner_radius ** 2)
        return None


def _stl_bounds(path: str) -> tuple[tuple[list[float], list[float]] | None, str]:
    """(bounding box (lower, upper) m, '') of a closed STL surface, or (None, why it cannot be a body)."""
    import struct
    from pathlib import Path

    from ..solid.mesh import check_closed, read_stl, weld
    if not Path(path).is_file():
        return None, "STL file not found (paths are relative to the working directory)"
    try:
        vertices, faces = weld(read_stl(path))
        check_closed(faces)
    except (OSError, ValueError, struct.error) as exc:  # struct.error: a truncated binary STL
        return None, f"not a closed surface mesh: {exc}"
    return (vertices.min(axis=0).tolist(), vertices.max(axis=0).tolist()), ""


def body_problems(bodies: list[BodySpec], dimension: int, lower: list[float], upper: list[float],
                  dx: float, isotropic: bool = True) -> list[tuple[str, Any, str]]:
    """Cross-checks of the bodies against the domain: dimension, inside the walls, spacing, unique names.

    ``dx``: the smallest cell side (m); ``isotropic``: whether the cells are cubes (only the
    message says which). The particle spacing is bounded by 2 h_min, not 2 h_max: the grid
    couples a body through a kernel as wide in cells along every axis as on cubes of side
    h_min (``coupling.grid_transfer.kernel_stretch``), so along the finest axis the body is
    seen exactly as on such cubes, and that is the axis on which too coarse a particle lattice
    shows first; 2 h_max would let a body through that the same grid of cubes h_min refuses.
    """
    problems, names = [], set()
    d = dimension
    for i, b in enumerate(bodies):
        at = f"bodies.{i}"
        if b.name in names:
            problems.append((f"{at}.name", b.name, "duplicate body name"))
        names.add(b.name)
        if b.shape in ("circle", "annulus", "polygon") and d != 2:
            problems.append((f"{at}.shape", b.shape, f"a {b.shape} is 2D: use 'sphere', 'box' or 'stl' in 3D"))
        if b.shape in ("sphere", "stl") and d != 3:
            problems.append((f"{at}.shape", b.shape, f"a {b.shape} is 3D: use 'circle', 'annulus', 'box' or "
                                                     "'polygon' in 2D"))
        for key in ("lower", "upper", "center", "velocity"):
            vec = getattr(b, key)
            if vec is not None and len(vec) != d:
                problems.append((f"{at}.{key}", vec, f"needs {d} components (domain.dimension = {d})"))
        if b.points is not None and (len(b.points) < 3 or any(len(p) != 2 for p in b.points)):
            problems.append((f"{at}.points", NO_VALUE, "a polygon needs at least 3 points of 2 components [x, y]"))
        w = b.angular_velocity
        if w is not None and (d == 2) != (not isinstance(w, list)):
            problems.append((f"{at}.angular_velocity", w, "a number in 2D, a 3-vector in 3D"))
        elif isinstance(w, list) and len(w) != 3:
            problems.append((f"{at}.angular_velocity", w, "needs 3 components"))
        unknown = set(b.dofs) - set(DOF_NAMES[d])
        if unknown:
            problems.append((f"{at}.dofs", sorted(unknown), f"unknown DOF; a {d}D body has {', '.join(DOF_NAMES[d])}"))
        for k, g in enumerate(b.gauges):
            for key in ("point", "direction"):
                if len(getattr(g, key)) != d:
                    problems.append((f"{at}.gauges.{k}.{key}", getattr(g, key), f"needs {d} components"))
            if not any(c != 0 for c in g.direction):
                problems.append((f"{at}.gauges.{k}.direction", g.direction, "the direction must not be zero"))
        seen = set()
        for k, m in enumerate(b.markers):
            if len(m.point) != d:
                problems.append((f"{at}.markers.{k}.point", m.point, f"needs {d} components"))
            if m.name in seen:
                problems.append((f"{at}.markers.{k}.name", m.name, "duplicate marker name on this body"))
            seen.add(m.name)
        for kind, items in (("clamps", b.clamps), ("loads", b.loads)):
            for k, c in enumerate(items):
                for key in ("lower", "upper", "velocity", "force"):
                    vec = getattr(c, key, None)
                    if vec is not None and len(vec) != d:
                        problems.append((f"{at}.{kind}.{k}.{key}", vec, f"needs {d} components"))
        sp = b.surface_probes
        if sp is not None and sp.points is not None and any(len(p) != d for p in sp.points):
            problems.append((f"{at}.surface_probes.points", NO_VALUE, f"each point needs {d} components"))
        if sp is not None and sp.count is not None and d != 2:
            problems.append((f"{at}.surface_probes", NO_VALUE, "count and radius place probes on a circle: 2D "
                                                               "only; give points in 3D"))
        if b.ring_gauges is not None and d != 2:
            problems.append((f"{at}.ring_gauges", NO_VALUE, "ring gauges exist only in 2D"))
        if b.spacing > 2.0 * dx:
            size = "grid.dx" if isotropic else "grid.dx (its smallest)"
            problems.append((f"{at}.spacing", b.spacing, f"coarser than 2 {size} = {short_float(2 * dx)} m: the grid "
                                                         "would see through the body; use spacing <= dx"))
        try:
            volume = b.volume()
            count = None if volume is None else volume / b.spacing ** d
        except OverflowError:
            problems.append((at, NO_VALUE, f"body '{b.name}': its size or spacing is too large to compute with"))
            continue
        if count is not None and not math.isfinite(count):
            problems.append((at, NO_VALUE, f"body '{b.name}': its size or spacing is too large to compute with"))
            continue
        if count is not None and count > MAX_BODY_PARTICLES:
            problems.append((f"{at}.spacing", b.spacing, f"gives about {count:.3g} particles, "
                                                         f"more than {MAX_BODY_PARTICLES}: use a larger spacing"))
        if any(key.startswith(at + ".") for key, _, _ in problems):
            continue
        box = b.bounds()
        if b.shape == "stl" and b.path is not None:
            box, why = _stl_bounds(b.path)
            if why:
                problems.append((f"{at}.path", b.path, why))
                continue
        if box is not None:
            low, high = box
            for k in range(d):
                # a surface on a wall is allowed (a gate's sill, an obstacle on the floor: its particles lie
                # half a spacing inside); beyond it, not
                slack = 1e-9 * max(1.0, abs(upper[k] - lower[k]))
                if low[k] < lower[k] - slack or high[k] > upper[k] + slack:
                    problems.append((at, NO_VALUE, f"body '{b.name}' reaches {AXES[k]} in [{short_float(low[k])}, "
                                                   f"{short_float(high[k])}] m, outside the domain "
                                                   f"({AXES[k]} in [{short_float(lower[k])}, {short_float(upper[k])}] m): move it "
                                                   "inside"))
                    break
    return problems
