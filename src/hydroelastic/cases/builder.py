"""Turn a validated case (``config.schema.Case``) into a Model with its initial fields and probes."""
from __future__ import annotations

import dataclasses

import numpy as np

from ..config.waves import DEFAULT_RAMP_PERIODS
from ..fluid.phases import PhaseProperties
from ..grid.boundary import BoundaryConditions, Inflow, Outflow, Periodic, Wall
from ..grid.staggered import CENTRE, FACES, StaggeredGrid
from ..io.probes import Probe
from ..model import Model, Numerics

#: sub-samples per axis used to turn a shape into cell volume fractions
SUBSAMPLES = {2: 6, 3: 3}


def region_indicator(region, x, y, z, dimension: int) -> np.ndarray:
    """Boolean mask of the points (m) inside a case region's shape."""
    pts = (x, y, z)[:dimension]
    shape = region.shape
    if shape == "box":
        inside = np.ones(x.shape, dtype=bool)
        for a in range(dimension):
            inside &= (pts[a] >= region.lower[a]) & (pts[a] <= region.upper[a])
        return inside
    if shape in ("circle", "sphere"):
        r2 = sum((pts[a] - region.center[a]) ** 2 for a in range(dimension))
        return r2 <= region.radius ** 2
    if shape == "half-space":
        s = sum((pts[a] - region.point[a]) * region.normal[a] for a in range(dimension))
        return s < 0
    if shape == "polygon":
        from matplotlib.path import Path
        path = Path(np.asarray(region.points, dtype=float))
        flat = np.column_stack([x.ravel(), y.ravel()])
        return path.contains_points(flat).reshape(x.shape)
    raise ValueError(f"unknown region shape {shape!r}")


def volume_fraction(grid: StaggeredGrid, region) -> np.ndarray:
    """Fraction (0..1) of each interior cell inside the region, by sub-sampling the cell."""
    ns = SUBSAMPLES[grid.dimension]
    xc, yc, zc = grid.mesh(CENTRE)
    frac = np.zeros(xc.shape)
    offsets = (np.arange(ns) + 0.5) / ns - 0.5
    oz = offsets if grid.dimension == 3 else [0.0]
    h = grid.spacing
    for ox in offsets:
        for oy in offsets:
            for o3 in oz:
                frac += region_indicator(region, xc + ox * h[0], yc + oy * h[1], zc + o3 * h[2], grid.dimension)
    return frac / (ns * ns * len(oz))


def _inflow_velocity(spec, dimension):
    """A function t -> (u, v, w) (m/s) from an inflow's constant velocity with ramp, or its table."""
    if spec.table:
        tab = np.asarray(spec.table, dtype=float)

        def vel(t):
            return tuple(float(np.interp(t, tab[:, 0], tab[:, 1 + c])) if c < dimension else 0.0 for c in range(3))
        return vel
    base = tuple(spec.velocity) + (0.0,) * (3 - len(spec.velocity))
    ramp = spec.ramp_time

    def vel(t):
        f = 1.0 if ramp <= 0 else min(t / ramp, 1.0)
        return tuple(f * b for b in base)
    return vel


def boundary_conditions(case) -> BoundaryConditions:
    """The six boundary-condition objects of a case (unset faces: free-slip walls)."""
    faces = []
    for axis in "xyz":
        row = []
        for side in ("low", "high"):
            spec = getattr(case.boundaries, f"{axis}_{side}", None)
            if spec is None or axis == "z" and case.domain.dimension == 2:
                row.append(Wall(slip=True))
            elif spec.type == "wall":
                vel = tuple(spec.velocity or ()) + (0.0,) * (3 - len(spec.velocity or ()))
                row.append(Wall(slip=spec.slip, velocity=vel))
            elif spec.type == "inflow":
                row.append(Inflow(velocity=_inflow_velocity(spec, case.domain.dimension)))
            elif spec.type == "outflow":
                row.append(Outflow(pressure=spec.pressure, absorb_liquid=spec.absorb_liquid))
            else:
                row.append(Periodic())
        faces.append(tuple(row))
    return BoundaryConditions(tuple(faces))


def build_grid(case) -> StaggeredGrid:
    """The staggered grid of a case: cells from the domain lengths over each axis' cell size."""
    d = case.domain.dimension
    return StaggeredGrid(case.cells[:d], case.spacing, tuple(case.domain.lower), dimension=d)


#: Model settings that no case key sets: Simulation derives them (solid_threads from numerics.threads and
#: the bodies' particle count)
DERIVED_NUMERICS = ("solid_threads",)


def model_numerics(spec) -> Numerics:
    """The Model's numerical settings from a case's validated ``[numerics]`` table, key for key.

    The schema (``config.schema.NumericsSpec``) is the one source of every setting and its default;
    each Model setting but :data:`DERIVED_NUMERICS` takes the case key of its name.
    """
    return Numerics(**{f.name: getattr(spec, f.name) for f in dataclasses.fields(Numerics)
                       if f.name not in DERIVED_NUMERICS})


def build_model(case) -> Model:
    """A Model initialised from a case: phases, regions painted in order, initial velocities, halos."""
    grid = build_grid(case)
    fluids = {f.phase: f for f in case.fluids}
    liquid = fluids.get("liquid")
    gas = fluids.get("gas")
    if not fluids:
        # a solid-only case: the grid only shows phi_3; no fluid is solved (Model.fluid = False)
        gas = liquid = None
        liquid_props = PhaseProperties(1.0, 0.0)
    elif liquid is None:
        liquid_props = PhaseProperties(gas.density, gas.viscosity)
    else:
        liquid_props = PhaseProperties(liquid.density, liquid.viscosity)
    gas_props = PhaseProperties(gas.density, gas.viscosity, gas.sound_speed) if gas else liquid_props
    numerics = model_numerics(case.numerics)
    model = Model(grid, boundary_conditions(case), gas_props, liquid_props, gravity=case.domain.gravity,
                  numerics=numerics)
    model.fluid = bool(fluids)
    interior = grid.interior()
    phi = np.full(grid.cells, 0.0 if gas is not None else 1.0)
    if case.waves is not None:
        phi = still_water(grid, case.waves.depth)
        model.velocity[0][...] = case.waves.current  # the current everywhere, in the gas too
    for region in case.regions:
        frac = volume_fraction(grid, region)
        target = 1.0 if region.phase == "liquid" else 0.0
        phi = phi * (1.0 - frac) + target * frac
        if region.velocity is not None:
            for c in range(grid.dimension):
                xf = grid.mesh(FACES[c])
                inside = region_indicator(region, *xf, grid.dimension)
                view = model.velocity[c][grid.interior(FACES[c])]
                view[inside] = region.velocity[c]
    if liquid is None:
        phi[:] = 0.0
    model.phi_liquid[interior] = phi
    from .bodies import build_bodies
    for body in build_bodies(case):
        model.add_body(body)
    if case.waves is not None:
        model.waves = wave_zones(case, model)
    model.initialise()
    return model


def still_water(grid: StaggeredGrid, depth: float) -> np.ndarray:
    """Liquid fraction (1) of the interior cells below the still-water level, ``depth`` (m) above the floor."""
    from ..waves.relaxation import wet_fraction
    vertical = grid.dimension - 1
    return wet_fraction(depth, grid.mesh(CENTRE)[vertical] - grid.origin[vertical], grid.spacing[vertical])


def wave_zones(case, model: Model):
    """A wave tank's relaxation zones from its ``[waves]`` table: generation at x_low, absorption at x_high."""
    from ..waves.relaxation import WaveZones, Zone
    spec, grid = case.waves, model.grid
    d = grid.dimension
    wave = spec.make(-case.domain.gravity[d - 1])
    lo, hi = case.domain.lower[0], case.domain.upper[0]
    zones = [Zone("generation", lo, lo + spec.generation_length * wave.length, "low"),
             Zone("absorption", hi - spec.absorption_length * wave.length, hi, "high")]
    ramp_time = spec.ramp_time if spec.ramp_time is not None else DEFAULT_RAMP_PERIODS * wave.absolute_period
    ranges = [model.bcs.normal_face_range(grid, c) for c in range(d)]
    return WaveZones(grid, wave, case.domain.lower[d - 1] + spec.depth, zones, ramp_time, ranges)


def build_probes(case) -> list[Probe]:
    """The case's probes as Probe objects, in case-file order."""
    return [Probe(p.name, p.quantity, None if p.point is None else tuple(p.point)) for p in case.probes]
