"""The SPH elastic-plastic solid (docs/method.md section 4, M7-M11), standalone: particles, material, sub-steps."""
from hydroelastic.solid.kernels import (SUPPORT, corrected_gradient, kernel, kernel_derivative, kernel_gradient,
                                        normalisation)
from hydroelastic.solid.materials import (FAILURE_KINDS, MATERIALS, FailureCriterion, Material, radial_return,
                                          register_material, von_mises)
from hydroelastic.solid.neighbours import NeighbourList, brute_force_neighbours, neighbour_list
from hydroelastic.solid.particles import ParticleSet
from hydroelastic.solid.initial import rigid_rotation_velocity, uniform_velocity, velocity_from_function
from hydroelastic.solid.mesh import check_closed, mesh_volume, points_inside, read_stl, weld, write_stl
from hydroelastic.solid.ring_theory import hoppe_frequency, timoshenko_ring_frequency
from hydroelastic.solid.shapes import annulus, box, circle, points_in_polygon, polygon, sphere, stl
from hydroelastic.solid.sph_solid import SPHSolid
from hydroelastic.solid.strain import (StrainGauges, deformation_gradient, directional_strain, polar_decomposition,
                                       principal_strains, reference_neighbours, ring_gauges, small_strain)

__all__ = [
    "SUPPORT", "corrected_gradient", "kernel", "kernel_derivative", "kernel_gradient", "normalisation",
    "FAILURE_KINDS", "MATERIALS", "FailureCriterion", "Material", "radial_return", "register_material", "von_mises",
    "NeighbourList", "brute_force_neighbours", "neighbour_list",
    "ParticleSet",
    "rigid_rotation_velocity", "uniform_velocity", "velocity_from_function",
    "check_closed", "mesh_volume", "points_inside", "read_stl", "weld", "write_stl",
    "hoppe_frequency", "timoshenko_ring_frequency",
    "annulus", "box", "circle", "points_in_polygon", "polygon", "sphere", "stl",
    "SPHSolid",
    "StrainGauges", "deformation_gradient", "directional_strain", "polar_decomposition", "principal_strains",
    "reference_neighbours", "ring_gauges", "small_strain",
]
