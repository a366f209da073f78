"""Rigid motion of a body (docs/method.md section 5): quaternions, mass properties, Newton–Euler with
per-DOF constraints, and the rigid part of a deforming particle set's motion."""
from hydroelastic.rigid import quaternion
from hydroelastic.rigid.body import (DOF_NAMES, ROTATION_SCHEMES, Fixed, Prescribed, RigidBody, euler_rate_matrix,
                                     resultant)
from hydroelastic.rigid.inertia import (MassProperties, centre_of_gravity, inertia_tensor, mass_properties,
                                        parallel_axis, principal_axes, total_mass)
from hydroelastic.rigid.kinematics import RigidFit, rigid_fit, rigid_velocity

__all__ = ["quaternion", "DOF_NAMES", "ROTATION_SCHEMES", "Fixed", "Prescribed", "RigidBody", "euler_rate_matrix",
           "resultant", "MassProperties", "centre_of_gravity", "inertia_tensor", "mass_properties", "parallel_axis",
           "principal_axes", "total_mass", "RigidFit", "rigid_fit", "rigid_velocity"]
