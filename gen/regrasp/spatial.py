"""Motion parameterisation of a dynamic regrasp by a spatial 6-axis arm with a spherical wrist
(docs/theory.md §11; the planar construction of :mod:`gen.regrasp.motion` in 3-D).

    from gen.dynamics.presets import puma560, puma560_rows
    from gen.regrasp.spatial import SpatialRegraspTask, dh_chain_points, spatial_regrasp_motion
    arm, (rows, _) = puma560(), puma560_rows()
    motion = spatial_regrasp_motion(arm, SpatialRegraspTask(...), dh_chain_points(rows, arm), rows=rows)

**The held bar.** The object (a bar or cylinder of the catalogue) lies in the jaws with its
long axis along the tool's approach axis ``a = z_tool``, its centre ``hold`` ahead of the wrist
centre ``w`` (the tool origin, :mod:`gen.regrasp.wrist`): ``c = w + hold·a``; the jaws close
along the tool's x. The catch takes it at a grasp shifted by ``shift`` along its axis:
``c = w + (hold + shift)·a``. A bar is symmetric about its axis, so its pose is (c, axis);
the roll of the hand about ``a`` (joint 6 at the release) is free.

**No spin in flight.** The bar leaves the hand with ω = 0 and translates (torque-free: ω = 0
stays 0, exactly), so its axis at the catch is its axis at the release and the new grasp is a
shift along the same axis; the hand's orientation at the catch is the release one,
``R(q^g) = R(q^r)`` (a flip of the jaw about ``a`` would leave a symmetric bar's pose unchanged
and is not used).

**Release condition** (Sintov & Shapiro 2014, eq. (6): opening axis ∥ release velocity, here
the axis along which the bar slides out of the jaws). With ``E = w_g − w_r + ½ g t_f² e_z``
(wrist centres from the sampled joints 1–3 at release and catch) the bar's centre moves from
``c_r = w_r + hold·a`` to ``c_g = w_g + (hold + shift)·a``, so
``v_r = (c_g − c_r + ½ g t_f² e_z)/t_f = (E + shift·a)/t_f``, parallel to ``a`` iff ``a = E/|E|``
(then ``v_r = (|E| + shift)/t_f · a``). The wrist angles ``q4^r, q5^r`` point the approach axis
along ``E`` (:meth:`SphericalWrist.point`), ``q6^r`` is sampled; at the catch ``q4^g … q6^g``
are the ZYZ angles that give ``R(q^g) = R(q^r)`` (:meth:`SphericalWrist.euler`). Only ``atan2``
and one ``√`` per wrist appear. The branch ``sin q5 > 0`` is taken; ``sin q5 ≥ wrist_margin``
is a constraint at both ends (the joint-rate solve divides by ``sin q5``). The ``atan2``s
are continuous in σ except where an angle crosses ±π (q4, q6 of the catch): there Ψ jumps in σ
(not in λ), which the box of an example keeps away from.

**Joint rates** at release and catch from the twist ``(v, ω = 0)`` without a 6 × 6 inverse:
the wrist centre's velocity depends on ``q̇1 … q̇3`` only, so ``J_v,123 q̇_123 = v`` and
``J_ω,456 q̇_456 = −J_ω,123 q̇_123`` (two 3 × 3 adjugate solves).

**Phases** as the planar ones (quintic release from rest at ``q0``, interception C² at the
release to the catch state, stop phase to rest), each on its own ``λ ∈ [0, 1]``; the free
flight is a projectile under ``−g e_z`` from the hand's release state as the polynomials give
it (centre ``w + hold·a``, velocity of that hand point, axis ``a`` fixed).

σ, in order: ``q1_r, q2_r, q3_r, q6_r``, ``q1_g, q2_g, q3_g``, ``w{j}_{k}`` (release
coefficients, j = 1…6, k = 4…release_degree), ``v{j}_{k}`` (interception, k = 5…), ``t_r``,
``t_f``, ``t_s`` (:func:`gen.spec.regrasp.spatial_sigma_layout`).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..dynamics.newton_euler import dh_newton_euler_arm
from ..spec.regrasp import SpatialRegraspTask, spatial_sigma_layout  # plain data
from ..symbols import symbol
from .derivative import Differentiator
from .motion import PhaseMotion, _Defs, _gravity, _param, _poly, _solve3, phase_polynomials
from .wrist import SphericalWrist, spherical_wrist

SPATIAL_SHAPES = ("bar", "cylinder")


def _dh(theta, d, a, alpha):
    ct, st, ca, sa = sympy.cos(theta), sympy.sin(theta), sympy.cos(alpha), sympy.sin(alpha)
    return sympy.Matrix([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                         [0, sa, ca, d], [0, 0, 0, 1]])


def dh_chain_points(rows, arm):
    """The arm's skeleton for the capsule clearance: ``[(x, y, z)]`` expressions in ``arm.q``,
    the base origin, then for every DH row the point after its offset ``d`` along ``z_{i−1}``
    (when both ``d`` and ``a`` are non-zero: the PUMA's shoulder offset) and the frame origin
    ``o_i``; consecutive equal points are dropped. A row's ``a``/``d`` is the arm's parameter
    ``a{i}``/``d{i}`` when it has one (:func:`gen.dynamics.dh_arm` makes every non-zero length a
    parameter), else the row's constant."""
    by_name = {s.name: s for s in arm.params}
    T = sympy.eye(4)
    points = [(sympy.S.Zero,) * 3]
    for i, row in enumerate(rows, start=1):
        a = by_name[f"a{i}"] if f"a{i}" in by_name else sympy.nsimplify(row.a)
        d = by_name[f"d{i}"] if f"d{i}" in by_name else sympy.nsimplify(row.d)
        theta = arm.q[i - 1] + sympy.sympify(row.offset)
        mid = T * _dh(theta, d, 0, 0)
        if d != 0 and a != 0:
            points.append(tuple(mid[:3, 3]))
        T = mid * _dh(0, 0, a, sympy.sympify(row.alpha))
        point = tuple(T[:3, 3])
        if point != points[-1]:
            points.append(point)
    return points


@dataclass(frozen=True)
class HandState:
    """The hand at a phase instant, as definition symbols: ``q, qd, qdd`` (6), wrist centre
    ``w``, approach axis ``a``, jaw axis ``x``, velocity ``v`` of ``w``, angular velocity
    ``omega``, accelerations ``acc`` (of w) and ``alpha`` (angular); all 3-tuples but q's;
    ``acc``/``alpha`` are ``()`` for a phase's hand when the torques come from the Newton–Euler
    recursion (which has its own); ``skeleton``: the arm's skeleton points (``motion.chain``) at ``q`` as definition 3-tuples
    (a phase's hand only; ``()`` at the release and catch ends)."""

    q: tuple
    qd: tuple
    qdd: tuple
    w: tuple
    a: tuple
    x: tuple
    v: tuple
    omega: tuple
    acc: tuple
    alpha: tuple
    skeleton: tuple = ()

    def point_velocity(self, offset):
        """Velocity of the hand point ``w + offset`` (offset a 3-tuple)."""
        return tuple(vi + ci for vi, ci in zip(self.v, _cross(self.omega, offset)))

    def point_acceleration(self, offset):
        """Acceleration of the hand point ``w + offset``: ``acc + α × r + ω × (ω × r)``."""
        a1, a2 = _cross(self.alpha, offset), _cross(self.omega, _cross(self.omega, offset))
        return tuple(x + y + z for x, y, z in zip(self.acc, a1, a2))


def _cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _dot(u, v):
    return sympy.Add(*[a * b for a, b in zip(u, v)])


@dataclass(frozen=True)
class SpatialRegraspMotion:
    """The symbolic spatial motion (module docstring). As :class:`gen.regrasp.motion.RegraspMotion`:
    ``lam``, ``sigma``, ``sigma_doc``, ``params``, ``definitions``, ``phases`` (release,
    intercept, stop; ``q`` … ``qddd`` 6-tuples); ``release``/``catch``: the construction's
    ``q``, ``qd`` (6), wrist centre ``w`` and velocity ``v`` (3), ``s5`` (sin q5);
    ``hand_release``/``hand_catch``: :class:`HandState` recomputed from the polynomials at
    the phases' ends; ``phase_hands``: a :class:`HandState` per phase (λ-dependent);
    ``bar``: ``centre``/``vel`` in flight at ``t_r + λ t_f``, ``axis`` (fixed), ``catch_centre``,
    ``catch_vel`` at ``t_g``, ``mass``, ``length``, ``radius``, ``width``, ``I_t``/``I_a``
    (transverse and axial inertia about the centre), ``hold``, ``shift``; ``chain``: the
    skeleton's points as functions of ``arm.q``; ``dynamics``: the arm's
    :class:`gen.dynamics.newton_euler.NewtonEulerArm` (from its DH rows)."""

    arm: object
    task: SpatialRegraspTask
    wrist: SphericalWrist
    lam: sympy.Symbol
    sigma: tuple
    sigma_doc: tuple
    params: dict
    definitions: tuple
    phases: tuple
    release: dict
    catch: dict
    hand_release: HandState
    hand_catch: HandState
    bar: dict
    chain: tuple
    g: sympy.Expr
    t_r: sympy.Symbol
    t_f: sympy.Symbol
    t_s: sympy.Symbol
    options: dict
    phase_hands: tuple = ()
    dynamics: object = None

    @property
    def t_g(self):
        return self.t_r + self.t_f

    def sigma_names(self):
        return tuple(s.name for s in self.sigma)


def spatial_regrasp_motion(arm, task: SpatialRegraspTask, chain, *, rows, release_degree: int = 5,
                           intercept_degree: int = 4, gravity: float = 9.81) -> SpatialRegraspMotion:
    """The regrasp motion of a 6-axis arm with a spherical wrist (``arm``:
    :class:`gen.dynamics.ArmDynamics` from :func:`gen.dynamics.dh_arm` or
    :func:`gen.dynamics.presets.puma560`; gravity along −z) as definitions in (λ, σ, p).
    ``chain``: the skeleton (:func:`dh_chain_points`); ``rows``: the DH rows ``arm`` was built from,
    so that the phases' torques come from the recursive Newton–Euler algorithm
    (:mod:`gen.dynamics.newton_euler`, a few hundred operations a phase) rather than from the
    arm's expanded ``M q̈ + C q̇ + G`` (tens of thousands). ValueError for an arm without a spherical
    wrist (:func:`gen.regrasp.wrist.spherical_wrist`) or an object other than a bar or cylinder."""
    W = spherical_wrist(arm)
    if release_degree < 3 or intercept_degree < 4:
        raise ValueError("release_degree must be ≥ 3 and intercept_degree ≥ 4")
    obj = task.object
    if obj.shape not in SPATIAL_SHAPES:
        raise ValueError(f"the spatial regrasp tosses a {' or a '.join(SPATIAL_SHAPES)} (held along the approach "
                         f"axis); got {obj.shape}")
    n, q_sym = 6, arm.q
    g = _gravity(arm, gravity)

    params = dict(arm.params)
    P = lambda name, value: _param(params, name, value)  # noqa: E731
    q0 = [P(f"q0_{j + 1}", task.q0[j]) for j in range(n)]
    m_o, L_o, r_o = P("m_o", obj.mass), P("L_o", obj.length), P("r_o", obj.radius)
    I_t, I_a = P("I_t", obj.inertia), P("I_a", obj.mass * obj.radius ** 2 / 2)
    w_o = P("w_o", obj.width)
    hold, shift = P("hold", task.hold), P("shift", task.shift)
    lim = {"tau_max": tuple(P(f"tau_max{j + 1}", task.tau_max[j]) for j in range(n)),
           "q_min": tuple(P(f"q_min{j + 1}", task.q_min[j]) for j in range(n)),
           "q_max": tuple(P(f"q_max{j + 1}", task.q_max[j]) for j in range(n)),
           "qd_max": tuple(P(f"qd_max{j + 1}", task.qd_max[j]) for j in range(n))}
    for key in ("floor", "tol_release", "tol_catch", "clearance", "link_radius", "palm", "sep_margin",
                "slip_max", "wrist_margin"):
        lim[key] = P("z_floor" if key == "floor" else key, getattr(task, key))

    lam = symbol("lmbda")
    sigma = tuple(symbol(nm) for nm in spatial_sigma_layout(release_degree, intercept_degree))
    by = {s.name: s for s in sigma}
    w = [[by[f"w{j + 1}_{k}"] for k in range(4, release_degree + 1)] for j in range(n)]
    v = [[by[f"v{j + 1}_{k}"] for k in range(5, intercept_degree + 1)] for j in range(n)]
    t_r, t_f, t_s = by["t_r"], by["t_f"], by["t_s"]
    sigma_doc = tuple(f"release angle of joint {j} [rad]" for j in (1, 2, 3, 6)) + tuple(
        f"catch angle of joint {j} [rad]" for j in (1, 2, 3)) + tuple(
        f"release-phase coefficient of tau^{s.name.split('_')[1]}, joint {s.name[1]} [rad]" for row in w for s in row) + tuple(
        f"interception coefficient of tau^{s.name.split('_')[1]}, joint {s.name[1]} [rad]" for row in v for s in row) + (
        "release time t_r [s]", "flight time t_f = t_g - t_r [s]",
        "stop time t_s: the arm and the object come to rest at t_g + t_s [s]")

    taken = {s.name for s in params} | {s.name for s in sigma} | {lam.name} | {s.name for s in arm.q + arm.qd}
    D = _Defs(taken)
    fk, jac = arm.fk, arm.jacobian

    # The arm's expressions are polynomials in cos q_j, sin q_j: at joint values q, each cosine
    # and sine becomes one definition (<tag>c<j>, <tag>s<j>), so a kernel evaluates it once,
    # not in every entry that uses it (the emitter does not CSE across definitions).
    trig_memo: dict = {}

    def joint_map(q, tag=None):
        key = tuple(q)
        if key not in trig_memo:
            tag = tag or f"cs{len(trig_memo) + 1}_"
            mapping = {}
            for k, (qs, qv) in enumerate(zip(q_sym, q)):
                for f, letter in ((sympy.cos, "c"), (sympy.sin, "s")):
                    v = f(qv)
                    mapping[f(qs)] = v if v.is_number else D.add(f"{tag}{letter}{k + 1}", v)
                mapping[qs] = qv
            trig_memo[key] = mapping
        return trig_memo[key]

    def at(expr, q):
        return sympy.sympify(expr).xreplace(joint_map(q))

    def matrix(prefix, M, q):
        return sympy.Matrix(M.rows, M.cols, [D.add(f"{prefix}{i + 1}{j + 1}", at(M[i, j], q))
                                             for i in range(M.rows) for j in range(M.cols)])

    # ---- wrist centres from joints 1–3, the approach axis a = E/|E|
    q123_r = (by["q1_r"], by["q2_r"], by["q3_r"])
    q123_g = (by["q1_g"], by["q2_g"], by["q3_g"])
    zeros = (0, 0, 0)
    w_r = D.vector("wr_", [at(fk[i, 3], q123_r + zeros) for i in range(3)])
    w_g = D.vector("wg_", [at(fk[i, 3], q123_g + zeros) for i in range(3)])
    E = D.vector("E_", [w_g[0] - w_r[0], w_g[1] - w_r[1], w_g[2] - w_r[2] + g * t_f ** 2 / 2])
    nE = D.add("E_norm", sympy.sqrt(_dot(E, E)))
    a_r = D.vector("ar_", [e / nE for e in E])

    # ---- release wrist: q4, q5 point a along E; q6 sampled
    B_r = matrix("Br_", W.base, q123_r + zeros)
    b = D.vector("b_", list(W.s_a * W.s6 * W.frame3(B_r) * sympy.Matrix(a_r)))
    q4r, _, s5r = W.point(b)
    s5_r = D.add("s5_r", s5r)
    q_r = q123_r + (D.add("q4_r", q4r), D.add("q5_r", sympy.atan2(s5_r, b[2])), by["q6_r"])
    R_r = matrix("Rr_", fk[:3, :3], q_r)

    # ---- catch wrist: R(q_g) = R(q_r)
    B_g = matrix("Bg_", W.base, q123_g + zeros)
    Y = W.frame3(B_g) * R_r * W.R0.T * W.F
    Y = sympy.Matrix(3, 3, [D.add(f"Y_{i + 1}{j + 1}", Y[i, j]) for i in range(3) for j in range(3)])
    _, _, _, s5g = W.euler(Y)
    s5_g = D.add("s5_g", s5g)
    q_g = q123_g + (D.add("q4_g", sympy.atan2(Y[1, 2], Y[0, 2])), D.add("q5_g", sympy.atan2(s5_g, Y[2, 2])),
                    D.add("q6_g", W.s6 * sympy.atan2(Y[2, 1], -Y[2, 0])))

    # ---- release and catch velocities of the (non-spinning) bar; the hand moves with it
    speed = D.add("speed_r", (nE + shift) / t_f)
    v_r = D.vector("vr_", [speed * ai for ai in a_r])
    v_g = (v_r[0], v_r[1], D.add("vg_z", v_r[2] - g * t_f))

    def joint_rates(prefix, q, vel):
        Jv = matrix(f"{prefix}v", jac[:3, :3], q)
        Jw = matrix(f"{prefix}w", jac[3:, :], q)
        qd123, _ = _solve3(Jv, list(vel))
        qd123 = [D.add(f"{prefix}qd{j + 1}", e) for j, e in enumerate(qd123)]
        rhs = [-sum((Jw[i, j] * qd123[j] for j in range(3)), sympy.S.Zero) for i in range(3)]
        qd456, _ = _solve3(Jw[:, 3:], rhs)
        return tuple(qd123) + tuple(D.add(f"{prefix}qd{j + 4}", e) for j, e in enumerate(qd456))

    qd_r = joint_rates("Jr", q_r, v_r)
    qd_g = joint_rates("Jg", q_g, v_g)

    # ---- release, interception and stop polynomials (as gen.regrasp.motion)
    one = sympy.S.One
    a_c, qdd_r, b_c, qdd_g, c_stop = phase_polynomials(D, q0, (q_r, qd_r), (q_g, qd_g), w, v, (t_r, t_f, t_s),
                                                       release_degree, intercept_degree)

    # ---- the hand's kinematics at joint values (q, q̇, q̈): definitions with a prefix
    Jv_all, Jw_all = jac[:3, :], jac[3:, :]

    partial = Differentiator()  # the same expressions as .diff, the Jacobian's shared subtrees once

    def jdot_qd(J, qd):  # J̇ q̇ = Σ_k ∂J/∂q_k q̇_k q̇ (as functions of arm.q, arm.qd)
        out = []
        for i in range(3):
            out.append(sympy.Add(*[partial(J[i, j], q_sym[k]) * arm.qd[k] * arm.qd[j]
                                   for j in range(n) for k in range(n) if J[i, j].has(q_sym[k])]))
        return out

    jdv, jdw = jdot_qd(Jv_all, arm.qd), jdot_qd(Jw_all, arm.qd)

    def hand(prefix, q, qd, qdd, skeleton=False, accelerations=True):
        sub = dict(joint_map(q, prefix))
        sub.update(zip(arm.qd, qd))
        wc = D.vector(f"{prefix}w", [fk[i, 3].xreplace(sub) for i in range(3)])
        ax = D.vector(f"{prefix}a", [fk[i, 2].xreplace(sub) for i in range(3)])
        xx = D.vector(f"{prefix}x", [fk[i, 0].xreplace(sub) for i in range(3)])
        vel = D.vector(f"{prefix}v", [sympy.Add(*[Jv_all[i, j].xreplace(sub) * qd[j] for j in range(n)])
                                      for i in range(3)])
        om = D.vector(f"{prefix}om", [sympy.Add(*[Jw_all[i, j].xreplace(sub) * qd[j] for j in range(n)])
                                      for i in range(3)])
        acc = alp = ()
        if accelerations:
            acc = D.vector(f"{prefix}acc", [sympy.Add(*[Jv_all[i, j].xreplace(sub) * qdd[j] for j in range(n)])
                                            + jdv[i].xreplace(sub) for i in range(3)])
            alp = D.vector(f"{prefix}alp", [sympy.Add(*[Jw_all[i, j].xreplace(sub) * qdd[j] for j in range(n)])
                                            + jdw[i].xreplace(sub) for i in range(3)])
        # the skeleton's points once per phase (the clearance's distances, their ∂/∂λ and the
        # plotted skeleton read them), not inlined into each distance
        points = tuple(tuple(c if c.is_Atom else D.add(f"{prefix}k{j}_{i + 1}", c)
                             for i, c in enumerate(sympy.sympify(e).xreplace(sub) for e in pt))
                       for j, pt in enumerate(chain)) if skeleton else ()
        return HandState(tuple(q), tuple(qd), tuple(qdd), wc, ax, xx, vel, om, acc, alp, points)

    def end_state(prefix, coeffs, T):
        qe = D.vector(f"{prefix}q", [_poly(c, one, 0) for c in coeffs])
        qde = D.vector(f"{prefix}qd", [_poly(c, one, 1) / T for c in coeffs])
        qdde = D.vector(f"{prefix}qdd", [_poly(c, one, 2) / T ** 2 for c in coeffs])
        return hand(prefix, qe, qde, qdde)

    hand_release = end_state("mr_", a_c, t_r)
    hand_catch = end_state("mc_", b_c, t_f)

    # ---- the bar in flight from the hand's release state as the polynomials give it
    hr = hand_release
    off = tuple(hold * ai for ai in hr.a)
    c0 = D.vector("o0_", [wi + oi for wi, oi in zip(hr.w, off)])
    v0 = D.vector("ov0_", list(hr.point_velocity(off)))
    s = t_f * lam
    centre = D.vector("o_", [c0[0] + v0[0] * s, c0[1] + v0[1] * s, c0[2] + v0[2] * s - g * s ** 2 / 2])
    vel = (v0[0], v0[1], D.add("ov_z", v0[2] - g * s))
    catch_centre = D.vector("oc_", [c0[0] + v0[0] * t_f, c0[1] + v0[1] * t_f, c0[2] + v0[2] * t_f - g * t_f ** 2 / 2])
    catch_vel = (v0[0], v0[1], D.add("ocv_z", v0[2] - g * t_f))

    phases = []
    for name, coeffs, start, T, prefix in (("release", a_c, sympy.S.Zero, t_r, "r"),
                                           ("intercept", b_c, t_r, t_f, "i"), ("stop", c_stop, t_r + t_f, t_s, "s")):
        qs = [D.vector(f"{prefix}q{'d' * order}_", [_poly(c, lam, order) / T ** order for c in coeffs])
              for order in range(4)]
        phases.append(PhaseMotion(name, start, T, *qs))
    # no hand accelerations per phase: the torques' recursion computes its own
    phase_hands = tuple(hand(f"h{ph.name[0]}_", ph.q, ph.qd, ph.qdd, skeleton=True, accelerations=False)
                        for ph in phases)

    return SpatialRegraspMotion(
        arm=arm, task=task, wrist=W, lam=lam, sigma=sigma, sigma_doc=sigma_doc, params=params,
        definitions=tuple(D.items), phases=tuple(phases),
        release={"q": q_r, "qd": qd_r, "w": w_r, "v": v_r, "a": a_r, "s5": s5_r},
        catch={"q": q_g, "qd": qd_g, "w": w_g, "v": v_g, "s5": s5_g},
        hand_release=hand_release, hand_catch=hand_catch, phase_hands=phase_hands,
        bar={"centre": centre, "vel": vel, "axis": hr.a, "catch_centre": catch_centre, "catch_vel": catch_vel,
             "mass": m_o, "length": L_o, "radius": r_o, "width": w_o, "I_t": I_t, "I_a": I_a,
             "hold": hold, "shift": shift, "shape": obj.shape},
        chain=tuple(chain), g=g, t_r=t_r, t_f=t_f, t_s=t_s,
        dynamics=dh_newton_euler_arm(rows, arm),
        options={"release_degree": release_degree, "intercept_degree": intercept_degree, "object": obj.shape,
                 "arm": "spatial", "limits": lim},
    )
