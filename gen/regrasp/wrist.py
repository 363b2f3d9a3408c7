"""The spherical wrist of a 6-axis arm, read off its symbolic kinematics (no numerics).

    from gen.regrasp.wrist import spherical_wrist
    wrist = spherical_wrist(arm)          # raises ValueError for other arms
    q4, q5 = wrist.point(b)               # Rz(q4) Ry(q5) e_z = b (in the wrist's frame F)
    q4, q5, q6 = wrist.euler(Y)           # Rz(q4) Ry(q5) Rz(s6 q6) = Y

An arm (:class:`gen.dynamics.ArmDynamics` with a 4 × 4 ``fk`` and a (6, 6) spatial
Jacobian) has a spherical wrist here when

- the tool origin ``p(q)`` does not depend on ``q4, q5, q6`` (``∂p/∂q_j ≡ 0``, j = 4…6,
  checked symbolically): the tool origin *is* the wrist centre (the PUMA 560's frame 6; a tool
  offset along the approach axis goes into the task's ``hold`` distance instead);
- at ``q = 0`` the joint axes ``k_j`` (the Jacobian's angular rows) satisfy ``k4 ⊥ k5``,
  ``k5 ⊥ k6``, ``k6 = s6 k4`` (s6 = ±1: joints 4 and 6 coaxial at rest, a proper Euler
  wrist), and the approach axis at rest ``R0 e_z = s_a k6`` (the tool's z is the last axis).

With the product of exponentials ``R(q) = e^{k̂1 q1} ⋯ e^{k̂6 q6} R0`` and the frame
``F = [k5 × k4, k5, k4]`` (so ``k4 = F e_z``, ``k5 = F e_y``):
``e^{k̂4 q4} e^{k̂5 q5} e^{k̂6 q6} = F Rz(q4) Ry(q5) Rz(s6 q6) Fᵀ``. With
``B(q1, q2, q3) = R(q1, q2, q3, 0, 0, 0)`` (so ``e^{k̂1 q1} e^{k̂2 q2} e^{k̂3 q3} = B R0ᵀ``):

- a tool orientation ``R*`` is reached by the ZYZ angles of ``Y = Fᵀ R0 Bᵀ R* R0ᵀ F``;
- an approach axis ``a*`` by ``Rz(q4) Ry(q5) e_z = b = s_a s6 Fᵀ R0 Bᵀ a*``:
  ``q4 = atan2(b_y, b_x)``, ``q5 = atan2(√(b_x² + b_y²), b_z)``.

Both take the branch ``sin q5 > 0``; ``sin q5 = 0`` is the wrist singularity (joints 4 and 6
coaxial), where q4 and q6 are not separately determined — the motion keeps
``sin q5 ≥ wrist_margin`` as a constraint (:mod:`gen.regrasp.spatial`).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy


@dataclass(frozen=True)
class SphericalWrist:
    """Exact constants of the wrist (module docstring): ``F`` (3, 3), ``R0`` (3, 3) the tool
    orientation at q = 0, ``s6``, ``s_a`` (±1), ``base`` (3, 3) ``B(q1, q2, q3)`` in the arm's
    joint symbols."""

    F: sympy.Matrix
    R0: sympy.Matrix
    s6: int
    s_a: int
    base: sympy.Matrix

    def frame3(self, R123):
        """``Fᵀ R0 Bᵀ``: maps a base-frame vector into the wrist's frame F, for ``R123 = B``
        evaluated at joints 1–3."""
        return self.F.T * self.R0 * R123.T

    @staticmethod
    def point(b):
        """``(q4, q5, sin q5)`` with ``Rz(q4) Ry(q5) e_z = b`` (b a unit 3-vector), branch sin q5 > 0."""
        s5 = sympy.sqrt(b[0] ** 2 + b[1] ** 2)
        return sympy.atan2(b[1], b[0]), sympy.atan2(s5, b[2]), s5

    def euler(self, Y):
        """``(q4, q5, q6, sin q5)`` with ``Rz(q4) Ry(q5) Rz(s6 q6) = Y``, branch sin q5 > 0."""
        s5 = sympy.sqrt(Y[0, 2] ** 2 + Y[1, 2] ** 2)
        return (sympy.atan2(Y[1, 2], Y[0, 2]), sympy.atan2(s5, Y[2, 2]),
                self.s6 * sympy.atan2(Y[2, 1], -Y[2, 0]), s5)


def _unit_sign(u, v):
    """+1 if u = v, −1 if u = −v, else 0 (exact 3-vectors)."""
    if all(sympy.simplify(a - b) == 0 for a, b in zip(u, v)):
        return 1
    if all(sympy.simplify(a + b) == 0 for a, b in zip(u, v)):
        return -1
    return 0


def spherical_wrist(arm) -> SphericalWrist:
    """The arm's :class:`SphericalWrist`, or ValueError saying which condition fails."""
    if arm.n != 6 or tuple(arm.fk_shape) != (4, 4) or tuple(arm.jacobian_shape) != (6, 6):
        raise ValueError(f"a spatial regrasp needs a 6-joint spatial arm (fk 4x4, Jacobian 6x6); got "
                         f"{arm.n} joints, fk shape {arm.fk_shape}")
    q = arm.q
    p = arm.fk[:3, 3]
    for j in (3, 4, 5):
        if any(sympy.expand(p[i].diff(q[j])) != 0 for i in range(3)):
            raise ValueError(f"the tool origin moves with joint {j + 1}: the spatial regrasp needs a spherical "
                             "wrist with the tool origin at the wrist centre (joints 4-6 axes meeting there; "
                             "put a tool offset along the approach axis into task.hold)")
    zero = {s: 0 for s in q}
    k = [sympy.Matrix([sympy.nsimplify(arm.jacobian[3 + i, j].xreplace(zero)) for i in range(3)]) for j in range(6)]
    for j, kj in enumerate(k[3:], start=4):
        if kj.free_symbols or sympy.simplify(kj.dot(kj) - 1) != 0:
            raise ValueError(f"joint {j}: not a revolute joint with a constant unit axis at q = 0")
    k4, k5, k6 = k[3], k[4], k[5]
    if sympy.simplify(k4.dot(k5)) != 0 or sympy.simplify(k5.dot(k6)) != 0:
        raise ValueError("the wrist's axes are not a proper Euler wrist: joint 5's axis must be perpendicular "
                         "to joints 4 and 6 at q = 0")
    s6 = _unit_sign(k6, k4)
    if s6 == 0:
        raise ValueError("the wrist's axes are not a proper Euler wrist: joints 4 and 6 must be coaxial at q = 0")
    R0 = arm.fk[:3, :3].xreplace(zero).applyfunc(sympy.nsimplify)
    s_a = _unit_sign(R0[:, 2], k6)
    if s_a == 0:
        raise ValueError("the tool's approach axis (z) is not joint 6's axis at q = 0")
    F = sympy.Matrix.hstack(k5.cross(k4), k5, k4)
    base = arm.fk[:3, :3].xreplace({q[3]: 0, q[4]: 0, q[5]: 0})
    return SphericalWrist(F, R0, s6, s_a, base)
