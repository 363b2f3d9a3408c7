"""The rolling constraint of a ball between two fingers, from the spine's contact equations.

The ball (radius ``a``) touches two flat finger pads at two points a distance ``s`` apart
across the fingers (hand x′ axis); it rolls along the fingers (hand y′ axis) and the pads'
common normal is z′. Each contact is a sphere rolling on a plane, for which Montana's
equations (:func:`gen.contact.contact_equations`, object-relative convention) give the
contact point's velocity on the finger plane from the ball's angular velocity relative to the
finger, in that contact's frame::

    (ẋ_f, ẏ_f) = B ω_c,    B = [[0, a, 0], [−a, 0, 0]]     (no dependence on ψ or the chart)

and, the finger being flat, the ball's centre moves with the contact point. Contact i's frame
is the pad frame tilted about y′ so that its normal points from the contact to the centre,
``n_i = (∓s/2, 0, d)/a`` with ``d = √(a² − s²/4)``. Requiring both contacts to carry the same
centre velocity ``(0, ẏ, 0)`` fixes the relative angular velocity: ``ω_rel = (−ẏ/d, 0, 0)``
(no spin about y′ or z′), so the ball rolls about x′ with the rolling radius ``d`` (``d = a``
when ``s = 0``: a ball on one pad).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..contact import contact_equations
from ..geometry import surface_forms
from ..geometry.kinds import SURFACE_KINDS


@dataclass(frozen=True)
class RollingConstraint:
    """``omega_rel = axis · ẏ``: the ball's angular velocity relative to the hand (hand frame)
    per unit rolling speed ẏ; ``radius``: the rolling radius d (the centre's height above the
    pads' plane); ``montana``: the 2×3 map B of one sphere-on-plane contact (from the spine)."""

    axis: sympy.Matrix
    radius: sympy.Expr
    montana: sympy.Matrix


def sphere_on_plane_map(a: sympy.Symbol) -> sympy.Matrix:
    """B (2, 3): the contact point's velocity on a flat finger from the relative angular
    velocity (ω_x, ω_y, ω_z) of a ball of radius ``a``, by :func:`gen.contact.contact_equations`
    (rolling contact, object relative to finger). Raises ValueError if it depends on the
    contact state (it does not for a sphere on a plane)."""
    xf, yf, u, v, psi = (sympy.Symbol(n, real=True) for n in ("x_f", "y_f", "u_o", "v_o", "psi"))
    plane = SURFACE_KINDS["plane"].build(xf, yf, {}, "finger")
    ball = SURFACE_KINDS["sphere"].build(u, v, {"radius": a}, "ball")
    contact = contact_equations("f", surface_forms(plane), surface_forms(ball), psi, "rolling", False, sign=-1)
    B = contact.fields[:2, :]
    if B.free_symbols - {a}:
        raise ValueError(f"the sphere-on-plane rolling map depends on the contact state: {B}")
    return B


def two_finger_rolling(a: sympy.Expr, spacing: sympy.Expr) -> RollingConstraint:
    """The rolling constraint of a ball of radius ``a`` on two pads whose contact points are
    ``spacing`` apart along x′ (module docstring). Solved symbolically; exact. Unique for a
    spacing > 0 (a symbol counts as one); for spacing 0 the free spin about the normal is 0."""
    rho = sympy.Symbol("rho", positive=True)  # the sphere radius Montana's map is built with
    B = sphere_on_plane_map(rho).subs(rho, a)
    c = spacing / 2
    d = sympy.sqrt(a ** 2 - c ** 2)
    w = sympy.Matrix(sympy.symbols("w_x w_y w_z", real=True))
    yd = sympy.Symbol("yd_roll", real=True)
    equations = []
    for side in (1, -1):
        n = sympy.Matrix([-side * c, 0, d]) / a      # contact → centre
        e_y = sympy.Matrix([0, 1, 0])
        e_x = e_y.cross(n)                            # (e_x, e_y, n) right-handed
        R = sympy.Matrix.hstack(e_x, e_y, n)          # contact frame → hand frame
        centre = R[:, :2] * (B * (R.T * w))
        equations += list(centre - sympy.Matrix([0, yd, 0]))
    solution = sympy.solve(equations, list(w), dict=True)
    if len(solution) != 1:
        raise ValueError(f"the two-finger rolling constraint has no solution: {solution}")
    # With spacing 0 both contacts coincide and the spin about the pad normal is left free;
    # nothing excites it (an isotropic ball, no torque about the normal), so it is 0.
    omega = sympy.Matrix([sympy.simplify(solution[0].get(s, 0)) for s in w])
    axis = (omega / yd).applyfunc(sympy.simplify)
    return RollingConstraint(axis, d, B)
