"""The ball in the moving hand frame (docs/theory.md §12): rolling along the fingers.

Hand frame (x′, y′, z′): x′ across the two fingers, y′ along them, z′ the pads' normal. The
ball's centre is ``r′ = (0, y, d)`` (d the rolling radius of :mod:`gen.throw.rolling`), so
``ṙ′ = (0, ẏ, 0)``, ``r̈′ = (0, ÿ, 0)``. With the hand's origin acceleration ``a′``, angular
velocity ``ω′`` and angular acceleration ``ω̇′`` and gravity ``g′``, all in hand components,
Newton's law in the hand frame is

    m r̈′ = F′ + m A,   A = g′ − a′ − ω̇′ × r′ − ω′ × (ω′ × r′) − 2 ω′ × ṙ′

(the notes' equation plus the Euler term ω̇′ × r′, which vanishes only for a constant ω′),
F′ the total contact force of the two fingers. The ball rolls without slipping,
``ω_ball = ω′ + k ẏ`` with ``k = (−1/d, 0, 0)``; about the rolling axis x′ through the centre
both contacts sit at ``(·, 0, −d)``, so the contact torque is ``d F′_y`` and Euler's equation
for the solid sphere (``I = 2/5 m a²``) gives ``I (ω̇′_x + k_x ÿ) = d F′_y`` (the gyroscopic
term ``ω′ × k ẏ`` has no x′ component). Solved for ÿ and F′::

    ÿ   = (m A_y + (I/d) ω̇′_x) / (m + I/d²)
    F′  = (−m A_x, m ÿ − m A_y, −m A_z) = (lateral, tangential, normal N)

Spinning rail check (ω′ = (0, 0, ω) constant, no other motion, d = a): ÿ = (5/7) ω² y.
The split of F′ between the two fingers (which balances the torques about y′ and z′) is not
computed; the ball leaves the pads when N reaches 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..symbols import symbol
from .rolling import RollingConstraint

INERTIA_FACTOR = sympy.Rational(2, 5)  # a solid sphere: I = 2/5 m a²
HAND_NAMES = ("acc_x", "acc_y", "acc_z", "omega_x", "omega_y", "omega_z",
              "omegad_x", "omegad_y", "omegad_z", "grav_x", "grav_y", "grav_z")


@dataclass(frozen=True)
class BallModel:
    """Symbols and results of the ball in the hand.

    ``state`` = (y, y_dot); ``hand`` = the 12 hand-frame symbols of :data:`HAND_NAMES`
    (a′, ω′, ω̇′, g′); ``accel`` = ÿ; ``force`` = (F_lat, F_t, N) (3, 1); ``apparent`` = A (3, 1);
    ``rolling`` the constraint used; ``mass``, ``radius``: the symbols m, a.
    """

    state: tuple
    hand: tuple
    accel: sympy.Expr
    force: sympy.Matrix
    apparent: sympy.Matrix
    rolling: RollingConstraint
    mass: sympy.Symbol
    radius: sympy.Symbol


def ball_in_hand(mass: sympy.Symbol, radius: sympy.Symbol, rolling: RollingConstraint) -> BallModel:
    """Derive ÿ and the contact force of the module docstring (exact, symbolic)."""
    y, yd = symbol("y"), symbol("y_dot")
    hand = tuple(symbol(n) for n in HAND_NAMES)
    acc, omega, omegad, grav = (sympy.Matrix(hand[i:i + 3]) for i in range(0, 12, 3))
    d = rolling.radius
    k = rolling.axis
    if list(k[1:]) != [0, 0]:
        raise ValueError(f"expected rolling about x′, got the axis {list(k)}")
    r = sympy.Matrix([0, y, d])
    rd = sympy.Matrix([0, yd, 0])
    A = grav - acc - omegad.cross(r) - omega.cross(omega.cross(r)) - 2 * omega.cross(rd)
    inertia = INERTIA_FACTOR * mass * radius ** 2
    ydd, f_t = sympy.symbols("ydd f_t", real=True)
    solved = sympy.solve([sympy.Eq(mass * ydd, f_t + mass * A[1]),                 # Newton along y′
                          sympy.Eq(inertia * (omegad[0] + k[0] * ydd), d * f_t)],  # Euler about x′
                         [ydd, f_t], dict=True)[0]
    accel = sympy.simplify(solved[ydd])
    force = sympy.Matrix([-mass * A[0], sympy.simplify(solved[f_t]), -mass * A[2]])
    return BallModel((y, yd), hand, accel, force, A, rolling, mass, radius)
