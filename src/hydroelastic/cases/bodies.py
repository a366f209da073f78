"""Turn a case's ``[[bodies]]`` tables into coupled bodies (:class:`hydroelastic.coupling.bodies.Body`)."""
from __future__ import annotations

import math

import numpy as np

from ..coupling.bodies import Body
from ..rigid.body import Prescribed, RigidBody
from ..solid import shapes
from ..solid.contact import RIGID_CONTACT_SPEED, ContactLaw, box_walls
from ..solid.materials import MATERIALS, FailureCriterion, Material
from ..solid.particles import ParticleSet
from ..solid.sph_solid import SPHSolid
from ..solid.strain import StrainGauges, ring_gauges


def body_material(spec) -> Material:
    """The Material of a body spec: a registered name or a material table (SI units)."""
    m = spec.material
    if isinstance(m, str):
        return MATERIALS[m]
    failure = FailureCriterion(m.failure, m.failure_threshold) if m.failure else None
    return Material(m.density, m.youngs_modulus, m.poisson_ratio, yield_stress=m.yield_stress,
                    hardening_modulus=m.hardening_modulus, failure=failure)


def body_particles(spec) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, d) m and volumes (N,) m^d of the particles filling a body's shape at its spacing."""
    s = spec.spacing
    if spec.shape == "box":
        return shapes.box(spec.lower, spec.upper, s)
    if spec.shape == "circle":
        return shapes.circle(spec.center, spec.radius, s)
    if spec.shape == "sphere":
        return shapes.sphere(spec.center, spec.radius, s)
    if spec.shape == "annulus":
        return shapes.annulus(spec.center, spec.inner_radius, spec.outer_radius, s)
    if spec.shape == "polygon":
        return shapes.polygon(spec.points, s)
    if spec.shape == "stl":
        if not hasattr(shapes, "stl"):
            raise ValueError("STL bodies need solid.shapes.stl, which this build lacks")
        return shapes.stl(spec.path, s)
    raise ValueError(f"unknown body shape {spec.shape!r}")


def _initial_velocities(spec, positions: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Uniform velocity plus a rigid rotation about the centre of gravity (m/s), shape (N, d)."""
    d = positions.shape[1]
    v = np.zeros_like(positions)
    if spec.velocity is not None:
        v += np.asarray(spec.velocity, dtype=float)
    w = spec.angular_velocity
    if w is not None:
        arm = positions - centre
        if d == 2:
            v += float(w) * np.column_stack([-arm[:, 1], arm[:, 0]])
        else:
            v += np.cross(np.asarray(w, dtype=float), arm)
    return v


def _prescribed_dofs(spec, start: np.ndarray, d: int) -> dict:
    """Every DOF of a prescribed body: constant velocity and rotation rate from its start (m, rad)."""
    vel = list(spec.velocity) if spec.velocity is not None else [0.0] * d
    dofs = {}
    for k, axis in enumerate("xyz"[:d]):
        dofs[axis] = Prescribed.constant_rate(start[k], vel[k])
    w = spec.angular_velocity
    rates = [float(w or 0.0)] if d == 2 else list(w or [0.0, 0.0, 0.0])
    names = ["angle"] if d == 2 else ["roll", "pitch", "yaw"]
    for name, rate in zip(names, rates):
        dofs[name] = Prescribed.constant_rate(0.0, rate)
    return dofs


def _in_box(points: np.ndarray, lower, upper) -> np.ndarray:
    """(N,) bool: points (N, d) m inside the box [lower, upper] (m)."""
    return np.all((points >= np.asarray(lower)) & (points <= np.asarray(upper)), axis=1)


def surface_probe_points(spec) -> tuple[np.ndarray | None, list[str]]:
    """Initial positions (P, d) m and column names of a body's surface pressure probes."""
    sp = spec.surface_probes
    if sp is None:
        return None, []
    if sp.points is not None:
        pts = np.asarray(sp.points, dtype=float)
    else:
        theta = math.radians(sp.start_angle) + 2.0 * math.pi * np.arange(sp.count) / sp.count
        from ..solid.kernels import SUPPORT
        offset = sp.offset if sp.offset is not None else SUPPORT * spec.smoothing_ratio * spec.spacing
        pts = np.asarray(spec.center, dtype=float) + (sp.radius + offset) * np.column_stack([np.cos(theta),
                                                                                             np.sin(theta)])
    return pts, [f"{sp.prefix}{k + 1}" for k in range(len(pts))]


def _constant_rate(motion, name: str, centre: np.ndarray, angular_velocity) -> Prescribed:
    """A DOF moving at motion.velocity (m/s or rad/s) from its starting value (r_g, or angle 0)."""
    start = centre["xyz".index(name)] if name in ("x", "y", "z") else 0.0
    return Prescribed.constant_rate(start, motion.velocity)


def contact_law(spec) -> ContactLaw:
    """The body's ContactLaw: its [bodies.contact] keys, the modulus by default its Young's modulus (elastic)
    or rho RIGID_CONTACT_SPEED^2 (rigid, prescribed)."""
    c = spec.contact
    modulus = c.modulus
    if modulus is None:
        modulus = (body_material(spec).youngs_modulus if spec.kind == "elastic"
                   else spec.body_density * RIGID_CONTACT_SPEED ** 2)
    return ContactLaw(modulus, c.friction, c.restitution)


def contact_walls(case) -> list:
    """The domain faces bodies touch: those of type 'wall' (free-slip or no-slip); open and periodic faces not."""
    d = case.domain.dimension
    faces = [f"{a}_{side}" for a in "xyz"[:d] for side in ("low", "high")
             if getattr(case.boundaries, f"{a}_{side}") is None or getattr(case.boundaries, f"{a}_{side}").type == "wall"]
    return box_walls(case.domain.lower, case.domain.upper, faces)


def build_body(spec, gravity, walls=()) -> Body:
    """One coupled Body from a validated ``[[bodies]]`` table; gravity (d,) m/s^2; ``walls`` it can touch."""
    positions, volumes = body_particles(spec)
    d = positions.shape[1]
    density = spec.body_density
    particles = ParticleSet.from_positions(positions, volumes, density, spec.spacing)
    centre = particles.centre_of_mass()
    particles.velocities[...] = _initial_velocities(spec, positions, centre)
    h = spec.smoothing_ratio * spec.spacing
    g = np.asarray(gravity, dtype=float)
    if spec.kind == "elastic":
        held_velocity = np.zeros_like(particles.velocities)
        for clamp in spec.clamps:
            inside = _in_box(particles.reference_positions, clamp.lower, clamp.upper)
            axes = None if clamp.axes is None else ["xyz".index(a) for a in clamp.axes]
            particles.clamp(inside, axes)
            if clamp.velocity is not None:
                held_velocity[inside] = np.asarray(clamp.velocity, dtype=float)
            particles.velocities[inside] = held_velocity[inside]
        applied = np.zeros_like(particles.velocities)
        for load in spec.loads:
            inside = _in_box(particles.reference_positions, load.lower, load.upper)
            if inside.any():
                share = particles.mass[inside] / np.sum(particles.mass[inside])
                applied[inside] += share[:, None] * np.asarray(load.force, dtype=float)
        particles.external_force[...] = applied
        solid = SPHSolid(particles, body_material(spec), smoothing_ratio=spec.smoothing_ratio,
                         alpha=spec.artificial_viscosity, beta=spec.artificial_viscosity,
                         artificial_stress=spec.artificial_stress, gravity=g, cfl=spec.cfl,
                         hourglass=spec.hourglass,
                         prescribed_velocity=(lambda t, v=held_velocity: v) if spec.clamps else None)
        gauges, names = None, []
        if spec.ring_gauges is not None:
            rg = spec.ring_gauges
            gauges = ring_gauges(particles, spec.center, rg.radius, rg.count, math.radians(rg.start_angle))
            names = [f"{rg.prefix}{k + 1}" for k in range(rg.count)]
        if spec.gauges:
            points = [gs.point for gs in spec.gauges]
            directions = [gs.direction for gs in spec.gauges]
            extra = StrainGauges(particles, points, directions)
            if gauges is None:
                gauges = extra
            else:
                gauges = StrainGauges(particles, np.vstack([gauges.points, extra.points]),
                                      np.vstack([gauges.directions, extra.directions]))
            names += [gs.name for gs in spec.gauges]
        points, probe_names = surface_probe_points(spec)
        return Body(spec.name, "elastic", particles, h, solid=solid, gauges=gauges, gauge_names=names,
                    surface_points=points, surface_names=probe_names, applied_forces=applied,
                    contact=contact_law(spec), walls=list(walls), **_markers(spec))
    w = spec.angular_velocity
    kwargs = dict(velocity=particles.momentum() / np.sum(particles.mass),
                  angular_velocity=(float(w) if d == 2 else np.asarray(w, dtype=float)) if w is not None else None,
                  gravity=g)
    if spec.kind == "rigid":
        kwargs["dofs"] = {name: _constant_rate(value, name, centre, w) if not isinstance(value, str) else value
                          for name, value in spec.dofs.items()}
    else:
        kwargs["dofs"] = _prescribed_dofs(spec, centre, d)
    rigid = RigidBody.from_particles(particles.mass, particles.positions, **kwargs)
    points, probe_names = surface_probe_points(spec)
    return Body(spec.name, spec.kind, particles, h, rigid=rigid, surface_points=points, surface_names=probe_names,
                contact=contact_law(spec), walls=list(walls) if spec.kind == "rigid" else [], **_markers(spec))


def _markers(spec) -> dict:
    """The Body keywords of a body's markers: their points (K, d) m and names."""
    if not spec.markers:
        return {}
    return {"marker_points": np.array([m.point for m in spec.markers], dtype=float),
            "marker_names": [m.name for m in spec.markers]}


def build_bodies(case) -> list[Body]:
    """Every body of a case, in case-file order, touching the case's walls and each other."""
    walls = contact_walls(case)
    return [build_body(spec, case.domain.gravity, walls) for spec in case.bodies]
