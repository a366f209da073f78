"""A coupled body: SPH particles that the fluid sees, and the law that moves them (docs/method.md sections 4, 5).

Every body, whatever its kind, is a set of SPH particles: they build phi_3 and impose
their velocity on the grid (M2, M4), and they receive the fluid load M12. The kinds differ
only in how the particles move over a fluid step (docs/method.md section 5):

* ``elastic``: the full SPH solid (M7-M11), sub-stepped inside the fluid step by
  :meth:`SPHSolid.advance` (the sub-step count M comes from the two stable time steps);
  the fluid load is the particles' external force. Its rigid part (best-fit translation
  and rotation) is extracted for reporting and as the body frame of the strain gauges.
* ``rigid``: Newton-Euler with quaternions (:class:`RigidBody`), each DOF free, fixed or
  prescribed; the net fluid force and moment about the centre of gravity drive it, and the
  particles follow the body frame exactly.
* ``prescribed``: a rigid body whose every DOF follows a given motion (a forced entry at
  constant speed, a wave-maker flap); the fluid load is still measured.

Forces are reported on the body: ``fluid_force`` (sum of M12, pressure only, N; N/m in 2D)
with its moment about the centre of gravity, and ``total_force`` = fluid + gravity + contact (+
the force that holds the constrained DOFs of a rigid or prescribed body).

Contact (:mod:`hydroelastic.solid.contact`): a body with a ``contact`` law touches the ``walls``
given to it and, through :func:`.contact.advance_bodies`, the other bodies. An elastic body
evaluates its walls in every SPH sub-step; a rigid one is sub-stepped at the contact's stable step
while any particle is within reach of a wall or another body (kick-drift-kick with the contact's
half kicks around the Newton-Euler step under the fluid load), and takes one step of the fluid's
dt as before otherwise. A prescribed body pushes what it touches and is not pushed back.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..backend import FLOAT
from ..rigid import quaternion as quat
from ..rigid.body import RigidBody, resultant
from ..rigid.kinematics import rigid_fit
from ..solid.contact import ContactLaw, Wall, WallContact, contact_dt
from ..solid.contact import reach as contact_reach
from ..solid.kernels import SUPPORT
from ..solid.neighbours import NeighbourList
from ..solid.particles import ParticleSet
from ..solid.sph_solid import SPHSolid
from ..solid.strain import StrainGauges
from .fsi import pressure_forces

KINDS = ("elastic", "rigid", "prescribed")


@dataclass
class Body:
    """One coupled body: its particles, its kind's integrator, its gauges and the load of the last fluid step."""

    name: str
    kind: str
    particles: ParticleSet
    smoothing_length: float                 # h (m) of the body's SPH kernel (support 2h)
    solid: SPHSolid | None = None           # elastic bodies
    rigid: RigidBody | None = None          # rigid and prescribed bodies
    gauges: StrainGauges | None = None
    gauge_names: list[str] = field(default_factory=list)
    m12_form: str = "corrected"
    surface_points: np.ndarray | None = None     # (P, d) m, pressure probes on the surface, initial configuration
    surface_names: list[str] = field(default_factory=list)
    marker_points: np.ndarray | None = None      # (K, d) m, points whose position is reported, initial configuration
    marker_names: list[str] = field(default_factory=list)
    applied_forces: np.ndarray | None = None     # (N, d) N: given loads, added to the fluid's each step
    fluid_forces: np.ndarray | None = None  # (N, d) N: m_a F_fsi of the last fluid step
    substeps: int = 0                       # sub-steps taken in the last fluid step
    contact: ContactLaw | None = None       # how its particles touch walls and other bodies (None: they do not)
    walls: list[Wall] = field(default_factory=list)  # the planes it can touch
    pair_force: np.ndarray | None = None    # (N, d) N: other bodies' contact on the particles, this sub-step
    largest_pair_overlap: float = 0.0       # m: the largest overlap with another body's particles so far
    _internal_change: np.ndarray | None = None  # (N, d) m/s: velocity change by the body's own forces, last step
    _last_dt: float = 0.0                   # s: that step

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown body kind {self.kind!r}; known: {KINDS}")
        if self.kind == "elastic" and self.solid is None:
            raise ValueError("an elastic body needs its SPHSolid")
        if self.kind != "elastic" and self.rigid is None:
            raise ValueError(f"a {self.kind} body needs its RigidBody")
        d = self.particles.dimension
        if self.fluid_forces is None:
            self.fluid_forces = np.zeros((self.particles.n, d), dtype=FLOAT)
        if self.rigid is not None:
            # the particles' body-frame coordinates, fixed for a rigid body
            self._body_points = self.rigid.to_body(self.particles.positions)
            self._neighbours = NeighbourList(SUPPORT * self.smoothing_length, 0.3 * self.smoothing_length)
        self._gravity = (np.asarray(self.solid.gravity, dtype=FLOAT) if self.solid is not None
                         else np.asarray(self.rigid.gravity[:d], dtype=FLOAT))
        self._walls = None
        self._contact_force = np.zeros((self.particles.n, d), dtype=FLOAT)  # rigid: N, the last contact forces
        self._contact_load = None        # their (force, moment about r_g), found once per sub-step
        self._step_load = None           # rigid: the fluid load (force, moment) held over the fluid step
        if self.contact is not None:
            p = self.particles
            self._walls = WallContact(self.walls, self.contact, p.mass, p.reference_volumes, p.spacing,
                                      rigid=self.kind != "elastic")
            if self.solid is not None:
                self.solid.walls = self._walls
        # each surface probe and each marker rides with its nearest particle, at its initial offset from it
        self._probe_particle, self._probe_offset = self._riding(self.surface_points)
        self._marker_particle, self._marker_offset = self._riding(self.marker_points)

    def _riding(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(nearest particle (K,), offset from it (K, d) m) of points (K, d) m of the initial configuration."""
        if points is None:
            return np.zeros(0, dtype=np.int64), np.zeros((0, self.particles.dimension))
        X = self.particles.reference_positions
        pts = np.atleast_2d(np.asarray(points, dtype=FLOAT))
        nearest = np.array([int(np.argmin(np.sum((X - q) ** 2, axis=1))) for q in pts], dtype=np.int64)
        return nearest, pts - X[nearest]

    # --- what the grid sees ------------------------------------------------------------------
    @property
    def dimension(self) -> int:
        """2 or 3."""
        return self.particles.dimension

    def volumes(self) -> np.ndarray:
        """Current particle volumes m / rho (m^d)."""
        return self.particles.volumes()

    @property
    def mass(self) -> float:
        """Total mass (kg; kg/m in 2D)."""
        return float(np.sum(self.particles.mass))

    def free_components(self) -> np.ndarray | None:
        """(N, d) 1.0 where a particle's velocity component moves with the forces, 0.0 where it is held or given.

        Elastic: all but the clamped components; rigid: the free translations; prescribed: None.
        """
        if self.kind == "prescribed":
            return None
        if self.solid is not None:
            return (~self.particles.fixed).astype(FLOAT)
        kinds = self.rigid.dof_kinds()
        free = np.array([kinds[axis] == "free" for axis in "xyz"[:self.dimension]], dtype=FLOAT)
        return np.broadcast_to(free, self.particles.positions.shape).copy()

    def predicted_velocities(self, dt: float) -> np.ndarray:
        """Particle velocities (m/s) the grid sees before the pressure solve: u + (dt / dt_last) du_internal.

        du_internal is what the elastic body's own forces (stress, artificial viscosity and stress,
        applied loads; not gravity or the fluid load, which the grid's increment carries) changed
        its velocity by over the last fluid step dt_last, sub-steps and all. Rigid and prescribed
        bodies, and an elastic one before its first step, give u. The last step's change rather
        than dt times the current acceleration: that one carries the through-wall modes the
        sub-steps resolve and the fluid step does not (measured: it halved the water's added mass
        on a thin ring instead of completing it).
        """
        v = self.particles.velocities
        if self.solid is None or self._internal_change is None or self._last_dt <= 0.0 or dt <= 0.0:
            return v
        return v + (dt / self._last_dt) * self._internal_change

    def neighbours(self) -> tuple[np.ndarray, np.ndarray]:
        """CSR neighbour pairs within the kernel support at the current positions."""
        if self.solid is not None:
            self.solid.neighbours.update(self.particles.positions)
            return self.solid.neighbours.offsets, self.solid.neighbours.indices
        self._neighbours.update(self.particles.positions)
        return self._neighbours.offsets, self._neighbours.indices

    # --- the load ----------------------------------------------------------------------------
    def set_fluid_load(self, pressures: np.ndarray) -> None:
        """M12 from the grid pressure P_b (Pa) at the particles: the force on each particle for the next advance."""
        p = self.particles
        self.fluid_forces = pressure_forces(p.positions, p.volumes(), pressures, self.neighbours(),
                                            self.smoothing_length, self.m12_form)
        if self.solid is not None:
            total = self.fluid_forces if self.applied_forces is None else self.fluid_forces + self.applied_forces
            # the accelerations of the last sub-step stay valid: only the external part changes
            if self.solid._forces_current:
                self.solid.acceleration += (total - p.external_force) / p.mass[:, None]
            p.external_force[...] = total

    @property
    def centre_of_gravity(self) -> np.ndarray:
        """Centre of gravity r_g (m), shape (d,)."""
        if self.rigid is not None:
            return self.rigid.position
        return self.particles.centre_of_mass()

    def fluid_force(self) -> tuple[np.ndarray, float | np.ndarray]:
        """Net fluid (pressure) force (N; N/m in 2D) and its moment about r_g (N m; scalar in 2D)."""
        return resultant(self.particles.positions, self.fluid_forces, self.centre_of_gravity)

    def contact_forces(self) -> np.ndarray:
        """(N, d) N: the contact forces on the particles at the last evaluation (walls and other bodies)."""
        return self.solid.contact_force if self.solid is not None else self._contact_force

    def total_force(self) -> np.ndarray:
        """Fluid + gravity + contact (+ the constraint force of a rigid body's held DOFs), N (N/m in 2D)."""
        total = self.fluid_force()[0] + self.mass * self._gravity + self.contact_forces().sum(axis=0)
        if self.rigid is not None:
            total = total + self.rigid.constraint_force
        return total

    def contact_overlap(self) -> float:
        """The largest overlap (m) of a particle with a wall at the last evaluation (0: not touching)."""
        return float(np.max(self._walls.overlap)) if self._walls is not None and self.particles.n else 0.0

    def contact_summary(self) -> dict:
        """The largest overlaps of the run so far, with the walls and with other bodies, in spacings."""
        s = self.particles.spacing
        wall = self._walls.largest if self._walls is not None else 0.0
        return {"wall_overlap_max_spacings": wall / s, "body_overlap_max_spacings": self.largest_pair_overlap / s}

    # --- motion over one fluid step --------------------------------------------------------------
    def stable_dt(self, dt: float = 0.0, boxes=()) -> float:
        """The body's own stable step (s): the SPH sub-step of an elastic body; a rigid one's contact sub-step.

        An elastic body's is the smaller of its SPH sub-step and, near a wall or with ``boxes`` (others it may
        touch), its contact's (:meth:`SPHSolid.contact_stable_dt`). A rigid body's resolves its stiffest
        contact in CONTACT_STEPS steps a period (:func:`.contact_dt`) over the fluid step dt (s), omega from
        :func:`rigid_contact_omega` on the springs of the particles that may touch within dt: those within
        reach of a wall (k), or inside one of ``boxes``, other bodies' (lower, upper, largest spring k_o)
        grown by their reach (k k_o / (k + k_o)). Infinite where none may touch, and for a prescribed body.
        """
        if self.solid is not None:
            return min(self.solid.stable_dt(), self.solid.contact_stable_dt(dt, bool(boxes)))
        if self.kind != "rigid" or self._walls is None:
            return float("inf")
        p = self.particles
        k = self._walls.stiffness
        spring = np.where(self._walls.distances(p.positions) < self.reach(dt), k, 0.0)
        for low, high, other in boxes:
            inside = np.all((p.positions >= low) & (p.positions <= high), axis=1)
            spring[inside] += k[inside] * other / (k[inside] + other)
        if not spring.any():
            return float("inf")
        return contact_dt(rigid_contact_omega(self.rigid, p.positions[spring > 0], spring[spring > 0]))

    def reach(self, dt: float) -> float:
        """How near (m) a surface must come to be touched within dt (s) (:func:`.contact.reach`)."""
        return contact_reach(self.particles.velocities, dt, self.particles.spacing)

    def near_wall(self, dt: float) -> bool:
        """Whether a particle may touch one of the body's walls within dt (s)."""
        return self._walls is not None and self._walls.near(self.particles.positions, self.reach(dt))

    def advance(self, dt: float) -> int:
        """Move the body over the fluid step dt (s) under the current fluid load; returns the sub-steps taken."""
        self.start_step()
        if self.solid is not None:
            substeps = self.solid.advance(dt)
        elif self.kind == "rigid" and self.near_wall(dt):
            substeps = max(1, math.ceil(dt / self.stable_dt(dt) * (1.0 - 1e-12)))
            for _ in range(substeps):
                self.begin_substep(dt / substeps)
                self.end_substep(dt / substeps)
        else:
            force, torque = self.fluid_force()
            # away from every wall: the last sub-step's contact force, taken here, was zero
            self.rigid.step(dt, force, torque)
            self._follow_rigid()
            self._contact_force[:] = 0.0
            self._contact_load = None
            substeps = 1
        self.finish_step(dt, substeps)
        return substeps

    # --- the fluid step in sub-steps, for bodies in contact (:func:`.contact.advance_bodies`) ----
    def start_step(self) -> None:
        """Before the sub-steps of a fluid step: remember the velocities (for the internal change), and the load."""
        self._start = self.particles.velocities.copy() if self.solid is not None else None
        # a rigid body's fluid load (force, moment about r_g) is held over the fluid step
        self._step_load = self.fluid_force() if self.solid is None else None

    def begin_substep(self, h: float) -> None:
        """First half of a sub-step of h (s): to the new positions (then the contact between bodies is found)."""
        if self.solid is not None:
            self.solid.begin_step(h)
            return
        force, torque = self._step_load
        if self.kind == "rigid":
            if self._contact_load is None:
                self._contact_load = resultant(self.particles.positions, self._contact_force, self.rigid.position)
            self.rigid.kick(0.5 * h, *self._contact_load)
        self.rigid.step(h, force, torque)
        self._follow_rigid()

    def end_substep(self, h: float) -> None:
        """Second half of a sub-step: the contact forces at the new positions (walls, ``pair_force``), the half kick."""
        if self.solid is not None:
            self.solid.pair_force = self.pair_force
            self.solid.end_step(h)
            return
        if self.kind != "rigid":
            return
        f = self._contact_force
        f[:] = 0.0
        p = self.particles
        if self._walls is not None:
            self._walls.add_forces(p.positions, p.velocities, h, f)
        if self.pair_force is not None:
            f += self.pair_force
        self._contact_load = resultant(p.positions, f, self.rigid.position)
        self.rigid.kick(0.5 * h, *self._contact_load)
        self._follow_rigid(positions=False)

    def finish_step(self, dt: float, substeps: int) -> None:
        """After the sub-steps: the clocks, and the elastic body's internal velocity change over dt (s)."""
        self.substeps = int(substeps)
        self.pair_force = None
        if self.solid is None:
            return
        # the last pair forces live on in the accelerations the next sub-step's first kick takes
        self.solid.pair_force = None
        p = self.particles
        # the load and gravity are constant over the sub-steps: the rest is the body's own
        outside = self.solid.gravity
        if self.fluid_forces is not None:
            outside = outside + self.fluid_forces / p.mass[:, None]
        self._internal_change = (p.velocities - self._start - dt * outside) * (~p.fixed)
        self._last_dt = float(dt)

    def _follow_rigid(self, positions: bool = True) -> None:
        # the particles at r_g + R p with velocities v + w x R p: RigidBody.to_inertial and point_velocities
        # by the rotation matrix, once for all particles (the same to round-off, several times faster per
        # contact sub-step than rotating by the quaternion); after a kick only the velocities change
        r = self.rigid
        d = self.dimension
        rotation = quat.to_matrix(r.orientation)
        arm = self._body_points @ rotation[:d, :d].T
        if positions:
            self.particles.positions[...] = arm + r.position
        w = rotation @ r.angular_velocity_body
        v = self.particles.velocities
        v[...] = r.velocity
        if d == 2:
            v[:, 0] -= w[2] * arm[:, 1]
            v[:, 1] += w[2] * arm[:, 0]
        else:
            v += np.column_stack([w[1] * arm[:, 2] - w[2] * arm[:, 1], w[2] * arm[:, 0] - w[0] * arm[:, 2],
                                  w[0] * arm[:, 1] - w[1] * arm[:, 0]])

    # --- reporting ---------------------------------------------------------------------------
    def surface_probe_positions(self) -> np.ndarray:
        """Current positions (P, d) m of the surface pressure probes: their particle plus the rotated offset."""
        return self._ridden(self._probe_particle, self._probe_offset)

    def marker_positions(self) -> np.ndarray:
        """Current positions (K, d) m of the markers: their particle plus the rotated offset."""
        return self._ridden(self._marker_particle, self._marker_offset)

    def _ridden(self, particle: np.ndarray, offset: np.ndarray) -> np.ndarray:
        # where points riding on particles are now: the particle, and the offset turned with the body
        p = self.particles
        if len(particle) == 0:
            return np.zeros((0, self.dimension))
        if not offset.any():
            return p.positions[particle].copy()
        if self.rigid is not None:
            rotation = self.rigid.rotation_matrix
        else:
            rotation = rigid_fit(p.mass, p.reference_positions, p.positions).rotation
        return p.positions[particle] + offset @ rotation.T

    def motion(self) -> dict[str, float]:
        """Rigid part of the motion: r_g (m), its velocity (m/s) and attitude (rad), by DOF name."""
        d = self.dimension
        if self.rigid is not None:
            x, v = self.rigid.position, self.rigid.velocity
            angles = [self.rigid.dof_values()[2]] if d == 2 else list(self.rigid.attitude)
        else:
            p = self.particles
            fit = rigid_fit(p.mass, p.reference_positions, p.positions)
            x = fit.centre
            v = (p.mass @ p.velocities) / np.sum(p.mass)
            if d == 2:
                angles = [fit.angle]
            else:
                angles = list(quat.to_euler_zyx(fit.quaternion))
        out = {axis: float(x[i]) for i, axis in enumerate("xyz"[:d])}
        out.update({f"v{axis}": float(v[i]) for i, axis in enumerate("xyz"[:d])})
        names = ["angle"] if d == 2 else ["roll", "pitch", "yaw"]
        out.update({n: float(a) for n, a in zip(names, angles)})
        return out

    def strains(self) -> np.ndarray:
        """Gauge readings (G,) (dimensionless), body-frame small strain along each gauge's direction."""
        if self.gauges is None or self.solid is None:
            return np.zeros(len(self.gauge_names))
        return self.gauges.read(self.solid.strain())

    def series_columns(self) -> list[str]:
        """series.csv column names: motion, forces (fluid, total, contact), moment, largest wall overlap, sub-steps,
        surface pressures, marker positions (<marker>_x, ...), gauges."""
        d = self.dimension
        axes = "xyz"[:d]
        cols = list(self.motion().keys())
        cols += [f"f{a}" for a in axes] + [f"f{a}_total" for a in axes] + [f"fc{a}" for a in axes]
        cols += ["mz"] if d == 2 else ["mx", "my", "mz"]
        cols += ["contact_overlap"]
        cols += ["substeps"] + list(self.surface_names)
        cols += [f"{m}_{a}" for m in self.marker_names for a in axes]
        return [f"{self.name}.{c}" for c in cols] + [f"{g}.strain" for g in self.gauge_names]

    def series_values(self, pressure_at=None) -> list[float]:
        """The values of :meth:`series_columns`, SI units (m, m/s, rad, N or N/m, N m, m, 1, Pa).

        ``pressure_at`` maps points (P, d) m to the grid pressure there (Pa), for the surface probes.
        """
        values = list(self.motion().values())
        force, moment = self.fluid_force()
        values += [float(f) for f in force] + [float(f) for f in self.total_force()]
        values += [float(f) for f in self.contact_forces().sum(axis=0)]
        values += [float(moment)] if self.dimension == 2 else [float(m) for m in moment]
        values += [self.contact_overlap()]
        values += [float(self.substeps)]
        if self.surface_names:
            values += [float(v) for v in pressure_at(self.surface_probe_positions())]
        values += [float(v) for v in self.marker_positions().reshape(-1)]
        return values + [float(s) for s in self.strains()]

    # --- checkpoints -------------------------------------------------------------------------
    _PARTICLE_ARRAYS = ("positions", "velocities", "mass", "density", "deviatoric_stress", "plastic_strain",
                        "failed", "external_force")

    def checkpoint_state(self) -> dict:
        """Everything the body's next step depends on (arrays in SI units)."""
        p = self.particles
        state = {name: getattr(p, name) for name in self._PARTICLE_ARRAYS}
        state["fluid_forces"] = self.fluid_forces
        state["substeps"] = np.int64(self.substeps)
        state["contact_force"] = self._contact_force
        state["largest_overlap"] = np.array([self._walls.largest if self._walls is not None else 0.0,
                                             self.largest_pair_overlap])
        if self._internal_change is not None:
            state["internal_change"] = self._internal_change
            state["last_dt"] = float(self._last_dt)
        if self.solid is not None:
            s = self.solid
            # every array the solid keeps (stresses, rates, bonds...) and its clock: a restart is bitwise
            solid = {f"array_{k}": v for k, v in vars(s).items() if isinstance(v, np.ndarray)}
            solid.update(time=float(s.time), step_count=int(s.step_count), forces_current=int(s._forces_current))
            if s._reference_neighbours is not None:
                solid["reference_offsets"], solid["reference_indices"] = s._reference_neighbours
            solid["neighbours"] = _neighbour_state(s.neighbours)
            state["solid"] = solid
        else:
            state["neighbours"] = _neighbour_state(self._neighbours)
        if self.rigid is not None:
            r = self.rigid
            state["rigid"] = {"json": json.dumps({k: (v.tolist() if isinstance(v, np.ndarray) else v)
                                                  for k, v in _rigid_state(r).items()})}
        return state

    def restore_state(self, state: dict) -> None:
        """Set the body to a state from :meth:`checkpoint_state`, bit for bit."""
        p = self.particles
        for name in self._PARTICLE_ARRAYS:
            getattr(p, name)[...] = np.asarray(state[name]).reshape(getattr(p, name).shape)
        self.fluid_forces = np.array(state["fluid_forces"]).reshape(p.n, p.dimension)
        self.substeps = int(state["substeps"])
        if "contact_force" in state:
            self._contact_force = np.array(state["contact_force"]).reshape(p.n, p.dimension)
            self._contact_load = None
        if "largest_overlap" in state:
            wall, self.largest_pair_overlap = (float(v) for v in np.asarray(state["largest_overlap"]).reshape(2))
            if self._walls is not None:
                self._walls.largest = wall
        if "internal_change" in state:
            self._internal_change = np.array(state["internal_change"]).reshape(p.n, p.dimension)
            self._last_dt = float(state["last_dt"])
        if self.solid is not None:
            s, saved = self.solid, state["solid"]
            s.time, s.step_count = float(saved["time"]), int(saved["step_count"])
            s._forces_current = bool(int(saved["forces_current"]))
            for key, value in saved.items():
                if key.startswith("array_"):
                    current = getattr(s, key[len("array_"):])
                    dtype = current.dtype if isinstance(current, np.ndarray) else None
                    setattr(s, key[len("array_"):], np.array(value, dtype=dtype).reshape(np.shape(value)))
            if "reference_offsets" in saved:
                s._reference_neighbours = (np.array(saved["reference_offsets"]), np.array(saved["reference_indices"]))
            _set_neighbour_state(s.neighbours, saved["neighbours"])
        else:
            _set_neighbour_state(self._neighbours, state["neighbours"])
        if self.rigid is not None:
            _set_rigid_state(self.rigid, json.loads(state["rigid"]["json"]))


def rigid_contact_omega(rigid: RigidBody, points: np.ndarray, springs: np.ndarray) -> float:
    """The highest frequency (rad/s) of a rigid body on springs ``springs`` (N/m) at ``points`` (m), an upper bound.

    Each spring taken as acting in every direction (which only stiffens it), the body's stiffness about
    r_g is K = sum_a k_a [[I, -[r_a]x^T], [[r_a]x, |r_a|^2 I - r_a r_a^T]] (2D: the in-plane translations
    and the rotation about z), and omega^2 the largest eigenvalue of M^-1 K with M = diag(m I, I_g):
    the sub-step of its contact, found once per fluid step from the 3 x 3 (2D) or 6 x 6 matrix.
    """
    r = np.asarray(points, dtype=float) - rigid.position
    k = np.asarray(springs, dtype=float)
    if r.shape[1] == 2:
        stiffness = np.array([[k.sum(), 0.0, -np.sum(k * r[:, 1])],
                              [0.0, k.sum(), np.sum(k * r[:, 0])],
                              [-np.sum(k * r[:, 1]), np.sum(k * r[:, 0]), np.sum(k * (r ** 2).sum(axis=1))]])
        mass = np.diag([rigid.mass, rigid.mass, float(rigid.inertia)])
    else:
        cross = np.zeros((len(r), 3, 3))
        cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -r[:, 2], r[:, 1], -r[:, 0]
        cross -= cross.transpose(0, 2, 1)
        stiffness = np.zeros((6, 6))
        stiffness[:3, :3] = k.sum() * np.eye(3)
        stiffness[:3, 3:] = -np.einsum("a,aij->ij", k, cross)
        stiffness[3:, :3] = stiffness[:3, 3:].T
        stiffness[3:, 3:] = np.einsum("a,aki,akj->ij", k, cross, cross)
        rotation = rigid.rotation_matrix
        mass = np.zeros((6, 6))
        mass[:3, :3] = rigid.mass * np.eye(3)
        mass[3:, 3:] = rotation @ rigid.inertia @ rotation.T
    from scipy.linalg import eigh
    return float(np.sqrt(max(eigh(stiffness, mass, eigvals_only=True)[-1], 0.0)))


def _neighbour_state(neighbours: NeighbourList) -> dict:
    """The neighbour list as built (its order sets the order of every SPH sum: bitwise restarts need it)."""
    state = {"offsets": neighbours.offsets, "indices": neighbours.indices, "builds": int(neighbours.builds)}
    if neighbours._built_at is not None:
        state["built_at"] = neighbours._built_at
    return state


def _set_neighbour_state(neighbours: NeighbourList, state: dict) -> None:
    neighbours.offsets = np.array(state["offsets"], dtype=np.int64)
    neighbours.indices = np.array(state["indices"], dtype=np.int64)
    neighbours.builds = int(state["builds"])
    neighbours._built_at = np.array(state["built_at"]) if "built_at" in state else None


_RIGID_FIELDS = ("_x", "_v", "_q", "_wb", "_q_principal", "_pi_principal", "time", "constraint_force")


def _rigid_state(body: RigidBody) -> dict:
    """The integrator state of a RigidBody (floats and lists; exact through JSON's repr of floats)."""
    state = {name: np.asarray(getattr(body, name)) if isinstance(getattr(body, name), np.ndarray)
             else getattr(body, name) for name in _RIGID_FIELDS}
    if not body._free_rotation:
        state["_euler"] = body._euler
        state["_euler_rate"] = body._euler_rate
    return state


def _set_rigid_state(body: RigidBody, state: dict) -> None:
    for name, value in state.items():
        current = getattr(body, name)
        if isinstance(current, np.ndarray):
            current[...] = np.asarray(value, dtype=float).reshape(current.shape)
        else:
            setattr(body, name, float(value))
