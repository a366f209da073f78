"""Free-surface particles and the correction of the liquid density function (docs/method.md M2, M6, section 3).

What the fluid Model calls (arrays are the Model's storage arrays, halos filled)::

    particles = FreeSurfaceParticles.seed(grid, phi_liquid)                     # once, after initialise()
    # each step, right after CIP has advected phi_liquid with the velocity u^n:
    particles.advect(velocity, dt)                                               # M6, RK4 in u^n (faces)
    correct_liquid_fraction(grid, particles, phi_liquid, phi_liquid_gradient)    # M2; then refill halos
    if step % K == 0: particles.redistribute(phi_liquid)                         # section 3 (K = 10 tested)

Moving the particles with the same velocity and over the same interval as phi keeps the two
in step; docs/method.md step 9 moves them after the projection in u^{n+1}, which would let them
lag phi by one step at the next correction.
"""
from ..grid.interpolation import interpolate_centres
from .correction import correct_liquid_fraction, particle_estimate
from .levelset import InterfaceBand, signed_distance_band
from .particles import FreeSurfaceParticles, RedistributionReport, velocity_at_points

__all__ = ["FreeSurfaceParticles", "RedistributionReport", "correct_liquid_fraction", "particle_estimate",
           "signed_distance_band", "InterfaceBand", "interpolate_centres", "velocity_at_points"]
