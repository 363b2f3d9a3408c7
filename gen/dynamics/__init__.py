"""Arm dynamics for dynamic regrasping (THEORY §11): Lagrangian models → kernel IR.

    from gen.dynamics import planar_arm, dynamics_module
    arm = planar_arm(3)                        # ArmDynamics: M, C, G, Γ, fk, J, computed torque
    module = dynamics_module("arm3", arm)      # KernelModule for gen.emit.render_module
"""

from .kernels import dynamics_module
from .lagrange import ArmDynamics, christoffel_matrix
from .planar import Link, planar_arm

__all__ = ["ArmDynamics", "Link", "christoffel_matrix", "dynamics_module", "planar_arm"]
