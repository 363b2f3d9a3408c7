"""Inverse dynamics of a revolute DH arm by the recursive Newton–Euler algorithm, as named
definitions (Craig, *Introduction to Robotics*, §6.5; Corke's ``rne_dh``).

    from gen.dynamics.newton_euler import dh_newton_euler_arm, inverse_dynamics
    ne = dh_newton_euler_arm(rows, arm)            # rows: the DH rows arm was built from
    tau = inverse_dynamics(ne, q, qd, qdd)         # n expressions: M q̈ + C q̇ + G + Γ

Why: the expanded ``M q̈ + C q̇ + G`` of a 6-axis arm with symbolic parameters has tens of
thousands of operations (the PUMA 560's C alone ≈ 36 000), and a generator that substitutes
it at several states, differentiates it and CSEs it pays for every one. The recursion is
O(n) with a few dozen operations per link; written as definitions (``define``) each
intermediate is one small expression in earlier ones.

Conventions (those of :func:`gen.dynamics.dh_arm`, so the torques are the same functions of
(q, q̇, q̈, p) as its ``M q̈ + C q̇ + G + Γ``): standard DH ``T_i = Rz(θ_i) Tz(d_i) Tx(a_i)
Rx(α_i)``, ``θ_i = q_i + offset_i``; joint i turns about ``z_{i−1}``; link i's centre of mass
at ``r_i`` in frame i, its inertia tensor about the COM in frame i's axes; gravity ``−g z_0``.
Every vector of link i is in frame i's coordinates. With ``R_i = Rz(θ_i) Rx(α_i)`` (frame i
in frame i−1), ``p_i = R_iᵀ (o_i − o_{i−1}) = (a_i, d_i sin α_i, d_i cos α_i)`` and ``z = e_z``:

    ω_i  = R_iᵀ (ω_{i−1} + z q̇_i)
    ω̇_i  = R_iᵀ (ω̇_{i−1} + z q̈_i + ω_{i−1} × z q̇_i)
    v̇_i  = R_iᵀ v̇_{i−1} + ω̇_i × p_i + ω_i × (ω_i × p_i),     v̇_0 = g z (gravity as a base acceleration)
    per body b of link i (the link, and on the last link any payload): COM acceleration
    a_b = v̇_i + ω̇_i × r_b + ω_i × (ω_i × r_b), F_b = m_b a_b, N_b = I_b ω̇_i + ω_i × I_b ω_i
    f_i  = Σ_b F_b + R_{i+1} f_{i+1}                             (force of link i−1 on link i)
    n_i  = Σ_b (N_b + (p_i + r_b) × F_b) + R_{i+1} n_{i+1} + p_i × R_{i+1} f_{i+1}   (about o_{i−1})
    τ_i  = n_i · R_iᵀ z + Γ_i,   R_iᵀ z = (0, sin α_i, cos α_i)

``define(name, expr)``: how an intermediate becomes a value (default: the expression itself,
so the result is a plain tree); the regrasp path passes a function that appends a named
definition and returns its symbol. Names are ``<prefix><quantity><link>_<axis>``; constants
and symbols are never wrapped. Revolute joints only.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy


@dataclass(frozen=True)
class Body:
    """A rigid body fixed to a link: ``mass``, ``com`` (3) in the link's frame, ``inertia`` a
    (3, 3) sympy Matrix about the COM in the link frame's axes."""

    mass: object
    com: tuple
    inertia: sympy.Matrix


@dataclass(frozen=True)
class NewtonEulerArm:
    """The data of the recursion: per joint ``(a, d, alpha, offset)`` (``geometry``) and the
    link's :class:`Body` (``bodies``), the gravity ``g`` (along −z_0), the friction ``Γ``
    (n, 1) in the arm's ``qd`` symbols (``arm_qd``)."""

    geometry: tuple
    bodies: tuple
    g: object
    friction: sympy.Matrix
    arm_qd: tuple

    @property
    def n(self) -> int:
        return len(self.geometry)


def dh_newton_euler_arm(rows, arm) -> NewtonEulerArm:
    """The recursion's data of ``arm`` (:func:`gen.dynamics.dh_arm` of ``rows``, e.g.
    :func:`gen.dynamics.presets.puma560`): lengths ``a{i}``, ``d{i}``, COM ``rc{x,y,z}{i}``,
    masses ``m{i}``, inertias ``Ixx{i}`` … (``Ixy{i}`` … when given) and ``g`` are the arm's
    parameter symbols where it has them (a length or COM coordinate it does not have is the
    row's constant); the friction is the arm's. ValueError for a prismatic row, a mass or
    inertia entry the arm has no parameter for (an arm built with ``numeric=True``), or a
    row count that is not the arm's."""
    rows = list(rows)
    if len(rows) != arm.n:
        raise ValueError(f"{len(rows)} DH rows for a {arm.n}-joint arm")
    by_name = {s.name: s for s in arm.params}

    def constant(name, value):
        return by_name[name] if name in by_name else sympy.nsimplify(value)

    def required(name):
        if name not in by_name:
            raise ValueError(f"the arm has no parameter {name} (the recursion reads the masses, inertias and g "
                             "from the arm's parameters; build it without numeric=True)")
        return by_name[name]

    geometry, bodies = [], []
    for i, row in enumerate(rows, start=1):
        if row.prismatic:
            raise ValueError(f"joint {i}: the Newton–Euler path handles revolute joints only")
        geometry.append((constant(f"a{i}", row.a), constant(f"d{i}", row.d), sympy.sympify(row.alpha),
                         sympy.sympify(row.offset)))
        com = tuple(constant(f"rc{axis}{i}", c) for axis, c in zip("xyz", row.com))
        ixx, iyy, izz = (required(f"{k}{i}") for k in ("Ixx", "Iyy", "Izz"))
        ixy, ixz, iyz = (by_name.get(f"{k}{i}", sympy.S.Zero) for k in ("Ixy", "Ixz", "Iyz"))
        inertia = sympy.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        bodies.append(Body(required(f"m{i}"), com, inertia))
    return NewtonEulerArm(tuple(geometry), tuple(bodies), required("g"), arm.friction, tuple(arm.qd))


def _is_signed_atom(e) -> bool:
    """A number, a symbol or minus a symbol: not worth a definition."""
    return e.is_Atom or (e.is_Mul and len(e.args) == 2 and e.args[0] is sympy.S.NegativeOne and e.args[1].is_Atom)


def _cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _add(*vectors):
    return tuple(sympy.Add(*parts) for parts in zip(*vectors))


def _matvec(M, v):
    return tuple(sympy.Add(*[M[i, j] * v[j] for j in range(3)]) for i in range(3))


def inverse_dynamics(ne: NewtonEulerArm, q, qd, qdd, *, define=None, prefix="ne_", payload=()) -> list:
    """The joint torques (n expressions) ``M(q) q̈ + C(q, q̇) q̇ + G(q) + Γ(q̇)`` of ``ne``'s arm
    at ``q``, ``qd``, ``qdd`` (n-sequences of symbols or expressions), with ``payload`` (a
    sequence of :class:`Body`, in the last link's frame) rigidly held by the last link.
    ``define``, ``prefix``: see the module docstring."""
    define = define or (lambda name, expr: expr)
    n = ne.n

    def vec(name, exprs):
        out = []
        for axis, e in zip("xyz", exprs):
            e = sympy.sympify(e)
            out.append(e if _is_signed_atom(e) else define(f"{prefix}{name}_{axis}", e))
        return tuple(out)

    zero = (sympy.S.Zero,) * 3
    w, wd, vd = zero, zero, (sympy.S.Zero, sympy.S.Zero, ne.g)
    frames, forces = [], []
    for i in range(n):
        a, d, alpha, offset = ne.geometry[i]
        ca, sa = sympy.cos(alpha), sympy.sin(alpha)
        theta = q[i] + offset
        c = define(f"{prefix}c{i + 1}", sympy.cos(theta))
        s = define(f"{prefix}s{i + 1}", sympy.sin(theta))

        def rot_t(v):  # R_iᵀ v with R_i = Rz(θ) Rx(α)
            x, y = c * v[0] + s * v[1], -s * v[0] + c * v[1]
            return (x, ca * y + sa * v[2], -sa * y + ca * v[2])

        p = (a, d * sa, d * ca)
        w_prev = w
        w = vec(f"w{i + 1}", rot_t((w_prev[0], w_prev[1], w_prev[2] + qd[i])))
        wxz = _cross(w_prev, (0, 0, qd[i]))
        wd = vec(f"wd{i + 1}", rot_t((wd[0] + wxz[0], wd[1] + wxz[1], wd[2] + qdd[i] + wxz[2])))
        vd = vec(f"vd{i + 1}", _add(rot_t(vd), _cross(wd, p), _cross(w, _cross(w, p))))
        F_sum, N_sum = zero, zero
        for k, body in enumerate((ne.bodies[i],) + (tuple(payload) if i == n - 1 else ())):
            tag = f"{i + 1}" if k == 0 else f"{i + 1}p{k}"
            r = body.com
            acc = vec(f"ac{tag}", _add(vd, _cross(wd, r), _cross(w, _cross(w, r))))
            F = vec(f"F{tag}", tuple(body.mass * e for e in acc))
            Iw = _matvec(body.inertia, w)
            N = _add(_matvec(body.inertia, wd), _cross(w, Iw))
            arm_r = tuple(p[j] + r[j] for j in range(3))
            N_sum = _add(N_sum, N, _cross(arm_r, F))
            F_sum = _add(F_sum, F)
        frames.append((c, s, ca, sa, p))
        forces.append((vec(f"Fs{i + 1}", F_sum), vec(f"Ns{i + 1}", N_sum)))

    tau = [None] * n
    f_next, n_next = zero, zero  # of link i+1 on … in frame i+1; nothing beyond the last link
    for i in range(n - 1, -1, -1):
        F_sum, N_sum = forces[i]
        if i < n - 1:
            c, s, ca, sa, _ = frames[i + 1]

            def rot(v, c=c, s=s, ca=ca, sa=sa):  # R_{i+1} v
                y, z = ca * v[1] - sa * v[2], sa * v[1] + ca * v[2]
                return (c * v[0] - s * y, s * v[0] + c * y, z)

            Rf, Rn = rot(f_next), rot(n_next)
        else:
            Rf, Rn = zero, zero
        p = frames[i][4]
        f_i = vec(f"f{i + 1}", _add(F_sum, Rf))
        n_i = vec(f"n{i + 1}", _add(N_sum, Rn, _cross(p, Rf)))
        _, _, ca, sa, _ = frames[i]
        tau[i] = n_i[1] * sa + n_i[2] * ca
        f_next, n_next = f_i, n_i
    friction = ne.friction.xreplace(dict(zip(ne.arm_qd, qd)))
    return [tau[i] + friction[i] for i in range(n)]
