"""Arm dynamics for dynamic regrasping (docs/theory.md §11): Lagrangian models → kernel IR.

    from gen.dynamics import planar_arm, dynamics_module
    arm = planar_arm(3)                        # ArmDynamics: M, C, G, Γ, fk, J, computed torque
    module = dynamics_module("arm3", arm)      # KernelModule for gen.emit.render_module

Spatial arms: :func:`poe_arm` (twists and rest frames) and :func:`dh_arm` (standard DH),
derived by default in exact trigonometric polynomials (:mod:`gen.dynamics.bodyjac`); the
PUMA 560: :func:`gen.dynamics.presets.puma560`.
"""

from .kernels import KERNEL_NAMES, dynamics_module
from .lagrange import ArmDynamics, christoffel_matrix, computed_torque_law
from .planar import Link, planar_arm
from .presets import puma560
from .spatial import DH, SpatialLink, dh_arm, poe_arm

__all__ = ["ArmDynamics", "DH", "KERNEL_NAMES", "Link", "SpatialLink", "christoffel_matrix",
           "computed_torque_law", "dh_arm", "dynamics_module", "planar_arm", "poe_arm", "puma560"]
