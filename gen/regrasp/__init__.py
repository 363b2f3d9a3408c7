"""Dynamic regrasping (docs/theory.md §11, Sintov & Shapiro 2014 §5): the motion parameterisation of a toss, catch
and stop by a planar n-R arm (n ≥ 3), its constraint functions Ψ(λ, σ) and ∂Ψ/∂λ, emitted as kernels.

    from gen.dynamics import planar_arm
    from gen.regrasp import RegraspTask, regrasp_motion, regrasp_module
    module = regrasp_module("regrasp3", regrasp_motion(planar_arm(links), RegraspTask()))
    # render_module(module, "numpy" | "casadi"); plan with gen.planners.skip

Choices (details in :mod:`gen.regrasp.motion` and :mod:`gen.regrasp.constraints`):
joint-space polynomials (FK gives the release state, no IK); the release configuration's
last joint and velocity follow from (q^r, q^g, t_f) so that the paper's eq. (6) and the
catch hold by construction (still checked as tolerance constraints); the interception is a
second joint polynomial to the catch state, where the hand moves with the object's material
at the jaw centre (no slip); a stop phase brings arm and object to rest; each phase is
checked on its own λ ∈ [0, 1]. The physical constraints — capsule clearance between the
flying object and the links (:mod:`gen.regrasp.geometry`), separation from the palm at the
release, slip at the catch — are components of Ψ like the limits.

A 6-axis arm with a spherical wrist (the PUMA 560 preset) has its own construction in 3-D
(:mod:`gen.regrasp.spatial`, :mod:`gen.regrasp.wrist`, :mod:`gen.regrasp.spatial_constraints`):
the bar held along the approach axis, no spin in flight, the wrist's angles at release and
catch in closed form, the same kernel names.
"""

from .constraints import (KERNEL_NAMES, ConstraintSet, catch_slip, inverse_dynamics, lambda_derivative,
                          regrasp_constraints, regrasp_module, release_separation)
from .motion import PHASES, PhaseMotion, RegraspMotion, RegraspTask, boundary_polynomial, regrasp_motion

__all__ = ["KERNEL_NAMES", "PHASES", "ConstraintSet", "PhaseMotion", "RegraspMotion", "RegraspTask",
           "boundary_polynomial", "catch_slip", "inverse_dynamics", "lambda_derivative", "regrasp_constraints",
           "regrasp_module", "regrasp_motion", "release_separation"]
