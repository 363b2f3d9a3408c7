"""The symbolic contact-dynamics model of a ``contact_dynamics:`` spec (Robotics 2010, chapter A, eqs. (41)–(49)).

Generalised coordinates ``ξ = (q1…qn, x_o, y_o[, th_o])`` (arm joints, then the free body's
position and, for a rotating disc, its angle), velocities ``ν = (qd1…qdn, xd_o, yd_o[, thd_o])``;
the state is ``(ξ, ν)``. Equations of motion

    M(ξ) ν̇ + h(ξ, ν) = τ̄ + Jᵀ F,    M = diag(M_q, m_o, m_o[, I_o]),   τ̄ = (τ, 0, 0[, 0]),

with the arm's ``M_q``, ``h_q = C q̇ + G + Γ`` from :func:`gen.dynamics.planar_arm` and
``h_O = (−f_x, m_o g − f_y[, 0])`` (gravity along −y, the applied force ``f``). Contact k
(m contacts) has a normal ``n_k`` and tangent ``t_k = (n_y, −n_x)``; the relative velocity of
its two points is ``v_rel``, ``v_nk = n_k·v_rel``, ``v_tk = t_k·v_rel``, and ``J`` (2m, N)
stacks the rows ``∂v_n/∂ν`` then ``∂v_t/∂ν`` (eq. (46)): ``J = [[J_n, W_nᵀ], [J_t, W_tᵀ]]``.
A positive ``F_nk`` pushes the contact apart; ``F_tk`` acts along ``t_k`` on the first point.

* ``hand_on_face``: the arm's tip ``p(q)`` on a face of the box (outward normal ``n``):
  ``v_rel = J_tip q̇ − (ẋ_o, ẏ_o)``; gap ``n·(p − c_o) − half size``; face coordinate
  ``s = t·(p − c_o) + half length`` in ``[0, face length]`` (the notes' l for the top face).
* joint limits ``q_min ≤ q_j ≤ q_max`` (contacts ``q<j>_min``, ``q<j>_max``, μ = 0): the
  normal row is ``±q̇_j``, the tangential row zero, the gap ``±(q_j − bound)``.
* ``body_on_ground``: the body's lowest point ``c_o − d n`` on the line ``n·p = height·cos α``
  (d = h/2 for a box, r for a disc): ``v_rel = v_o + θ̇ ẑ × (−d n)``; gap ``n·c_o − c − d``.

Then ``A = J M⁻¹ Jᵀ`` (eq. (47)), ``a₀ = J M⁻¹ (τ̄ − h) + J̇ ν`` (eq. (48)), ``K = A Δt`` and
``b = J ν + a₀ Δt`` (eq. (49)), and the velocity update ``ν⁺ = ν + Δt M⁻¹ (τ̄ − h + Jᵀ F)``.
The Delassus matrix of a subset of the contacts is the submatrix of ``A`` on their rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..dynamics import Link, planar_arm
from ..symbols import symbol

FACE_NORMALS = {"top": (0, 1), "bottom": (0, -1), "right": (1, 0), "left": (-1, 0)}


@dataclass(frozen=True)
class ContactModel:
    """Everything the kernels print. Symbols: ``xi``, ``nu`` (N each), ``tau`` (n), ``F`` (2m);
    ``params``: symbol → default in the order of p; ``definitions``: ordered ``(symbol, expr)``
    (mass-matrix entries and their inverse); matrices: ``M`` (N, N), ``Minv`` (N, N), ``h`` (N),
    ``J`` (2m, N), ``Jdot_nu`` (2m), ``gaps`` (m), ``face`` (m), ``hand`` (4: tip x, y, ẋ, ẏ),
    ``hand_jacobian`` (2, n), ``arm_gravity`` (n); ``dt``: the Δt symbol."""

    n_arm: int
    n_body: int
    xi: tuple
    nu: tuple
    tau: tuple
    F: tuple
    params: dict
    definitions: tuple
    M: sympy.Matrix
    Minv: sympy.Matrix
    h: sympy.Matrix
    J: sympy.Matrix
    Jdot_nu: sympy.Matrix
    gaps: sympy.Matrix
    face: sympy.Matrix
    face_length: tuple
    hand: sympy.Matrix | None
    hand_jacobian: sympy.Matrix | None
    arm_gravity: sympy.Matrix | None
    dt: sympy.Symbol
    contacts: tuple
    mu: tuple  # the μ parameter of each contact (None: a joint limit, frictionless)
    kinds: tuple

    @property
    def N(self) -> int:
        return self.n_arm + self.n_body

    @property
    def m(self) -> int:
        return len(self.contacts)


def _param(params: dict, name: str, value: float) -> sympy.Symbol:
    s = symbol(name)
    if s in params:
        raise ValueError(f"parameter {name} defined twice")
    params[s] = float(value)
    return s


def contact_model(problem) -> ContactModel:
    """The model of a :class:`gen.spec.contactdyn.ContactProblem` (module docstring)."""
    params: dict = {}
    definitions = []
    if problem.arm is not None:
        arm = planar_arm([Link(*link) for link in problem.arm.links], gravity=problem.gravity)
        n = arm.n
        used = set().union(*(e.free_symbols for e in (*arm.M, *arm.C, *arm.G, *arm.friction, *arm.fk)))
        for s, v in arm.params.items():
            if s in used:
                params[s] = float(v)
        g = symbol("g")
        if g not in params:
            params[g] = float(problem.gravity)
        q, qd = arm.q, arm.qd
    else:
        n, q, qd = 0, (), ()
        g = _param(params, "g", problem.gravity)
    body = problem.body
    m_o = _param(params, "m_o", body.mass)
    if body.shape == "box":
        w_o, h_o = _param(params, "w_o", body.width), _param(params, "h_o", body.height)
    else:
        r_o = _param(params, "r_o", body.radius)
    I_o = _param(params, "I_o", body.inertia) if body.rotates else None
    f_x, f_y = _param(params, "f_x", body.force[0]), _param(params, "f_y", body.force[1])
    x_o, y_o, xd_o, yd_o = symbol("x_o"), symbol("y_o"), symbol("xd_o"), symbol("yd_o")
    body_xi, body_nu = [x_o, y_o], [xd_o, yd_o]
    if body.rotates:
        th_o, thd_o = symbol("th_o"), symbol("thd_o")
        body_xi.append(th_o)
        body_nu.append(thd_o)
    xi, nu = tuple(q) + tuple(body_xi), tuple(qd) + tuple(body_nu)
    N = len(xi)

    # Mass matrix and its inverse, through named entries so the printed kernels stay small.
    nb = len(body_xi)
    M = sympy.zeros(N, N)
    Minv = sympy.zeros(N, N)
    if n:
        Mq_sym = sympy.zeros(n, n)
        for i in range(n):
            for j in range(i, n):
                s = symbol(f"Mq_{i + 1}_{j + 1}")
                definitions.append((s, arm.M[i, j]))
                Mq_sym[i, j] = Mq_sym[j, i] = s
        inv = Mq_sym.inv(method="LU") if n > 1 else sympy.Matrix([[1 / Mq_sym[0, 0]]])
        for i in range(n):
            for j in range(i, n):
                s = symbol(f"Mqi_{i + 1}_{j + 1}")
                definitions.append((s, sympy.cancel(inv[i, j])))
                Minv[i, j] = Minv[j, i] = s
                M[i, j] = M[j, i] = Mq_sym[i, j]
    for k in range(nb):
        mass = I_o if k == 2 else m_o
        M[n + k, n + k] = mass
        Minv[n + k, n + k] = 1 / mass
    h_arm = (arm.C * sympy.Matrix(qd) + arm.G + arm.friction) if n else sympy.zeros(0, 1)
    h_body = [-f_x, m_o * g - f_y] + ([sympy.S.Zero] if body.rotates else [])
    h = sympy.Matrix(list(h_arm) + h_body)

    tip = sympy.Matrix(arm.fk[:2]) if n else None
    Jtip = arm.jacobian[:2, :] if n else None
    v_tip = Jtip * sympy.Matrix(qd) if n else None
    v_o = sympy.Matrix([xd_o, yd_o])
    c_o = sympy.Matrix([x_o, y_o])

    vn, vt, gaps, face, lengths, mus, names = [], [], [], [], [], [], []
    for c in problem.contacts:
        mu = _param(params, f"mu_{c.name}", c.mu)
        if c.kind == "hand_on_face":
            nx, ny = FACE_NORMALS[c.face]
            normal = sympy.Matrix([nx, ny])
            tangent = sympy.Matrix([ny, -nx])
            half_n = h_o / 2 if c.face in ("top", "bottom") else w_o / 2
            half_t = w_o / 2 if c.face in ("top", "bottom") else h_o / 2
            rel = v_tip - v_o
            gaps.append((normal.T * (tip - c_o))[0] - half_n)
            face.append((tangent.T * (tip - c_o))[0] + half_t)
            lengths.append(float(body.width if c.face in ("top", "bottom") else body.height))
        else:
            alpha = _param(params, f"alpha_{c.name}", c.angle)
            height = _param(params, f"y0_{c.name}", c.height)
            normal = sympy.Matrix([-sympy.sin(alpha), sympy.cos(alpha)])
            tangent = sympy.Matrix([sympy.cos(alpha), sympy.sin(alpha)])
            d = h_o / 2 if body.shape == "box" else r_o
            rel = v_o
            if body.rotates:
                r_vec = -d * normal
                rel = rel + thd_o * sympy.Matrix([-r_vec[1], r_vec[0]])
            gaps.append((normal.T * c_o)[0] - height * sympy.cos(alpha) - d)
            face.append((tangent.T * c_o)[0])
            lengths.append(0.0)  # unbounded
        vn.append((normal.T * rel)[0])
        vt.append((tangent.T * rel)[0])
        mus.append(mu)
        names.append(c.name)
    if problem.arm is not None:  # joint limits: frictionless one-sided constraints on q_j
        for j in range(n):
            for side, bound, sign in (("min", problem.arm.q_min[j], 1), ("max", problem.arm.q_max[j], -1)):
                if bound is None:
                    continue
                limit = _param(params, f"q{j + 1}_{side}", bound)
                vn.append(sign * qd[j])
                vt.append(sympy.S.Zero)
                gaps.append(sign * (q[j] - limit))
                face.append(q[j])
                lengths.append(0.0)
                mus.append(None)
                names.append(f"q{j + 1}_{side}")
    v = sympy.Matrix(vn + vt)
    J = v.jacobian(sympy.Matrix(nu))
    Jnu = J * sympy.Matrix(nu)
    Jdot_nu = Jnu.jacobian(sympy.Matrix(xi)) * sympy.Matrix(nu)  # ξ̇ = ν
    Jdot_nu = Jdot_nu.applyfunc(sympy.expand)
    dt = _param(params, "dt", problem.dt)
    tau = tuple(symbol(f"tau{i + 1}") for i in range(n))
    F = tuple(symbol(f"Fn_{name}") for name in names) + tuple(symbol(f"Ft_{name}") for name in names)
    hand = (sympy.Matrix(list(tip) + list(v_tip)) if n else None)
    gq = arm.G if n else None
    return ContactModel(n, nb, xi, nu, tau, F, params, tuple(definitions), M, Minv, h, J, Jdot_nu,
                        sympy.Matrix(gaps), sympy.Matrix(face), tuple(lengths), hand, Jtip, gq, dt,
                        tuple(names), tuple(mus), tuple(c.kind for c in problem.contacts)
                        + ("joint_limit",) * (len(names) - len(problem.contacts)))
