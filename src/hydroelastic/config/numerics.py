"""The ``[numerics]`` table of a case: the numerical choices, apart from the physics (SI units).

Each key is also a setting of the Model (``hydroelastic.numerics.Numerics``), built key for key from this table
(``cases.builder.model_numerics``), so the schema is the one source of every setting and its default.
"""
from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from .common import CaseProblems, SpecModel, spec_field


class NumericsSpec(SpecModel):
    """Numerical choices, apart from the physics."""

    advection: Literal["cip"] = spec_field("cip", unit="", doc="advection scheme (M3)")
    poisson: Literal["mgpcg", "pyamg"] = spec_field("mgpcg", unit="", doc="pressure Poisson solver (M5)")
    poisson_rtol: float = spec_field(1e-8, unit="1", doc="relative residual tolerance of the Poisson solve", gt=0, lt=1)
    poisson_maxiter: int = spec_field(200, unit="1", doc="iteration limit of the Poisson solve", ge=1, le=100_000)
    divergence_tolerance: float = spec_field(1e-8, unit="1", doc="max |div u| after the projection, as a fraction "
                                         "of U/dx, where all phases are incompressible (the solve is tightened "
                                         "until it holds)", gt=0, lt=1)
    les: bool = spec_field(True, unit="", doc="Smagorinsky LES sub-grid viscosity")
    smagorinsky: float = spec_field(0.15, unit="1", doc="Smagorinsky constant C_s", ge=0, le=0.5)
    compressible_gas: bool = spec_field(True, unit="", doc="use the gas sound speed in M5 when one is given")
    threads: int | None = spec_field(None, unit="1", doc="number of threads; default: all cores, or 1 below "
                                  "250000 cells, and 1 for the SPH sub-steps of bodies of fewer than 2000 "
                                  "particles in all (faster there: thread wake-ups cost more than they save)",
                                  ge=1, le=4096)
    seed: int = spec_field(0, unit="1", doc="seed of the random generator (particle seeding)", ge=0)
    phi_scheme: Literal["cip", "thinc"] = spec_field("cip", unit="", doc="advection of the liquid fraction: "
                                                 "\"cip\" (M3, clipped to [0, 1]) or \"thinc\" (THINC/WLIC, "
                                                 "conservative flux form, fluid/thinc.py)")
    momentum_transport: Literal["cip", "consistent"] = spec_field(
        "consistent", unit="", doc="transport of the face velocities (M3): \"cip\", CIP on every face; "
        "\"consistent\", the faces whose CIP stencil sees a density ratio above 2 carry their momentum with the "
        "mass fluxes of their own density (first-order upwind, fluid/momentum_transport.py), so a light phase "
        "cannot take a heavy one's momentum, CIP elsewhere")
    free_surface_particles: bool = spec_field(False, unit="", doc="one-sided free-surface particles repair the "
                                          "liquid fraction (docs/method.md section 3, M2, M6)")
    particles_per_cell: int | None = spec_field(None, unit="1", doc="target particles per band cell; default 4 in "
                                            "2D, 8 in 3D", ge=1, le=64)
    particle_band: int = spec_field(3, unit="cells", doc="width of the particle band on the liquid side of "
                                "phi = 0.5", ge=1, le=10)
    particle_refill_depth: float = spec_field(0.5, unit="dx", doc="a redistribution adds particles only this close to "
                                          "the surface (seeding fills the whole band): 0.5 (r_max) by default, "
                                          "particle_band for docs/method.md's refill of the whole band "
                                          "(interface/particles.py has the measurements)", gt=0.1, le=10)
    redistribute_every: int = spec_field(10, unit="steps", doc="steps between particle redistributions", ge=1,
                                     le=100_000)
    particle_conservation: Literal["none", "enclosed", "added"] = spec_field(
        "none", unit="", doc="\"enclosed\": after M2 the liquid volume inside phi = 0.5 is brought back to its "
        "value at the start, taken from the cells no particle supports (a volume-neutral variant of M2, "
        "interface/correction.py; closed domains only: no inflow or outflow); \"added\": what M2 added in a step "
        "is taken back from the cells no particle supports (the rest off the interface cells, in proportion "
        "to phi (1 - phi)), so sum(phi) is unchanged by the particles (with "
        "phi_volume_correction, a closed tank holds its liquid volume); \"none\": M2 as docs/method.md writes it, "
        "which only adds liquid")
    phi_volume_correction: bool = spec_field(False, unit="", doc="after each CIP step of the liquid fraction, put "
                                         "the step's change of the liquid volume back on the interface cells, "
                                         "in proportion to phi (1 - phi) (fluid/volume_correction.py: the clip "
                                         "to [0, 1] is not conservative), less what came in or went out through "
                                         "the domain's open faces; phi_scheme \"thinc\" conserves by itself and "
                                         "ignores it")
    body_slip: bool = spec_field(False, unit="", doc="bodies impose only their normal velocity outside their "
                             "phi_3 = 1/2 surface, so the fluid slips past them (for flows whose boundary layer "
                             "is far thinner than a cell: the no-slip blend over the smeared footprint gives a "
                             "body at constant speed a drag of about 0.6 rho R V^2 at R/dx = 10); false: M4's "
                             "no-slip blend as docs/method.md writes it")
    body_gas_compressible: bool = spec_field(True, unit="", doc="false: the gas in the cells a body's smoothed "
                                         "footprint covers, and one cell around them, is incompressible in M5 "
                                         "(it is the film M1 leaves between the footprint and the liquid's "
                                         "profile, not air: compressible, it damped a PVC ring's ringing to a "
                                         "quarter in four periods; docs/cases/cylinder-entry.md)")
    elastic_predictor: bool = spec_field(True, unit="", doc="elastic bodies enter M4 with their velocity plus "
                                         "the change their own stresses gave it over the last step, so the "
                                         "pressure solve sees where the wall is going (docs/architecture.md, "
                                         "'Coupling, elastic predictor'); false: M4 with the bodies' velocity "
                                         "as docs/method.md writes it")
    body_velocity_after_step: bool = spec_field(True, unit="", doc="repeat M4 after the bodies moved, so the step "
                                                "ends with the grid moving with the bodies; false: the step "
                                                "ends on the projected velocity")
    fsi_pressure: Literal["grid", "fluid"] = spec_field(
        "grid", unit="", doc="the pressure an elastic body's load M12 takes: \"grid\", the grid pressure "
        "interpolated as docs/method.md step 6 writes it, which inside the body's footprint holds the projection's "
        "constraint on the grid's copy of the body (cylinder-entry's PVC ring rang 5.6 % low in air with it); "
        "\"fluid\", the fluid's pressure fitted (linear least squares) from the cells of less than half solid "
        "around each particle (the ring in air then rings 1.3 % low, but a thin ring in water, R/h = 10, "
        "carried only half its added mass: docs/architecture.md). Rigid and prescribed bodies always take the "
        "grid pressure (their motion takes only the resultant)")

    @model_validator(mode="after")
    def _check_refill(self) -> NumericsSpec:
        """The refill layer lies inside the band."""
        if self.particle_refill_depth > self.particle_band:
            raise CaseProblems([("particle_refill_depth", self.particle_refill_depth,
                                 f"must not exceed particle_band ({self.particle_band} cells)")])
        return self
