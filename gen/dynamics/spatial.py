"""Spatial serial arm: dynamics from POE twists or DH parameters (docs/theory.md §11).

Conventions (Murray, Li & Sastry ch. 2–4): a twist is ``ξ = (v, ω)`` (linear part first);
a revolute joint with unit axis ω through the point r has ``ξ = (−ω × r, ω)``, a prismatic
joint with unit direction v has ``ξ = (v, 0)``. Link i's centre-of-mass frame is
``g_sl_i(q) = e^{ξ̂_1 q_1} ⋯ e^{ξ̂_i q_i} g_sl_i(0)`` and the tool frame
``g_st(q) = e^{ξ̂_1 q_1} ⋯ e^{ξ̂_n q_n} g_st(0)``.

Dynamics: the body Jacobian of link frame i has columns
``ξ_j^† = Ad⁻¹_{(e^{ξ̂_j q_j} ⋯ e^{ξ̂_i q_i} g_sl_i(0))} ξ_j`` for j ≤ i (0 for j > i), the
generalised inertia is ``𝓜_i = diag(m_i 1₃, 𝓘_i)`` (𝓘_i about the COM, in the COM frame's
axes), ``M = Σ_i J_iᵀ 𝓜_i J_i``; ``C`` from the Christoffel symbols of ``M``; ``G = ∂V/∂q``
with ``V = Σ_i m_i g (up · p_ci)``, gravity ``−g·up``; friction ``b q̇ (+ fc tanh(q̇/ε))``.

How: by default (``method="fast"``) every entry is computed as an exact polynomial in the
joints' cosines and sines by :mod:`gen.dynamics.bodyjac`; ``method="expand"`` works on sympy
trees and expands/trigsimps small entries (``trig_ops``), the earlier path.

Kinematics: ``fk`` is the 4×4 homogeneous tool pose ``g_st(q)``; ``jacobian`` (6, n) the
geometric Jacobian of the tool frame in base coordinates, rows ``(ṗ_x, ṗ_y, ṗ_z, ω_x, ω_y,
ω_z)`` — the velocity of the tool origin and the (spatial) angular velocity, ``[ṗ; ω] = J q̇``.

Parameters (the generated ``p`` vector): first, with :func:`dh_arm` only, for each link i the
DH lengths ``a_i, d_i`` and COM offset ``rcx_i, rcy_i, rcz_i``; then for each link i ``m_i``, the inertia
``Ixx_i, Iyy_i, Izz_i`` (then ``Ixy_i, Ixz_i, Iyz_i`` when six values are given), ``b_i``
(then ``fc_i`` with ``coulomb=True``); then ``g``, ``eps_c`` (``coulomb=True``), the gains
``kp1…kpn, kd1…kdn``. As in :mod:`gen.dynamics.planar`, a Python number becomes a parameter
and a sympy constant is inlined. Twists, rest frames, DH angles α_i and joint offsets are
inlined constants (exact where given as floats with short decimal forms).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from . import bodyjac
from .lagrange import (SMALL_OPS, ArmDynamics, Parameters, assemble, friction_vector,
                       gain_parameters, joint_symbols, small_trigsimp)


@dataclass(frozen=True)
class SpatialLink:
    """Mass properties of one link: ``inertia`` (Ixx, Iyy, Izz) or (Ixx, Iyy, Izz, Ixy, Ixz, Iyz)
    about the COM in the axes of the link's COM frame — the entries of the inertia tensor
    (so ``Ixy`` is the tensor's (x, y) entry, −∫xy dm); joint friction ``viscous``/``coulomb``."""

    mass: object = 1.0
    inertia: tuple = (0.01, 0.01, 0.01)
    viscous: object = 0.0
    coulomb: object = 0.0


def _exact(v):
    """A geometry constant as an exact sympy number (floats via their shortest decimal form)."""
    if isinstance(v, sympy.Basic):
        if v.free_symbols:
            raise ValueError(f"geometry must be constant; got {v}")
        return v
    if isinstance(v, float):
        return sympy.Rational(repr(v)) if v != int(v) else sympy.Integer(int(v))
    return sympy.sympify(v)


def hat(w) -> sympy.Matrix:
    """The skew matrix ŵ with ŵ a = w × a; shape (3, 3)."""
    return sympy.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def homogeneous(R, p) -> sympy.Matrix:
    g = sympy.eye(4)
    g[:3, :3] = R
    g[:3, 3] = sympy.Matrix(p)
    return g


def twist_exp(xi, theta) -> sympy.Matrix:
    """``e^{ξ̂ θ}`` (4, 4) for a twist ``ξ = (v, ω)`` with ``ω`` a unit vector or 0."""
    v = sympy.Matrix(xi[:3])
    w = sympy.Matrix(xi[3:])
    if all(sympy.sympify(e) == 0 for e in w):
        return homogeneous(sympy.eye(3), v * theta)
    W = hat(w)
    R = sympy.eye(3) + W * sympy.sin(theta) + W * W * (1 - sympy.cos(theta))
    p = (sympy.eye(3) - R) * w.cross(v) + w * (w.T * v)[0, 0] * theta
    return homogeneous(R, p)


def _simplify(g: sympy.Matrix, max_ops: int) -> sympy.Matrix:
    return g.applyfunc(lambda e: small_trigsimp(e, max_ops))


def _ad_inverse(g: sympy.Matrix, xi) -> sympy.Matrix:
    """``Ad⁻¹_g ξ = (Rᵀ (v − p × ω), Rᵀ ω)`` for ``g = (R, p)``; a column (6, 1)."""
    R, p = g[:3, :3], g[:3, 3]
    v, w = sympy.Matrix(xi[:3]), sympy.Matrix(xi[3:])
    return sympy.Matrix.vstack(R.T * (v - p.cross(w)), R.T * w)


def _inertia_matrix(P: Parameters, i: int, values) -> sympy.Matrix:
    values = list(values)
    if len(values) == 3:
        ixx, iyy, izz = (P.value(f"{k}{i}", v) for k, v in zip(("Ixx", "Iyy", "Izz"), values))
        return sympy.diag(ixx, iyy, izz)
    if len(values) == 6:
        ixx, iyy, izz, ixy, ixz, iyz = (P.value(f"{k}{i}", v) for k, v in
                                        zip(("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"), values))
        return sympy.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    raise ValueError(f"link {i}: inertia needs 3 or 6 values, got {len(values)}")


def _check_twist(xi, i):
    w = sympy.Matrix(xi[3:])
    norm2 = sympy.nsimplify((w.T * w)[0, 0])
    if norm2 != 0 and sympy.simplify(norm2 - 1) != 0:
        raise ValueError(f"joint {i}: the axis ω of a twist must be a unit vector (|ω|² = {norm2})")


METHODS = ("fast", "expand")


def _has_pitch(twists) -> bool:
    """Whether some revolute twist has ω·v ≠ 0 (a screw joint: q_j enters beside its sine/cosine)."""
    for xi in twists:
        w, v = sympy.Matrix(xi[3:]), sympy.Matrix(xi[:3])
        if any(sympy.sympify(e) != 0 for e in w) and sympy.expand((w.T * v)[0, 0]) != 0:
            return True
    return False


def _build(name, twists, com_frames, tool, links, P: Parameters, *, up, gravity, coulomb,
           epsilon, kp, kd, trig_ops, description, method="fast", times=None):
    """The arm's :class:`ArmDynamics` by ``method`` (see :data:`METHODS` and :func:`poe_arm`)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    n = len(twists)
    if len(com_frames) != n or len(links) != n:
        raise ValueError(f"{n} joints need {n} COM frames and {n} links")
    q, qd, q_d, qd_d, qdd_d = joint_symbols(n)
    masses, inertias, b, fc = [], [], [], []
    for i, link in enumerate(links, start=1):
        masses.append(P.value(f"m{i}", link.mass))
        inertias.append(_inertia_matrix(P, i, link.inertia))
        b.append(P.value(f"b{i}", link.viscous))
        if coulomb:
            fc.append(P.value(f"fc{i}", link.coulomb))
    g = P.value("g", gravity)
    eps = P.value("eps_c", epsilon) if coulomb else None
    kp, kd = gain_parameters(P, n, kp, kd)
    up = sympy.Matrix([_exact(u) for u in up])
    friction = friction_vector(qd, b, fc if coulomb else None, eps)
    fk_doc = "tool pose g_st(q) = e^{ξ̂1 q1}⋯e^{ξ̂n qn} g_st(0), homogeneous (R, p; 0, 1)"
    jac_doc = "geometric Jacobian of the tool in base coordinates, rows (ṗx, ṗy, ṗz, ωx, ωy, ωz)"

    if method == "fast" and not _has_pitch(twists):
        M, C, G, V, g_st, jac = bodyjac.derive(q, qd, twists, com_frames, tool, masses, inertias, g,
                                               list(up), list(P.defaults), times)
        return assemble(name, n, q, qd, q_d, qd_d, qdd_d, P, M, V, friction, g_st, (4, 4), fk_doc,
                        jac, (6, n), jac_doc, kp, kd, description=description, C=C, G=G)

    # method "expand": sympy trees, entries expanded and trigsimp'ed when small (trig_ops).
    E = [_simplify(twist_exp(twists[j], q[j]), trig_ops) for j in range(n)]
    M = sympy.zeros(n, n)
    V = sympy.S.Zero
    for i in range(n):
        J = sympy.zeros(6, n)
        h = com_frames[i]
        for j in range(i, -1, -1):
            h = _simplify(E[j] * h, trig_ops)
            J[:, j] = _simplify(_ad_inverse(h, twists[j]), trig_ops)
        Mi = sympy.diag(masses[i] * sympy.eye(3), inertias[i])
        M += J.T * Mi * J
        V += masses[i] * g * (up.T * h[:3, 3])[0, 0]  # h = g_sl_i(q) after the loop
    M = M.applyfunc(lambda e: small_trigsimp(e, trig_ops))
    for a in range(n):
        for c in range(a):
            M[a, c] = M[c, a]  # J_iᵀ 𝓜_i J_i is symmetric; keep one printed form

    # Tool pose and geometric Jacobian from the spatial twists ξ'_j = Ad_{e^{ξ̂1 q1}⋯e^{ξ̂(j−1) q(j−1)}} ξ_j.
    prefix = sympy.eye(4)
    spatial_cols = []
    for j in range(n):
        R, p = prefix[:3, :3], prefix[:3, 3]
        v, w = sympy.Matrix(twists[j][:3]), sympy.Matrix(twists[j][3:])
        w_s = R * w
        spatial_cols.append((R * v + p.cross(w_s), w_s))  # Ad_prefix ξ_j
        prefix = _simplify(prefix * E[j], trig_ops)
    g_st = _simplify(prefix * tool, trig_ops)
    p_tool = g_st[:3, 3]
    jac = sympy.zeros(6, n)
    for j, (v_s, w_s) in enumerate(spatial_cols):
        # ṗ = v_s + ω_s × p for the spatial velocity twist (v_s, ω_s) of the tool.
        jac[:3, j] = (v_s + w_s.cross(p_tool)).applyfunc(lambda e: small_trigsimp(e, trig_ops))
        jac[3:, j] = w_s.applyfunc(lambda e: small_trigsimp(e, trig_ops))
    return assemble(name, n, q, qd, q_d, qd_d, qdd_d, P, M, V, friction, g_st, (4, 4), fk_doc,
                    jac, (6, n), jac_doc, kp, kd, description=description, trig_ops=trig_ops)


def poe_arm(twists, com_frames, links, tool=None, *, up=(0, 0, 1), gravity=9.81, coulomb=False,
            epsilon=0.01, kp=100.0, kd=20.0, numeric=False, trig_ops=SMALL_OPS,
            name="poe_arm", method="fast", times=None) -> ArmDynamics:
    """A spatial arm from product-of-exponentials data.

    ``twists``: n 6-vectors ξ_i = (v, ω) in the base frame at q = 0 (ω unit or 0);
    ``com_frames``: n 4×4 rest poses g_sl_i(0) of the link COM frames; ``links``: n
    :class:`SpatialLink`; ``tool``: g_st(0) (default: the last COM frame). Gravity is
    ``−g·up`` (``up`` a unit vector). Returns :class:`ArmDynamics` (see the module docstring for shapes).

    ``method``: ``"fast"`` (default) derives in exact trigonometric polynomials
    (:mod:`gen.dynamics.bodyjac`; arms with a screw joint, ω·v ≠ 0, take the other path);
    ``"expand"`` on sympy trees, expanding and trigsimp'ing entries of at most ``trig_ops``
    operations (the earlier path, kept as a reference; ``trig_ops`` only acts there).
    Both give the same functions of (q, q̇, p). ``times``: a dict that receives the fast
    path's CPU seconds per stage (:data:`gen.dynamics.bodyjac.STAGES`).
    """
    twists = [[_exact(e) for e in xi] for xi in twists]
    for i, xi in enumerate(twists, start=1):
        if len(xi) != 6:
            raise ValueError(f"joint {i}: a twist has 6 entries, got {len(xi)}")
        _check_twist(xi, i)
    com_frames = [sympy.Matrix(4, 4, [_exact(e) for e in sympy.Matrix(g)]) for g in com_frames]
    tool = com_frames[-1] if tool is None else sympy.Matrix(4, 4, [_exact(e) for e in sympy.Matrix(tool)])
    P = Parameters(numeric)
    n = len(twists)
    return _build(name, twists, com_frames, tool, list(links), P, up=up, gravity=gravity,
                  coulomb=coulomb, epsilon=epsilon, kp=kp, kd=kd, trig_ops=trig_ops,
                  method=method, times=times,
                  description=f"Spatial {n}-joint arm (POE), gravity along −up = {tuple(-sympy.Matrix(up))}.")


@dataclass(frozen=True)
class DH:
    """Standard DH row of joint i: ``T_i = Rz(θ_i) Tz(d) Tx(a) Rx(α)`` with ``θ_i = q_i + offset``
    (revolute) or ``d_i = d + q_i`` (``prismatic=True``, θ_i = offset). ``com``: the link's
    centre of mass in frame i (the distal frame of link i)."""

    a: object = 0.0
    alpha: object = 0
    d: object = 0.0
    offset: object = 0
    prismatic: bool = False
    com: tuple = (0, 0, 0)


def _dh_matrix(theta, d, a, alpha) -> sympy.Matrix:
    ct, st, ca, sa = sympy.cos(theta), sympy.sin(theta), sympy.cos(alpha), sympy.sin(alpha)
    return sympy.Matrix([[ct, -st * ca, st * sa, a * ct],
                         [st, ct * ca, -ct * sa, a * st],
                         [0, sa, ca, d],
                         [0, 0, 0, 1]])


def dh_arm(rows, links, tool=None, *, up=(0, 0, 1), gravity=9.81, coulomb=False, epsilon=0.01,
           kp=100.0, kd=20.0, numeric=False, trig_ops=SMALL_OPS, name="dh_arm", method="fast",
           times=None) -> ArmDynamics:
    """A spatial arm from standard DH rows (:class:`DH`), converted to POE at q = 0.

    Joint i moves about / along z_{i−1} through o_{i−1} (frame i−1 at rest); link i's COM
    frame is frame i translated to ``rows[i].com``; the tool frame is frame n (times ``tool``,
    a constant 4×4 offset, if given). ``a_i``, ``d_i`` and the COM offsets are parameters
    when given as Python numbers (see the module docstring); α_i and offsets are constants.
    ``method``, ``trig_ops``, ``times``: as in :func:`poe_arm`.
    """
    rows = list(rows)
    links = list(links)
    n = len(rows)
    if len(links) != n:
        raise ValueError(f"{n} DH rows need {n} links")
    P = Parameters(numeric)
    geometry = []
    for i, row in enumerate(rows, start=1):
        a = P.value(f"a{i}", row.a)
        d = P.value(f"d{i}", row.d)
        com = [P.value(f"rc{axis}{i}", v) for axis, v in zip("xyz", row.com)]
        geometry.append((a, d, com))
    frame = sympy.eye(4)
    twists, com_frames = [], []
    for (a, d, com), row in zip(geometry, rows):
        z, o = frame[:3, 2], frame[:3, 3]
        if row.prismatic:
            twists.append(list(z) + [0, 0, 0])
        else:
            twists.append(list(-z.cross(o)) + list(z))
        frame = _simplify(frame * _dh_matrix(_exact(row.offset), d, a, _exact(row.alpha)), trig_ops)
        com_frames.append(_simplify(frame * homogeneous(sympy.eye(3), com), trig_ops))
    g_st0 = frame if tool is None else frame * sympy.Matrix(4, 4, [_exact(e) for e in sympy.Matrix(tool)])

    return _build(name, twists, com_frames, g_st0, links, P, up=up, gravity=gravity,
                  coulomb=coulomb, epsilon=epsilon, kp=kp, kd=kd, trig_ops=trig_ops,
                  method=method, times=times,
                  description=f"Spatial {n}-joint arm (DH), gravity along −up = {tuple(-sympy.Matrix(up))}.")
