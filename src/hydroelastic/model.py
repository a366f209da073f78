"""One time step of the coupled scheme, phase by phase, as docs/method.md section 2 lists them.

``Model.step(dt)`` reads like the method: advect (C-CUP part 1, CIP), the
free-surface particles' correction (M2), phi_3 from the bodies' SPH particles
(M2), the phases (M1), the non-advection phase (viscosity, LES, gravity), the
no-slip blend of the bodies' velocity (M4), the pressure equation M5 and the
projection, the bodies' load (M12) and motion over the step (SPH sub-steps or
Newton-Euler), then Yabe's update of the carried CIP gradients. A case without
fluids runs only the bodies (:meth:`Model.plan_phases`); a Model given a
``prescribed_flow`` (kinematic mode) only carries phi, and its particles, in that flow.
"""
from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field

import numpy as np

from . import model_state
from .backend import set_threads
from .coupling.contact import advance_bodies
from .coupling.grid_transfer import (fluid_pressure_at_points, impose_solid_velocity, pressure_at_points,
                                     solid_fraction)
from .fluid import cip, time_step
from .fluid.momentum_transport import consistent_velocity
from .fluid.phases import PhaseProperties, compressibility, mixture_properties, near_bodies
from .fluid.poisson import make_solver
from .fluid.pressure import ProjectionInfo, project, subtract_pressure_gradient
from .fluid.viscosity import add_smagorinsky_viscosity, add_viscous_acceleration
from .grid.boundary import BoundaryConditions, absorb_liquid, absorbs_liquid, fill_scalar_halos, fill_velocity_halos
from .grid.staggered import CENTRE, FACES, StaggeredGrid
from .numerics import FSI_PRESSURES, MOMENTUM_TRANSPORTS, Numerics, make_phi_scheme
from .operators.staggered_ops import velocity_faces_to_location

#: Stand-in properties of the solid phase until the SPH solid fills phi_solid.
_NO_SOLID = PhaseProperties(density=1000.0, viscosity=0.0)


@dataclass(frozen=True)
class Phase:
    """One phase of a step: ``Model.<method>(**inputs, **options)``, its result kept as ``output``.

    ``inputs`` name the values the step's phases hand each other, each passed as the keyword of
    that name: ``dt`` (s) and every earlier phase's ``output``. ``options`` are fixed keyword
    arguments. The phase's wall time adds to ``Model.phase_seconds[clock]`` (the names
    ``summary.json`` reports). The method's docstring states the phase's postcondition.
    """

    method: str
    clock: str
    inputs: tuple[str, ...] = ()
    output: str | None = None
    options: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        """The method with its options, as the docs write the phase: ``impose_solid_velocity(after=True)``."""
        if not self.options:
            return self.method
        return f"{self.method}({', '.join(f'{k}={v!r}' for k, v in self.options.items())})"


@dataclass
class StepReport:
    """Diagnostics of the last step: the pressure solve and the time step used (s)."""

    dt: float = 0.0
    projection: ProjectionInfo | None = None
    substeps: int = 0  # solid sub-steps M inside this fluid step (largest over the bodies)
    particle_volume: float = 0.0  # net volume (m^d) the particles' correction M2 changed phi by


class Model:
    """The state of the multiphase fluid on a staggered grid and the C-CUP step that advances it."""

    def __init__(self, grid: StaggeredGrid, bcs: BoundaryConditions, gas: PhaseProperties,
                 liquid: PhaseProperties, gravity=(0.0, 0.0, 0.0), numerics: Numerics | None = None,
                 solid: PhaseProperties = _NO_SOLID):
        bcs.validate(grid.dimension)
        self.grid, self.bcs = grid, bcs
        self.gas, self.liquid, self.solid = gas, liquid, solid
        self.gravity = tuple(float(x) for x in gravity) + (0.0,) * (3 - len(gravity))
        self.numerics = numerics or Numerics()
        if self.numerics.fsi_pressure not in FSI_PRESSURES:
            raise ValueError(f"unknown fsi_pressure {self.numerics.fsi_pressure!r}; known: {FSI_PRESSURES}")
        if self.numerics.momentum_transport not in MOMENTUM_TRANSPORTS:
            raise ValueError(f"unknown momentum_transport {self.numerics.momentum_transport!r}; "
                             f"known: {MOMENTUM_TRANSPORTS}")
        self.phi_scheme = make_phi_scheme(self.numerics)  # cip.ClippedCIP or thinc.THINC
        self.solver = make_solver(self.numerics.poisson)
        self.time = 0.0
        self.step_count = 0
        #: liquid volume (m^3, m^2 per metre in 2D) taken out at absorbing open faces (Outflow absorb_liquid)
        self.liquid_absorbed = 0.0
        #: a wave tank's relaxation zones (waves.relaxation.WaveZones; None: none), and the liquid volume
        #: (m^3, m^2 per metre in 2D) their blend has added so far
        self.waves = None
        self.liquid_relaxed = 0.0
        self.velocity = [grid.zeros(f) for f in FACES]
        self.velocity_gradient = [np.zeros((3,) + grid.shape(f)) for f in FACES]
        self.phi_liquid = grid.zeros()
        self.phi_liquid_gradient = np.zeros((3,) + grid.shape())
        self.phi_solid = grid.zeros()
        self.phi_gas = grid.zeros()
        self.pressure = grid.zeros()
        self.density = grid.zeros()
        self.viscosity = grid.zeros()
        self.report = StepReport()
        self.particles = None  # FreeSurfaceParticles once initialise() seeded them
        self.bodies: list = []  # coupling.bodies.Body, added before initialise()
        self.solid_density = grid.zeros()  # rho_3 (kg/m^3) of the bodies' particles where phi_3 > 0
        self.phase_seconds: dict[str, float] = {}  # wall seconds spent in each phase of step(), summed
        self.fluid = True  # False: a solid-only case, the bodies move in vacuum and no fluid is solved
        #: kinematic mode (None: off): a callable (step, dt, at) -> the face velocities [u, v, w] (m/s, whole
        #: storage arrays, halos included) at t = (step + at) dt of a run of fixed steps dt from t = 0; the
        #: step then only carries phi (and the particles) in it: no momentum, pressure or bodies. Set
        #: before the first step. (Asked by step number: the reference drivers' times, not a sum of steps.)
        self.prescribed_flow = None
        #: the form of M2 the particles' correction takes (interface.correct_liquid_fraction's ``method``):
        #: "distance"; the study-only "kernel" (verification/interface.py) has no case key
        self.correction_method = "distance"
        self._advecting = [[grid.zeros(f) for _ in range(3)] for f in FACES + (CENTRE,)]
        self._phases: tuple[Phase, ...] | None = None  # plan_phases(), at the first step

    # --- set-up ------------------------------------------------------------------------------
    def initialise(self) -> None:
        """Make the state consistent after the fields were set: properties, halos, CIP gradients."""
        self._phases = None  # the particles seeded below, the bodies added before: planned at the first step
        if self.bodies:
            self.update_solid_fraction()
            # a body displaces the liquid its particles cover: the phases must not overlap at the start
            np.minimum(self.phi_liquid, 1.0 - self.phi_solid, out=self.phi_liquid)
        self.update_phases()
        self.fill_halos()
        g = self.grid
        self._reset_velocity_gradients()
        lo, hi = g.bounds()
        self.phi_liquid_gradient[:] = cip.central_gradient(self.phi_liquid, g.spacing, lo, hi, g.sz)
        self.fill_halos()
        self.initial_pressure()
        self.initial_body_flow()
        if self.numerics.free_surface_particles:
            from .interface import FreeSurfaceParticles
            n = self.numerics
            self.particles = FreeSurfaceParticles.seed(g, self.phi_liquid, band=n.particle_band,
                                                       per_cell=n.particles_per_cell, seed=n.seed,
                                                       refill_depth=n.particle_refill_depth)

    def add_body(self, body) -> None:
        """Couple a body (:class:`hydroelastic.coupling.bodies.Body`) to the fluid; before :meth:`initialise`."""
        if body.dimension != self.grid.dimension:
            raise ValueError(f"body {body.name!r} is {body.dimension}D but the grid is {self.grid.dimension}D")
        if any(b.name == body.name for b in self.bodies):
            raise ValueError(f"a second body named {body.name!r}")
        self.bodies.append(body)

    def initial_pressure(self) -> None:
        """Start from the pressure (Pa) that balances gravity, so a compressible gas starts at rest too.

        Projects the velocity change that one unit of time of gravity would cause from rest,
        with the gas taken as incompressible; the velocity itself is left untouched.
        """
        g = self.grid
        if not any(self.gravity) or not self.fluid:
            return
        trial = [g.zeros(f) for f in FACES]
        for c in range(g.dimension):
            lo, hi = self._update_range(c)
            trial[c][tuple(slice(lo[d], hi[d]) for d in range(3))] = self.gravity[c]
        project(g, self.bcs, trial, self.density, self.pressure, 1.0, self.solver, kappa=None,
                rtol=min(self.numerics.poisson_rtol, 1e-10), maxiter=self.numerics.poisson_maxiter,
                gauge_weight=self.phi_gas)
        fill_scalar_halos(g, self.bcs, self.pressure)

    def initial_body_flow(self) -> None:
        """Start the fluid in the flow the bodies' initial velocities (m/s) impose: M4, then a projection.

        Without it a body that starts moving (the cylinder entry at 2.8 m/s) meets fluid at rest
        in its own smeared footprint: the first steps then accelerate that footprint's grid mass,
        a force pulse that grows with the body's density and comes before any contact (measured:
        C_s 5.0 for a rigid cylinder of 1000 kg/m^3 five cells above the water, 6.8 at 1700 kg/m^3;
        0.2 with this start). The projection is the impulsive start of potential flow; the blend
        is repeated after it so the bodies' cells hold their own velocity. The pressure is untouched.
        """
        if not self.bodies or not self.fluid:
            return
        moving = any(np.any(b.particles.velocities != 0.0) for b in self.bodies)
        flowing = any(np.any(vc != 0.0) for vc in self.velocity)
        if not (moving or flowing):
            return
        g = self.grid
        bodies = [(b.particles.positions, b.particles.velocities, b.volumes(), b.smoothing_length, None)
                  for b in self.bodies]
        impose_solid_velocity(g, self.velocity, bodies, slip=self.numerics.body_slip)
        fill_velocity_halos(g, self.bcs, self.velocity, self.time, set_normal=True)
        impulse = np.zeros_like(self.pressure)  # pressure impulse (Pa s): not kept
        project(g, self.bcs, self.velocity, self.density, impulse, 1.0, self.solver, kappa=None,
                rtol=min(self.numerics.poisson_rtol, 1e-10), maxiter=self.numerics.poisson_maxiter,
                gauge_weight=self.phi_gas)
        impose_solid_velocity(g, self.velocity, bodies, slip=self.numerics.body_slip)
        fill_velocity_halos(g, self.bcs, self.velocity, self.time, set_normal=True)
        self._reset_velocity_gradients()
        self.fill_halos()

    def _reset_velocity_gradients(self) -> None:
        """CIP gradients of every velocity component (1/s) from central differences of the current field."""
        g = self.grid
        for c in range(g.dimension):
            lo, hi = g.bounds(FACES[c])
            self.velocity_gradient[c][:] = cip.central_gradient(self.velocity[c], g.spacing, lo, hi, g.sz)

    # --- checkpoints ---------------------------------------------------------------------------
    def checkpoint_state(self) -> dict:
        """Everything the next step depends on (:func:`.model_state.checkpoint_state`)."""
        return model_state.checkpoint_state(self)

    def restore_state(self, state: dict) -> None:
        """Set the model to a state from :meth:`checkpoint_state` (same case), bit for bit."""
        model_state.restore_state(self, state)

    def fill_halos(self) -> None:
        """Write every halo (and the prescribed boundary-face velocities) from the boundary conditions.

        Postcondition: the halos of u, its CIP gradients, phi, rho and mu consistent with the interior.
        """
        fill_velocity_halos(self.grid, self.bcs, self.velocity, self.time, self.velocity_gradient)
        self.fill_phi_halos()
        fill_scalar_halos(self.grid, self.bcs, self.density)
        fill_scalar_halos(self.grid, self.bcs, self.viscosity)

    def fill_phi_halos(self, gradient: bool = True) -> None:
        """Halos of the liquid fraction (and its CIP gradient), after the absorbing open faces took their liquid."""
        grad = self.phi_liquid_gradient if gradient else None
        if absorbs_liquid(self.bcs):
            self.liquid_absorbed += absorb_liquid(self.grid, self.bcs, self.phi_liquid, grad)
        fill_scalar_halos(self.grid, self.bcs, self.phi_liquid, grad)

    # --- the phases of one step ----------------------------------------------------------------
    def plan_phases(self) -> tuple[Phase, ...]:
        """The phases of one step of this case, in the order of docs/method.md section 2.

        A case without fluid moves only its bodies. Otherwise the free-surface particles' phases
        come with ``numerics.free_surface_particles``, the bodies' phases with bodies (the
        projection then solves for the pressure increment), and M4 after the solid moved with
        ``numerics.body_velocity_after_step``. In kinematic mode (:attr:`prescribed_flow`) phi
        and the particles are carried in the prescribed flow: u(t + dt/2) for phi, the RK4 of
        the particles through u(t), u(t + dt/2), u(t + dt). A new phase is one line here.
        """
        if not self.fluid:
            return (Phase("advance_bodies", "solid", ("dt",), "substeps"),                  # 7-8, no fluid load
                    Phase("update_solid_fraction", "coupling"))                             # 2: phi_3 (M2)
        particles, bodies = self.particles is not None, bool(self.bodies)
        if self.prescribed_flow is not None:
            plan = (
                (particles, Phase("flow_velocity", "advection", ("dt",), "start_velocity", {"at": 0.0})),  # u(t)
                (particles, Phase("flow_velocity", "advection", ("dt",), "end_velocity", {"at": 1.0})),  # u(t + dt)
                (True, Phase("prescribe_velocity", "advection", ("dt",), "mid_velocity")),  # u = u(t + dt/2)
                (True, Phase("advect_liquid_fraction", "advection", ("dt",))),              # 1: phi (M3)
                (particles, Phase("correct_by_particles", "interface",                      # 2, 9: M6, M2
                                  ("start_velocity", "dt", "mid_velocity", "end_velocity"), "particle_volume")),
            )
            return tuple(phase for wanted, phase in plan if wanted)
        after = bodies and self.numerics.body_velocity_after_step
        waves = self.waves is not None
        plan = (
            (True, Phase("fill_halos", "advection")),                                       # halos from the BCs
            (particles, Phase("snapshot_velocity", "advection", output="start_velocity")),  # u^n for M6
            (True, Phase("advect", "advection", ("dt",), "advected")),                      # 1: CIP (M3)
            (particles, Phase("correct_by_particles", "interface", ("start_velocity", "dt"),  # 2, 9: M6, M2
                              "particle_volume")),
            (bodies, Phase("update_solid_fraction", "coupling")),                           # 2: phi_3 (M2)
            (True, Phase("update_phases", "non_advection")),                                # 2: M1
            (bodies, Phase("snapshot_velocity", "non_advection", output="before")),         # u before step 3
            (True, Phase("non_advection", "non_advection", ("dt",))),                       # 3: u*
            (bodies, Phase("subtract_old_pressure_gradient", "coupling", ("dt",))),         # 5 for the increment
            (bodies, Phase("impose_solid_velocity", "coupling", ("dt", "before"))),         # 4: M4
            (True, Phase("project", "pressure", ("dt",), "projection", {"increment": bodies})),  # 5: M5
            (bodies, Phase("couple_bodies", "solid", ("dt",), "substeps")),                 # 6-8: M12, motion
            (after, Phase("impose_solid_velocity", "coupling", ("dt",), options={"after": True})),  # 4 again
            (waves, Phase("relax_to_waves", "waves", ("dt",))),                             # wave tank zones
            (True, Phase("update_cip_gradients", "advection", ("advected",))),              # Yabe's update
        )
        return tuple(phase for wanted, phase in plan if wanted)

    @property
    def phases(self) -> tuple[Phase, ...]:
        """The phases :meth:`step` runs (:meth:`plan_phases`), planned once, at the first step after initialise."""
        if self._phases is None:
            self._phases = self.plan_phases()
        return self._phases

    def step(self, dt: float) -> StepReport:
        """Advance the fluid and the bodies by ``dt`` seconds (docs/method.md section 2): each phase in turn."""
        if dt == 0.0:
            return self.report
        values = {"dt": dt}
        for phase in self.phases:
            self._run_phase(phase, values)
        self.time += dt
        self.step_count += 1
        self.report = StepReport(dt=dt, projection=values.get("projection"), substeps=values.get("substeps", 0),
                                 particle_volume=values.get("particle_volume", 0.0))
        return self.report

    def _run_phase(self, phase: Phase, values: dict) -> None:
        """Call ``phase`` with its inputs from ``values``, keep its output there, add its wall time to its clock."""
        start = time.perf_counter()
        result = getattr(self, phase.method)(**{name: values[name] for name in phase.inputs}, **phase.options)
        if phase.output is not None:
            values[phase.output] = result
        self.phase_seconds[phase.clock] = self.phase_seconds.get(phase.clock, 0.0) + time.perf_counter() - start

    def snapshot_velocity(self) -> list[np.ndarray]:
        """A copy of the three face-velocity arrays (m/s, with halos). Postcondition: the model unchanged."""
        return [vc.copy() for vc in self.velocity]

    def advance_bodies(self, dt: float) -> int:
        """Bodies in vacuum: each advances dt (s) under gravity and its own forces; returns the largest M.

        Postcondition: the bodies at t + dt, no fluid load on them.
        """
        with self._solid_threads():
            return advance_bodies(self.bodies, dt)

    def flow_velocity(self, dt: float, at: float) -> list[np.ndarray]:
        """Kinematic mode: the prescribed face velocities (m/s) at t + ``at`` dt (:attr:`prescribed_flow`).

        Postcondition: the model unchanged; the arrays returned are the flow's, to be read only.
        """
        return self.prescribed_flow(self.step_count, dt, at)

    def prescribe_velocity(self, dt: float) -> list[np.ndarray]:
        """Kinematic mode: u = the prescribed flow at t + dt/2 on every face, halos included; returns u.

        Postcondition: u is the flow's mid-step velocity on the whole storage arrays (the flow's
        halos, not the boundary conditions'); its CIP gradients are not touched.
        """
        for vc, flow in zip(self.velocity, self.flow_velocity(dt, 0.5)):
            vc[...] = flow
        return self.velocity

    def advect_liquid_fraction(self, dt: float) -> None:
        """phi_liquid (and its carried gradient) over dt by :attr:`phi_scheme` in the velocity u; u unchanged.

        The centre velocity the scheme takes is u averaged to the cell centres. Postcondition:
        phi and its gradient carried over dt in u, their halos filled.
        """
        g = self.grid
        shape = g.shape(CENTRE)
        lo, hi = (1, 1, g.sz), (shape[0] - 1, shape[1] - 1, shape[2] - g.sz)  # all but the outermost layer
        velocity_faces_to_location(*self.velocity, CENTRE, lo, hi, g.sz, self._advecting[3])
        # alternate the sweep order (x, y, z then z, y, x) so the splitting error cancels over two steps
        reverse = bool(self.step_count % 2)
        self.phi_scheme.advect(g, self.phi_liquid, self.phi_liquid_gradient, self.velocity, self._advecting[3], dt,
                               reverse, lambda: self.fill_phi_halos(gradient=False))
        self.fill_phi_halos()

    def advect(self, dt: float) -> list[np.ndarray]:
        """C-CUP advection phase: phi_liquid (:meth:`advect_liquid_fraction`), then CIP for each velocity component.

        Postcondition: u, its CIP gradients and phi carried over dt in the velocity of the start
        of the step, their halos filled; returns a copy of u after it, what Yabe's gradient update
        (:meth:`update_cip_gradients`) subtracts.
        """
        g = self.grid
        # phi first: THINC's fluxes need the face velocities u^n, which the loop below advects in place
        self.advect_liquid_fraction(dt)
        u, v, w = self.velocity
        # every component is advected by the velocity at the start of the step
        # the split CIP sweeps also advance halo rows of the axes still to sweep, so the
        # advecting velocity is needed wherever its stencil fits: all but the outermost layer
        for loc_index, loc in enumerate(FACES[:g.dimension]):
            shape = g.shape(loc)
            lo = (1, 1, g.sz)
            hi = (shape[0] - 1, shape[1] - 1, shape[2] - g.sz)
            velocity_faces_to_location(u, v, w, loc, lo, hi, g.sz, self._advecting[loc_index])
        reverse = bool(self.step_count % 2)
        consistent = self.numerics.momentum_transport == "consistent"
        start = self.snapshot_velocity() if consistent else None
        for c in range(g.dimension):
            lo, hi = self._update_range(c)
            a = self._advecting[c]
            cip.cip_advect(self.velocity[c], self.velocity_gradient[c], a[0], a[1], a[2], dt, g.spacing, lo, hi, g.sz,
                           reverse=reverse)
        if consistent:
            # the faces next to a density jump: momentum carried with the mass fluxes, CIP elsewhere
            ranges = [self._update_range(c) for c in range(g.dimension)]
            consistent_velocity(g, self.density, start, self.velocity, self.velocity_gradient, ranges, dt, reverse)
        fill_velocity_halos(g, self.bcs, self.velocity, self.time + dt, set_normal=False)
        return [vc.copy() for vc in self.velocity[:g.dimension]]

    def correct_by_particles(self, start_velocity, dt: float, mid_velocity=None, end_velocity=None) -> float:
        """Move the free-surface particles (M6) and repair phi_liquid with them (M2); returns the volume added.

        The particles move in the velocity of the start of the step over the same interval as
        the advection of phi, so both describe the same surface when M2 compares them (in
        kinematic mode through ``start_velocity``, ``mid_velocity`` and ``end_velocity``, the
        flow at t, t + dt/2 and t + dt). Postcondition: phi never lower than the particles say;
        redistributed every K steps.
        """
        from .interface import correct_liquid_fraction
        g = self.grid
        self.particles.advect(start_velocity, dt, mid_velocity, end_velocity)
        conserve = None if self.numerics.particle_conservation == "none" else self.numerics.particle_conservation
        added = correct_liquid_fraction(g, self.particles, self.phi_liquid, self.phi_liquid_gradient,
                                        method=self.correction_method, conserve=conserve)
        self.fill_phi_halos()
        if (self.step_count + 1) % max(self.numerics.redistribute_every, 1) == 0:
            self.particles.redistribute(self.phi_liquid)
        return added

    def update_solid_fraction(self) -> None:
        """phi_3 (clipped to 1) and rho_3 (kg/m^3) at the cell centres from every body's SPH particles (M2).

        Postcondition: phi_3 in [0, 1] where the bodies are now, halos filled.
        """
        if not self.bodies:
            return
        solid_fraction(self.grid, [(b.particles.positions, b.volumes(), b.particles.mass, b.smoothing_length)
                                   for b in self.bodies], self.phi_solid, self.solid_density)
        fill_scalar_halos(self.grid, self.bcs, self.phi_solid)
        fill_scalar_halos(self.grid, self.bcs, self.solid_density)

    def subtract_old_pressure_gradient(self, dt: float) -> None:
        """The first half of the incremental projection: u* -= dt grad p^n / rho (m/s), p^n the pressure (Pa).

        M4 then blends velocities that the old pressure already balances, so that it leaves a
        fluid at rest around a body at rest at rest; :meth:`project` with ``increment`` finishes it.
        Postcondition: u holds u* - dt grad p^n / rho; the pressure is unchanged.
        """
        subtract_pressure_gradient(self.grid, self.bcs, self.velocity, self.density, self.pressure, dt)

    def impose_solid_velocity(self, dt: float, after: bool = False, before=None) -> None:
        """M4 on every face: u = phi_3 u_s + (1 - phi_3) u*, u_s the bodies' SPH velocity (m/s).

        Before the pressure solve (``after`` False) u* is what :meth:`subtract_old_pressure_gradient`
        left; ``after`` repeats the blend once the bodies have moved. ``before``: the face
        velocities before the non-advection phase; the free components of the bodies take the
        step's increment u* - before too (the predictor). Postcondition: the grid moves with the
        bodies in their footprint, halos filled.
        """
        if not self.bodies:
            return
        increment = None if before is None else [vc - b for vc, b in zip(self.velocity, before)]
        predict = not after and self.numerics.elastic_predictor
        impose_solid_velocity(self.grid, self.velocity,
                              [(b.particles.positions,
                                b.predicted_velocities(dt) if predict else b.particles.velocities,
                                b.volumes(), b.smoothing_length, None if after else b.free_components())
                               for b in self.bodies],
                              increment=increment, slip=self.numerics.body_slip)
        fill_velocity_halos(self.grid, self.bcs, self.velocity, self.time + dt, set_normal=True)

    def couple_bodies(self, dt: float) -> int:
        """Steps 6-8: grid pressure to each body's particles, its load M12, its motion over dt; returns max M.

        Postcondition: the bodies at t + dt under the step's pressure.
        """
        if not self.bodies:
            return 0
        fill_scalar_halos(self.grid, self.bcs, self.pressure)
        substeps = 0
        with self._solid_threads():
            for body in self.bodies:
                body.set_fluid_load(self.pressure_on(body))
            substeps = advance_bodies(self.bodies, dt)
        return substeps

    def pressure_on(self, body) -> np.ndarray:
        """Pressure (Pa) at each particle of ``body`` that its load M12 takes (see Numerics.fsi_pressure)."""
        positions = body.particles.positions
        if body.solid is not None and self.numerics.fsi_pressure == "fluid":
            return fluid_pressure_at_points(self.grid, self.pressure, self.phi_solid, positions)
        return pressure_at_points(self.grid, self.pressure, positions)

    @contextlib.contextmanager
    def _solid_threads(self):
        """Run the block on ``numerics.solid_threads`` kernel threads (if set), then restore the fluid's."""
        fluid_threads = set_threads(None)
        if self.numerics.solid_threads is not None:
            set_threads(self.numerics.solid_threads)
        try:
            yield
        finally:
            set_threads(fluid_threads)

    def update_phases(self) -> None:
        """Rebuild phi_gas, density and viscosity from the density functions (M1) in every cell.

        Postcondition: phi_gas + phi_liquid + phi_solid = 1, rho and mu by M1, halos filled.
        """
        mixture_properties(self.phi_liquid, self.phi_solid, self.gas, self.liquid, self.solid,
                           self.phi_gas, self.density, self.viscosity,
                           solid_density=self.solid_density if self.bodies else None)
        fill_scalar_halos(self.grid, self.bcs, self.density)
        fill_scalar_halos(self.grid, self.bcs, self.viscosity)

    def non_advection(self, dt: float) -> None:
        """C-CUP non-advection phase: explicit viscous stress (with LES eddy viscosity) and gravity.

        Postcondition: u holds u*, halos filled; ``effective_viscosity`` the step's mu (Pa s).
        """
        g = self.grid
        mu = self.viscosity
        if self.numerics.les and self.numerics.smagorinsky > 0:
            mu = self.viscosity.copy()
            lo, hi = g.bounds()
            add_smagorinsky_viscosity(self.velocity, self.density, mu, self.numerics.smagorinsky, g.spacing,
                                      lo, hi, g.sz)
            fill_scalar_halos(g, self.bcs, mu)
        self.effective_viscosity = mu
        old = [vc.copy() for vc in self.velocity[:g.dimension]]
        old.append(self.velocity[2])
        for c in range(g.dimension):
            lo, hi = self._update_range(c)
            target = self.velocity[c]
            add_viscous_acceleration(old, mu, self.density, c, g.spacing, dt, lo, hi, g.sz, target)
            if self.gravity[c] != 0.0:
                sl = tuple(slice(lo[d], hi[d]) for d in range(3))
                target[sl] += dt * self.gravity[c]
        fill_velocity_halos(g, self.bcs, self.velocity, self.time + dt, set_normal=True)

    def compressibility(self, dt: float) -> np.ndarray | None:
        """C-CUP's term of M5 in every cell (1/(Pa s^2)) for a step of dt (s); None where no gas is compressible."""
        if not self.numerics.compressible_gas or self.gas.sound_speed is None:
            return None
        kappa = compressibility(self.phi_gas, self.gas, dt)
        if self.bodies and not self.numerics.body_gas_compressible:
            # that gas is the smear of two profiles, not air: as a spring and a dashpot it damped a
            # PVC ring's ringing (verification ring-in-air, docs/cases/cylinder-entry.md)
            kappa[near_bodies(self.phi_solid, bool(self.grid.sz))] = 0.0
        return kappa

    def project(self, dt: float, increment: bool = False) -> ProjectionInfo:
        """Pressure equation M5 (compressible gas term when a sound speed is set) and the projection.

        ``increment``: u already holds u* - dt grad p^n / rho (:meth:`subtract_old_pressure_gradient`)
        and the solve is for p^(n+1) - p^n. Where every phase is incompressible the solve's
        stopping rule holds max |div u| below ``numerics.divergence_tolerance`` U / dx, U the
        largest face speed of u* (:func:`hydroelastic.fluid.pressure.project`). Postcondition:
        the pressure p^(n+1) (Pa) and u = u* - dt grad p / rho with max |div u| at that target
        (with a compressible gas: div u + dt kappa (p - p^n) = 0 to the solver tolerance).
        """
        kappa = self.compressibility(dt)
        target = (self.numerics.divergence_tolerance * self.max_speed() / self.grid.min_spacing
                  if kappa is None else None)
        info = project(self.grid, self.bcs, self.velocity, self.density, self.pressure, dt, self.solver,
                       kappa=kappa, rtol=self.numerics.poisson_rtol, maxiter=self.numerics.poisson_maxiter,
                       gauge_weight=self.phi_gas, increment=increment, divergence_target=target)
        fill_velocity_halos(self.grid, self.bcs, self.velocity, self.time + dt, set_normal=False)
        return info

    def relax_to_waves(self, dt: float) -> None:
        """A wave tank's relaxation zones blend phi and u towards their targets at t + dt (:mod:`.waves.relaxation`).

        Postcondition: ``liquid_relaxed`` holds the liquid volume the zones have added so far; phi's
        carried gradient is its central difference in the zones; the phases (M1) follow the new phi;
        the halos filled.
        """
        self.liquid_relaxed += self.waves.apply(self.velocity, self.phi_liquid, self.time + dt)
        self.waves.reset_phi_gradient(self.phi_liquid, self.phi_liquid_gradient)
        fill_velocity_halos(self.grid, self.bcs, self.velocity, self.time + dt, set_normal=False)
        self.fill_phi_halos()
        self.update_phases()

    def update_cip_gradients(self, advected: list[np.ndarray]) -> None:
        """Add the gradient of the non-advection change of each velocity component to its CIP gradient.

        Postcondition (Yabe's C-CUP update): grad u += grad(u^(n+1) - ``advected``), so the CIP
        gradients follow the non-advection change.
        """
        g = self.grid
        for c in range(g.dimension):
            lo, hi = self._update_range(c)
            cip.cip_gradient_source(self.velocity[c], advected[c], self.velocity_gradient[c], g.spacing, lo, hi, g.sz)

    # --- helpers -------------------------------------------------------------------------------
    def _update_range(self, c: int):
        """Storage range [lo, hi) of the faces of component ``c`` that the momentum equation updates."""
        lo, hi = self.grid.bounds(FACES[c])
        lo, hi = list(lo), list(hi)
        lo[c], hi[c] = self.bcs.normal_face_range(self.grid, c)
        return tuple(lo), tuple(hi)

    def centre_velocity(self) -> np.ndarray:
        """Velocity (m/s) at the interior cell centres, shape (3, nx, ny, nz)."""
        from .operators.staggered_ops import velocity_faces_to_centres
        c = velocity_faces_to_centres(*self.velocity, self.grid.sz)
        sl = self.grid.interior()
        return c[(slice(None),) + sl]

    def dense_speed(self) -> float:
        """Largest face-velocity magnitude (m/s) on interior faces next to a cell at least half liquid or solid."""
        return time_step.dense_face_speed(self.grid, self.velocity, self.phi_gas)

    def max_speed(self, courant: bool = False) -> float:
        """Largest face-velocity component magnitude (m/s) in the interior (``courant``: each component
        times h_min / h_c, whose CFL number on the smallest side is the component's own)."""
        return time_step.max_face_speed(self.grid, self.velocity, courant=courant)

    def stable_dt(self, cfl: float, max_dt: float, gas_cfl: float | None = None) -> float:
        """Largest stable time step (s) of the fluid: the least of :meth:`step_limits`; max_dt without fluid.

        ``gas_cfl`` (None: ``cfl``) holds on the faces of pure gas, ``cfl`` on the faces next to a
        cell at least half liquid or solid (:meth:`dense_speed`).
        """
        return min(self.step_limits(cfl, max_dt, gas_cfl).values())

    def step_limits(self, cfl: float, max_dt: float, gas_cfl: float | None = None) -> dict[str, float]:
        """Each limit on the fluid's step by name (s; :func:`.fluid.time_step.step_limits`); max_dt without fluid."""
        if not self.fluid:
            return {"max_dt": max_dt}  # the bodies sub-step within it at their own stable steps
        mu = getattr(self, "effective_viscosity", self.viscosity)
        return time_step.step_limits(self.grid, self.velocity, self.phi_gas, mu, self.density, self.gravity,
                                     cfl, max_dt, gas_cfl)

    def liquid_volume(self) -> float:
        """Volume of liquid (m^3 in 3D; m^2 per unit depth in 2D) = sum phi_liquid dx^d."""
        return float(np.sum(self.phi_liquid[self.grid.interior()])) * self.grid.cell_volume
