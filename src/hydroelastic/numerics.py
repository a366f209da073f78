"""The Model's numerical settings (:class:`Numerics`) and the strategies they choose once.

A case sets them through its ``[numerics]`` table (``config/numerics.py``, the one source of every
key and default; ``cases.builder.model_numerics`` copies it key for key); a Model built in Python
takes a ``Numerics()`` with the same defaults.
"""
from __future__ import annotations

from dataclasses import dataclass

from .fluid import cip, thinc

#: Numerics.fsi_pressure: the pressures an elastic body's load M12 can take
FSI_PRESSURES = ("grid", "fluid")

#: Numerics.momentum_transport: the transport of the face velocities (M3)
MOMENTUM_TRANSPORTS = ("cip", "consistent")

#: Numerics.phi_scheme: the advection of phi_liquid, a strategy built once from the numerics
PHI_SCHEMES = {"cip": lambda n: cip.ClippedCIP(volume_correction=n.phi_volume_correction),
               "thinc": lambda n: thinc.THINC()}


def make_phi_scheme(numerics: "Numerics"):
    """The phi_liquid scheme ``numerics.phi_scheme`` names (:data:`PHI_SCHEMES`), with its options."""
    try:
        make = PHI_SCHEMES[numerics.phi_scheme]
    except KeyError:
        raise ValueError(f"unknown phi_scheme {numerics.phi_scheme!r}; known: {tuple(PHI_SCHEMES)}") from None
    return make(numerics)


@dataclass
class Numerics:
    """Numerical settings of the fluid step (dimensionless unless stated)."""

    les: bool = True
    smagorinsky: float = 0.15
    compressible_gas: bool = True
    poisson: str = "mgpcg"
    poisson_rtol: float = 1e-8
    poisson_maxiter: int = 200
    #: where every phase is incompressible, max |div u| after the projection is held below this
    #: fraction of U / dx (U the largest face speed of u*): the solve is repeated at a tighter
    #: tolerance when the relative residual ``poisson_rtol`` alone did not get there
    divergence_tolerance: float = 1e-8
    #: "consistent": the faces next to a density jump carry their momentum with their mass fluxes
    #: (fluid/momentum_transport.py), CIP elsewhere; "cip": CIP on every face
    momentum_transport: str = "consistent"
    #: one-sided free-surface particles repairing phi_liquid (docs/method.md section 3, M2, M6)
    free_surface_particles: bool = False
    particles_per_cell: int | None = None   # default 4 in 2D, 8 in 3D
    particle_band: int = 3                  # cells on the liquid side of phi = 0.5
    particle_refill_depth: float = 0.5      # dx: redistributions add particles only this close to the surface
    redistribute_every: int = 10            # steps
    #: "enclosed": M2's volume-neutral variant (interface/correction.py), "none": M2 alone
    particle_conservation: str = "none"
    seed: int = 0                           # random seeding of the particles
    #: repeat M4 after the solid has moved, so the step ends with the grid moving with the bodies
    body_velocity_after_step: bool = True
    #: elastic bodies enter M4 with u plus the velocity change their own stresses gave them over
    #: the last step, so the pressure solve sees where the wall is going (Body.predicted_velocities)
    elastic_predictor: bool = True
    #: M4 with free slip outside the bodies' phi_3 = 1/2 surface (only the normal velocity imposed
    #: there); False: docs/method.md's no-slip blend over the whole smeared footprint
    body_slip: bool = False
    #: False: the gas in the cells a body's footprint covers, and one cell around them, is
    #: incompressible in M5 (phases.near_bodies); True: C-CUP's term counts it like any other gas
    body_gas_compressible: bool = True
    #: pressure M12 reads for an elastic body: "grid", the grid pressure interpolated (docs/method.md
    #: step 6), which inside the footprint holds the projection's constraint on the grid's copy of
    #: the body; "fluid", the fluid's pressure fitted from the cells of less than half solid around
    #: each particle (grid_transfer.fluid_pressure_at_points; cylinder-entry uses it). Rigid and
    #: prescribed bodies always read "grid".
    fsi_pressure: str = "grid"
    #: threads for the solid sub-steps (None: as the fluid); each particle sums its own neighbours,
    #: so the result does not depend on it
    solid_threads: int | None = None
    phi_scheme: str = "cip"                 # advection of phi_liquid: "cip" (M3, clipped) or "thinc" (fluid/thinc.py)
    #: after each CIP step of phi put the step's change of sum(phi) back on the interface cells
    #: (fluid/volume_correction.py; closed domains; THINC conserves by itself and ignores it)
    phi_volume_correction: bool = False
