"""The hand's motion: a planar n-R arm (:func:`gen.dynamics.planar_arm`) driven along q(t).

World frame: the arm moves in the (x, y) plane, y up, gravity ``(0, −g, 0)``, z out of the
plane. The hand frame sits at the end effector (the tip of the last link, absolute angle
φ = q1 + … + qn): ``x′ = z`` (across the two fingers), ``y′ = (cos φ, sin φ, 0)`` (along the
fingers, continuing the last link), ``z′ = (−sin φ, cos φ, 0)`` (the pads' normal, the side a
counter-clockwise swing pushes). So ``ω′ = (φ̇, 0, 0)``, ``ω̇′ = (φ̈, 0, 0)``,
``a′ = (0, a·y′, a·z′)`` and ``g′ = (0, −g sin φ, −g cos φ)``.

The joint angles q_i(t) of the spec, their first and second time derivatives (exact, by
sympy), the end effector's position, velocity ``J q̇`` and acceleration ``J q̈ + J̇ q̇`` are
returned as ordered definitions, so the kernels share them (one CSE per kernel).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..dynamics import Link, planar_arm
from ..symbols import symbol


@dataclass(frozen=True)
class HandMotion:
    """``definitions``: ordered ``(symbol, expr)`` pairs (joint motion, then end effector);
    ``pose`` (9,): (x, y, φ, ẋ, ẏ, ẍ, ÿ, φ̇, φ̈) of the end effector in the world frame;
    ``hand`` (12,): (a′, ω′, ω̇′, g′) in hand components (:data:`gen.throw.ball.HAND_NAMES`
    order); ``frame``: (y′, z′) as world 3-vectors; ``params``: the link-length symbols
    with their defaults; ``time``: the symbol t."""

    definitions: tuple
    pose: tuple
    hand: tuple
    frame: tuple
    params: dict
    time: sympy.Symbol


def hand_motion(links, joints, time: sympy.Symbol, gravity: sympy.Symbol) -> HandMotion:
    """The hand motion of a planar arm with link lengths ``links`` (floats) along the joint
    expressions ``joints`` (sympy, in ``time`` and parameters)."""
    arm = planar_arm([Link(length=float(length)) for length in links])
    n = arm.n
    qdd = tuple(symbol(f"qdd{i + 1}") for i in range(n))
    defs = []
    for q, qd, a, expr in zip(arm.q, arm.qd, qdd, joints):
        rate = sympy.diff(expr, time)
        defs += [(q, expr), (qd, rate), (a, sympy.diff(rate, time))]
    x, y, phi = arm.fk[0], arm.fk[1], arm.fk[2]
    J = arm.jacobian[:2, :]
    qd_vec, qdd_vec = sympy.Matrix(arm.qd), sympy.Matrix(qdd)
    J_dot = sum((J.diff(q) * qd for q, qd in zip(arm.q, arm.qd)), sympy.zeros(2, n))
    vel = J * qd_vec
    acc = J * qdd_vec + J_dot * qd_vec
    phi_d = sum(arm.qd, sympy.S.Zero)
    phi_dd = sum(qdd, sympy.S.Zero)
    names = ("ee_x", "ee_y", "ee_phi", "ee_vx", "ee_vy", "ee_ax", "ee_ay", "ee_phid", "ee_phidd")
    pose = tuple(symbol(nm) for nm in names)
    defs += list(zip(pose, (x, y, phi, vel[0], vel[1], acc[0], acc[1], phi_d, phi_dd)))
    c, s = sympy.cos(pose[2]), sympy.sin(pose[2])
    e_y = sympy.Matrix([c, s, 0])
    e_z = sympy.Matrix([-s, c, 0])
    a_w = sympy.Matrix([pose[5], pose[6], 0])
    zero = sympy.S.Zero
    hand = (zero, (a_w.T * e_y)[0], (a_w.T * e_z)[0],
            pose[7], zero, zero,
            pose[8], zero, zero,
            zero, -gravity * s, -gravity * c)
    lengths = {s_: v for s_, v in arm.params.items() if s_.name.startswith("l") and s_ in arm.fk.free_symbols}
    return HandMotion(tuple(defs), pose, hand, (e_y, e_z), lengths, time)
