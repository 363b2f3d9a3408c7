"""Motion parameterisation of a dynamic regrasp (docs/theory.md §11, Sintov & Shapiro 2014
§5.1): a planar n-R arm (n ≥ 3) with a jaw gripper tosses an object (a catalogue shape,
:mod:`gen.spec.objects`) and catches it again at a new grasp ``ζ``, then stops.

    from gen.dynamics import planar_arm
    from gen.regrasp import RegraspTask, regrasp_motion
    motion = regrasp_motion(planar_arm(links), RegraspTask(...))
    motion.sigma          # the free parameters σ (symbols), sampled by SKIP
    motion.definitions    # ordered (symbol, expr): everything below as functions of (λ, σ, p)

Choices (each differs from or sharpens the paper; see the module docstrings of
:mod:`gen.regrasp` for the summary):

**Joint space, not task space.** The paper writes the release trajectory ``s(t) = f_s(t, w)``
in the task space and would need inverse kinematics for the joint motion. Here every phase
is a polynomial in *joint* space, ``q_j(t)``, and the end-effector's release state follows by
forward kinematics, ``p^r = fk(q(t_r))``, ``ṗ^r = J(q(t_r)) q̇(t_r)``. The two are the same
family (FK is a local diffeomorphism away from the elbow singularity), but joint space gives
the torque ``M q̈ + C q̇ + G + Γ`` without IK, keeps Ψ smooth (no ``acos`` of a reach ratio, no
branch switches), and fixes the elbow branch by the box Σ on ``q2``.

**Release phase** ``t ∈ [0, t_r]``, ``τ = t/t_r``: per joint ``Q_j(τ) = Σ_{k=0}^{K} a_jk τ^k``
(``K = release_degree``, default 5: quintic) with the paper's ``h = 4`` boundary conditions
``Q(0) = q^0``, ``Q'(0) = 0``, ``Q(1) = q^r``, ``Q'(1) = t_r q̇^r``, solved symbolically
(:func:`boundary_polynomial`) for ``a_j0 … a_j3``; ``a_j4 … a_jK`` are the free ``w``.

**Release state through the catch** (``σ_f``). The paper's ``σ_f = (p^r, ṗ^r, k_p)`` has 6 + n
entries, and two equalities — the release condition (the paper's eq. (6), orientation parallel to
velocity) and the catch ``ξ(t_g) = ζ`` (eq. (5)) — that uniform sampling meets only inside
their thin tolerance bands. Here ``σ_f = (q1^r, q2^r, q^g, t_f)``: the release joints 1–2, the catch
configuration ``q^g`` and the flight time ``t_f``. Given them, the free flight must carry the
bar from its release pose to the pose it has when grasped at ``ζ`` by the end effector at
``fk(q^g)``: the bar's centre at the catch is ``c_g = p^g + R(φ_g) ζ_xy`` and its angle
``θ_g = φ_g + ζ_θ + 2π·turns``. With the wrist point ``w_r(q1^r, q2^r)``, the vector
``D = c_g + ½ g t_f² e_y − w_r`` is parallel to the release velocity exactly when the last
link points along ``D``, so ``q3^r = atan2`` of ``D`` in link 2's frame (``direction = −1``:
against ``D``); then ``v_r = (c_g − c_r + ½ g t_f² e_y)/t_f``, ``ω_r = (θ_g − φ_r)/t_f``,
``q̇^r = J(q^r)⁻¹ (v_r, ω_r)``. Eq. (6) and the catch hold by construction; they stay in Ψ
as tolerance constraints computed from the *motion* (FK of the polynomials), which checks
the construction and the solve. The paper's way — ``q3^r`` sampled and eq. (6) a binding
constraint — is the option ``release_orientation="sample"``. Only ``atan2`` and ``J⁻¹``
(``det J = l1 l2 sin q2``) appear: smooth while the box keeps ``sin q2^r``, ``sin q2^g`` away
from zero. The paper's gains ``k_p`` in ``σ_f`` (which fix ``t_g`` through the controller) are
replaced by ``t_f`` itself.

**Free flight** ``t ∈ [t_r, t_g]``, ``t_g = t_r + t_f``: the bar's centre is a projectile
under gravity ``−g e_y`` from ``(c_r, v_r)`` and it spins at the constant ``ω_r``.

**Interception**: a second joint-space polynomial to the catch state, not the paper's
computed-torque rendezvous (whose gains fix ``t_g`` only asymptotically, and which needs IK
of the bar's flight): ``Q(0) = q^r``, ``Q'(0) = t_f q̇^r``, ``Q''(0) = t_f² q̈^r`` (C² at the
release, so the torque jumps only by the bar's load), ``Q(1) = q^g``, ``Q'(1) = t_f q̇^g`` with
``q̇^g = J(q^g)⁻¹ ṗ_bar(t_g)``; degree ``intercept_degree`` (default 4: none free; higher
degrees add free coefficients ``v``). The computed-torque controller then tracks the whole
planned ``q(t)``; the closed-loop catch is checked by simulation in the tests.

**Relative state** (the paper's eqs. (2)–(3), planar): ``ξ = ({p_obj}_ee, ṗ_ee − ṗ_obj)`` with
``{p_obj}_ee = (R(φ)ᵀ (c − p_xy), θ − φ)``; goal ``ξ(t_g) = ζ = (ζ_p, 0)``. As in the paper the
velocity part compares the end effector's origin with the bar's centre (for ``ζ_xy ≠ 0`` and
a spinning bar this is not the same as a stationary relative pose).

**Stop** ``t ∈ [t_g, t_g + t_s]``, ``τ = (t − t_g)/t_s``: after the jaw closes the arm brings
itself and the object (held at ζ) to rest: per joint a quartic with ``Q(0) = q^g``,
``Q'(0) = t_s q̇(t_g)``, ``Q''(0) = t_s² q̈(t_g)`` (C² with the interception) and
``Q'(1) = Q''(1) = 0`` — at rest with zero acceleration, so it can stay there; its torque,
joint, speed and floor limits are in Ψ like the other phases'.

**Any planar n-R arm** (n ≥ 3): the release joints ``q1 … q_{n−1}`` are sampled and ``q_n``
solves eq. (6) (the wrist is the tip of link n − 1); the joint rates at release and catch
take joints ``1 … n−3`` from σ (``qd{j}_r``, ``qd{j}_g``) and solve the last three from the
3 × 3 block of the Jacobian.

**Catch velocity** (``catch_velocity="grasp"``, default): the hand meets the object's material
point at the jaw centre, ``v = v_c + ω × (p − c)``, so the jaws close without slip; the
relative state's velocity part is measured there too. ``"centre"`` keeps the paper's eq. (2)
(the hand's origin moves with the object's centre), which leaves ``|ω| |ζ_xy|`` of slip.

**Time.** Lemma 1 of the paper, applied to each phase: constraints of the release phase are
evaluated at ``t = λ t_r`` and those of the interception at ``t = t_r + λ t_f``, ``λ ∈ [0, 1]``
(the polynomials' own variable). A single ``t = λ t_g`` would need a phase switch
(``Piecewise``) inside Ψ and a jump in ``∂Ψ/∂λ``; per phase, every Ψ_i is one smooth
expression and ``max_i Ψ_i(λ) ≤ 0 ∀λ`` is the same condition on ``[0, t_g]``.

Bar: centre at the end effector's origin while held (``ξ(0) = 0``), long axis along the end
effector's y axis (across the jaws; the jaws open along x, the direction of release by
eq. (6)), mass ``m_o``, length ``L_o``, inertia ``m_o L_o²/12``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..dynamics.lagrange import ArmDynamics
from ..spec.regrasp import RegraspTask, sigma_layout  # plain data: the spec layer reads it
from ..symbols import symbol

PHASES = ("release", "intercept", "stop")
CATCH_VELOCITIES = ("grasp", "centre")


@dataclass(frozen=True)
class PhaseMotion:
    """One phase's joint motion as definition symbols (functions of λ, σ, p).

    ``t = start + λ·duration``; ``q``, ``qd``, ``qdd``, ``qddd``: tuples of 3 symbols (joint
    positions and their first three time derivatives at that t).
    """

    name: str
    start: sympy.Expr
    duration: sympy.Expr
    q: tuple
    qd: tuple
    qdd: tuple
    qddd: tuple


@dataclass(frozen=True)
class RegraspMotion:
    """The symbolic motion; see the module docstring for the construction.

    ``lam``: λ; ``sigma``: σ symbols in order, ``sigma_doc`` their meanings; ``params``:
    symbol → default (the arm's parameters in its order, then the task's); ``definitions``:
    ordered ``(symbol, expr)``, each expr in λ, σ, p and earlier symbols. Named symbols (all
    defined in ``definitions``): ``release``/``catch`` dicts with ``q``, ``qd`` (3-tuples),
    ``pose``/``vel`` (EE ``(x, y, φ)`` and velocity); ``phases`` (release, intercept);
    ``bar`` dict with the flight pose ``pose`` and velocity ``vel`` at ``t_r + λ t_f``, and
    ``release_pose``/``release_vel``; ``motion_release``/``motion_catch``: EE pose and
    velocity recomputed from the polynomials at their ends (for the event constraints);
    ``xi`` (6,) the relative state during the flight, ``xi_catch`` (6,) at ``t_g`` from the
    motion, ``zeta`` the goal (6,). ``g``: gravity; ``t_r``, ``t_f``, ``t_g`` expressions.
    """

    arm: ArmDynamics
    task: RegraspTask
    lam: sympy.Symbol
    sigma: tuple
    sigma_doc: tuple
    params: dict
    definitions: tuple
    phases: tuple
    release: dict
    catch: dict
    bar: dict
    motion_release: dict
    motion_catch: dict
    xi: tuple
    xi_catch: tuple
    zeta: tuple
    g: sympy.Expr
    t_r: sympy.Symbol
    t_f: sympy.Symbol
    t_s: sympy.Symbol
    options: dict

    @property
    def t_g(self) -> sympy.Expr:
        return self.t_r + self.t_f

    def sigma_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sigma)

    def param_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.params)

    def task_param(self, name: str) -> sympy.Symbol:
        for s in self.params:
            if s.name == name:
                return s
        raise KeyError(name)


def boundary_polynomial(degree: int, start, end, free):
    """Coefficients ``c_0 … c_degree`` of ``Q(τ) = Σ c_k τ^k`` with ``Q^(i)(0) = start[i]`` and
    ``Q^(i)(1) = end[i]``; the lowest ``h = len(start) + len(end)`` coefficients are solved
    for (exactly, by an LU solve of the rational h × h system), ``c_h … c_degree = free``.

    Returns a list of sympy expressions, linear in ``start``, ``end`` and ``free``.
    """
    start, end, free = list(start), list(end), list(free)
    h = len(start) + len(end)
    if degree + 1 != h + len(free):
        raise ValueError(f"degree {degree} has {degree + 1} coefficients: {h} boundary conditions "
                         f"leave {degree + 1 - h} free, got {len(free)}")
    if h > degree + 1:
        raise ValueError(f"{h} boundary conditions need a degree of at least {h - 1}")

    def row(k, i, at):  # d^i/dτ^i τ^k at τ = at
        if k < i:
            return sympy.S.Zero
        factor = sympy.factorial(k) / sympy.factorial(k - i)
        return factor * (sympy.S.One if at == 1 else (sympy.S.One if k == i else sympy.S.Zero))

    conditions = [(i, 0, v) for i, v in enumerate(start)] + [(i, 1, v) for i, v in enumerate(end)]
    A = sympy.Matrix([[row(k, i, at) for k in range(h)] for i, at, _ in conditions])
    B = sympy.Matrix([[row(k, i, at) for k in range(h, degree + 1)] for i, at, _ in conditions])
    rhs = sympy.Matrix([v for _, _, v in conditions])
    if free:
        rhs = rhs - B * sympy.Matrix(free)
    solved = A.LUsolve(rhs)
    return [sympy.expand(e) for e in solved] + free


def _poly(coeffs, tau, derivative=0):
    """``d^i/dτ^i Σ c_k τ^k`` (Horner form not needed: CSE shares the powers)."""
    total = sympy.S.Zero
    for k, c in enumerate(coeffs):
        if k >= derivative:
            total += c * sympy.factorial(k) / sympy.factorial(k - derivative) * tau ** (k - derivative)
    return total


class _Defs:
    """Ordered definitions with unique names."""

    def __init__(self, taken):
        self.items: list[tuple[sympy.Symbol, sympy.Expr]] = []
        self.names = set(taken)

    def add(self, name, expr):
        if name in self.names:
            raise ValueError(f"definition {name} defined twice")
        self.names.add(name)
        s = symbol(name)
        self.items.append((s, sympy.sympify(expr)))
        return s

    def vector(self, prefix, exprs):
        return tuple(self.add(f"{prefix}{i + 1}", e) for i, e in enumerate(exprs))


def _solve3(J, rhs):
    """``J⁻¹ rhs`` for a 3 × 3 matrix of symbols, by the adjugate (compact: J's entries are
    definition symbols)."""
    adj = J.adjugate()
    det = J.det(method="berkowitz")
    return [sum(adj[i, j] * rhs[j] for j in range(3)) / det for i in range(3)], det


def _param(params, name, default):
    s = symbol(name)
    if s in params:
        raise ValueError(f"parameter {name} clashes with an arm parameter")
    params[s] = float(default)
    return s


def _gravity(arm, gravity):
    for s in arm.params:
        if s.name == "g":
            return s
    return sympy.Float(gravity, 17)


def phase_polynomials(D, q0, release, catch, w, v, times, release_degree, intercept_degree):
    """The joint polynomials of the three phases, as definitions added to ``D`` in a fixed order.

    ``release = (q_r, qd_r)``, ``catch = (q_g, qd_g)`` (n-tuples), ``q0`` the start at rest,
    ``w``/``v`` the free release/interception coefficients per joint, ``times = (t_r, t_f, t_s)``.
    Returns ``(a, qdd_r, b, qdd_g, c_stop)``: per joint the coefficients of the release phase
    (τ = t/t_r, ``Q(0) = q0``, ``Q'(0) = 0``, ``Q(1) = q_r``, ``Q'(1) = t_r qd_r``), the
    acceleration at release, the interception's (τ = (t − t_r)/t_f, C² at the release, ending at
    ``(q_g, t_f qd_g)``), the acceleration at the catch, and the stop phase's quartic
    (τ = (t − t_g)/t_s, C² from the catch, at rest with q̈ = 0 at τ = 1)."""
    (q_r, qd_r), (q_g, qd_g), (t_r, t_f, t_s) = release, catch, times
    n = len(q0)
    a = []
    for j in range(n):
        coeffs = boundary_polynomial(release_degree, [q0[j], 0], [q_r[j], t_r * qd_r[j]], w[j])
        a.append([D.add(f"a{j + 1}_{k}", c) if k < 4 else c for k, c in enumerate(coeffs)])
    one = sympy.S.One
    qdd_r = D.vector("qdd_r", [_poly(a[j], one, 2) / t_r ** 2 for j in range(n)])
    b = []
    for j in range(n):
        coeffs = boundary_polynomial(intercept_degree, [q_r[j], t_f * qd_r[j], t_f ** 2 * qdd_r[j]],
                                     [q_g[j], t_f * qd_g[j]], v[j])
        b.append([D.add(f"b{j + 1}_{k}", c) if 3 <= k < 5 else c for k, c in enumerate(coeffs)])
    # Q = c0 + c1 τ + c2 τ² + c3 τ³ + c4 τ⁴ with Q'(1) = Q''(1) = 0: c4 = (c1 + c2)/2, c3 = −c1 − 4 c2/3.
    qdd_g = D.vector("qdd_g", [_poly(b[j], one, 2) / t_f ** 2 for j in range(n)])
    c_stop = []
    for j in range(n):
        c0, c1, c2 = q_g[j], t_s * qd_g[j], t_s ** 2 * qdd_g[j] / 2
        c_stop.append([c0, c1, c2, D.add(f"s{j + 1}_3", -c1 - 4 * c2 / 3), D.add(f"s{j + 1}_4", (c1 + c2) / 2)])
    return a, qdd_r, b, qdd_g, c_stop


def regrasp_motion(arm: ArmDynamics, task: RegraspTask = RegraspTask(), *, release_degree: int = 5,
                   intercept_degree: int = 4, direction: int = 1, turns: int = 0,
                   release_orientation: str = "solve", gravity: float = 9.81,
                   catch_velocity: str = "grasp") -> RegraspMotion:
    """The regrasp motion of a planar 3-R arm (:func:`gen.dynamics.planar_arm`) as
    definitions in ``(λ, σ, p)``.

    ``release_degree`` ≥ 3 (K − 3 free coefficients per joint), ``intercept_degree`` ≥ 4;
    ``direction`` ±1: the last link points along (+1) or against (−1) the release velocity;
    ``turns``: extra whole turns of the bar's spin. ``release_orientation``: ``"solve"``
    (default) makes ``q3^r`` the solution of the paper's eq. (6); ``"sample"`` puts ``q3_r`` into σ
    (after ``q2_r``) as in the paper, where eq. (6) is then a binding tolerance constraint
    (``tol_release``) that uniform sampling meets rarely. ``gravity``: used only when the
    arm's gravity is inlined (otherwise the arm's parameter ``g`` is the flight's gravity too).
    ``catch_velocity``: ``"grasp"`` (default) gives the hand at ``t_g`` the velocity of the
    object's material point at the jaw centre (``v_c + ω × (p − c)``: no slip where the jaws
    close) and measures ξ's velocity part there; ``"centre"`` follows the paper's eq. (2)
    literally (the hand's origin moves with the object's centre, which leaves a slip
    ``|ω| |ζ_xy|`` for ``ζ_xy ≠ 0``).

    σ, in order: ``q1_r, q2_r`` (release joints 1–2; and ``q3_r`` with ``"sample"``),
    ``q1_g, q2_g, q3_g`` (catch joints),
    ``w{j}_{k}`` (release coefficient of τ^k, joint j; k = 4…K), ``v{j}_{k}`` (interception
    coefficients, k = 5…), ``t_r`` (release time), ``t_f`` (flight time), ``t_s`` (the stop
    phase's duration); ``t_g = t_r + t_f``, the arm at rest at ``t_g + t_s``.
    """
    if arm.n < 3 or tuple(arm.fk_shape) != (3,):
        raise ValueError(f"regrasp_motion needs a planar n-R arm with n >= 3 (planar_arm); got "
                         f"{arm.n} joints, fk shape {arm.fk_shape}")
    if release_degree < 3 or intercept_degree < 4:
        raise ValueError("release_degree must be ≥ 3 and intercept_degree ≥ 4")
    if direction not in (1, -1):
        raise ValueError("direction must be +1 or −1")
    if release_orientation not in ("solve", "sample"):
        raise ValueError("release_orientation must be 'solve' or 'sample'")
    if catch_velocity not in CATCH_VELOCITIES:
        raise ValueError("catch_velocity must be 'grasp' or 'centre'")
    sampled = release_orientation == "sample"
    n = arm.n
    q_sym = arm.q
    g = _gravity(arm, gravity)

    # ---- parameters: the arm's, then the task's
    params = dict(arm.params)
    P = lambda name, value: _param(params, name, value)  # noqa: E731
    q0 = [P(f"q0_{j + 1}", task.q0[j]) for j in range(n)]
    obj = task.object
    seg, radius = obj.capsule
    m_o, I_o = P("m_o", obj.mass), P("I_o", obj.inertia)
    L_o, r_o, w_o = P("L_o", seg), P("r_o", radius), P("w_o", obj.width)
    zeta_x, zeta_y, zeta_th = (P(nm, v) for nm, v in zip(("zeta_x", "zeta_y", "zeta_th"), task.zeta))
    tau_max = [P(f"tau_max{j + 1}", task.tau_max[j]) for j in range(n)]
    q_min = [P(f"q_min{j + 1}", task.q_min[j]) for j in range(n)]
    q_max = [P(f"q_max{j + 1}", task.q_max[j]) for j in range(n)]
    qd_max = [P(f"qd_max{j + 1}", task.qd_max[j]) for j in range(n)]
    y_floor = P("y_floor", task.floor)
    tol_release, tol_catch = P("tol_release", task.tol_release), P("tol_catch", task.tol_catch)
    clearance, r_link, palm = P("clearance", task.clearance), P("r_link", task.link_radius), P("palm", task.palm)
    a_sep, slip_max = P("a_sep", task.sep_margin), P("slip_max", task.slip_max)

    # ---- σ
    lam = symbol("lmbda")
    sigma = tuple(symbol(name) for name in sigma_layout(n, release_degree, intercept_degree, release_orientation))
    by_name = {s.name: s for s in sigma}
    released = tuple(by_name[f"q{j + 1}_r"] for j in range(n if sampled else n - 1))
    q_g = tuple(by_name[f"q{j + 1}_g"] for j in range(n))
    qd_free_r = tuple(by_name[f"qd{j + 1}_r"] for j in range(n - 3))
    qd_free_g = tuple(by_name[f"qd{j + 1}_g"] for j in range(n - 3))
    w = [[by_name[f"w{j + 1}_{k}"] for k in range(4, release_degree + 1)] for j in range(n)]
    v = [[by_name[f"v{j + 1}_{k}"] for k in range(5, intercept_degree + 1)] for j in range(n)]
    t_r, t_f, t_s = by_name["t_r"], by_name["t_f"], by_name["t_s"]
    sigma_doc = (tuple(f"release angle of joint {j + 1} [rad]" for j in range(len(released)))
                 + tuple(f"catch angle of joint {j + 1} [rad]" for j in range(n))
                 + tuple(f"release rate of joint {j + 1} [rad/s]" for j in range(n - 3))
                 + tuple(f"catch rate of joint {j + 1} [rad/s]" for j in range(n - 3))
                 + tuple(f"release-phase coefficient of tau^{s.name.split('_')[1]}, joint {s.name[1]} [rad]"
                         for row in w for s in row)
                 + tuple(f"interception coefficient of tau^{s.name.split('_')[1]}, joint {s.name[1]} [rad]"
                         for row in v for s in row)
                 + ("release time t_r [s]", "flight time t_f = t_g - t_r [s]",
                    "stop time t_s: the arm and the object come to rest at t_g + t_s [s]"))

    taken = {s.name for s in params} | {s.name for s in sigma} | {lam.name} | {s.name for s in arm.q + arm.qd}
    D = _Defs(taken)
    fk, jac = arm.fk, arm.jacobian

    def at(expr, q):
        return expr.xreplace(dict(zip(q_sym, q)))

    def rot(phi, vx, vy):
        return (sympy.cos(phi) * vx - sympy.sin(phi) * vy, sympy.sin(phi) * vx + sympy.cos(phi) * vy)

    # ---- catch pose of the hand and of the bar
    pose_g = D.vector("pg", [at(fk[i], q_g) for i in range(3)])         # (x, y, φ) of the hand
    dx, dy = rot(pose_g[2], zeta_x, zeta_y)
    bar_g = (D.add("cg_x", pose_g[0] + dx), D.add("cg_y", pose_g[1] + dy),
             D.add("th_g", pose_g[2] + zeta_th + 2 * sympy.pi * turns))

    # ---- release configuration: q3 from eq. (6) (see the module docstring)
    q_last = sympy.Symbol("_q_last", real=True)
    tip = [fk[0].xreplace({q_sym[-1]: q_last}), fk[1].xreplace({q_sym[-1]: q_last})]
    # last link's vector l_n e(θ_n) = (∂y/∂q_n, −∂x/∂q_n); the wrist point does not depend on q_n
    wrist = [sympy.expand(tip[0] - tip[1].diff(q_last)), sympy.expand(tip[1] + tip[0].diff(q_last))]
    if any(e.has(q_last) for e in wrist):
        raise ValueError("the arm's last joint is not a wrist (planar_arm geometry expected)")
    if sampled:
        q_r = released
    else:
        wrist = [at(e, released + (0,)) for e in wrist]
        Dx = D.add("D_x", direction * (bar_g[0] - wrist[0]))
        Dy = D.add("D_y", direction * (bar_g[1] + g * t_f ** 2 / 2 - wrist[1]))
        a12 = sum(released, sympy.S.Zero)  # the absolute angle of link n − 1
        q_r = released + (D.add(f"q{n}_r", sympy.atan2(-sympy.sin(a12) * Dx + sympy.cos(a12) * Dy,
                                                       sympy.cos(a12) * Dx + sympy.sin(a12) * Dy)),)
    pose_r = D.vector("pr", [at(fk[i], q_r) for i in range(3)])
    vel_r = (D.add("vr_x", (bar_g[0] - pose_r[0]) / t_f),
             D.add("vr_y", (bar_g[1] - pose_r[1]) / t_f + g * t_f / 2),
             D.add("om_r", (bar_g[2] - pose_r[2]) / t_f))

    def joint_rates(prefix, q, vel, free):
        """q̇ with J(q) q̇ = vel: joints 1 … n−3 at the sampled ``free`` rates, the last three
        from the 3 × 3 block of J (adjugate solve)."""
        m = n - 3
        J3 = sympy.Matrix(3, 3, [D.add(f"{prefix}{i + 1}{j + 1}", at(jac[i, m + j], q))
                                 for i in range(3) for j in range(3)])
        rhs = [vel[i] - sum((at(jac[i, j], q) * free[j] for j in range(m)), sympy.S.Zero) for i in range(3)]
        sol, _ = _solve3(J3, rhs)
        return tuple(free) + tuple(sol)

    qd_r = D.vector("qd_r", joint_rates("Jr", q_r, vel_r, qd_free_r))

    # ---- catch velocity: the bar's at t_g
    # the hand's velocity at t_g: the object's material point at the jaw centre (no slip), or
    # its centre (the paper's eq. (2)); ω × r = ω (−r_y, r_x) with r = p_g − c_g = −(dx, dy)
    if catch_velocity == "grasp":
        vel_g = (D.add("vg_x", vel_r[0] + vel_r[2] * dy), D.add("vg_y", vel_r[1] - g * t_f - vel_r[2] * dx), vel_r[2])
    else:
        vel_g = (vel_r[0], D.add("vg_y", vel_r[1] - g * t_f), vel_r[2])
    qd_g = D.vector("qd_g", joint_rates("Jg", q_g, vel_g, qd_free_g))

    a, qdd_r, b, qdd_g, c_stop = phase_polynomials(D, q0, (q_r, qd_r), (q_g, qd_g), w, v, (t_r, t_f, t_s),
                                                   release_degree, intercept_degree)
    one = sympy.S.One

    # ---- the hand's state at both ends recomputed from the polynomials (event constraints)
    def hand_state(prefix, coeffs, T):
        qe = D.vector(f"{prefix}q", [_poly(c, one, 0) for c in coeffs])
        qde = D.vector(f"{prefix}qd", [_poly(c, one, 1) / T for c in coeffs])
        qdde = D.vector(f"{prefix}qdd", [_poly(c, one, 2) / T ** 2 for c in coeffs])
        pose = D.vector(f"{prefix}p", [at(fk[i], qe) for i in range(3)])
        vel = D.vector(f"{prefix}v", [sum(at(jac[i, j], qe) * qde[j] for j in range(n)) for i in range(3)])
        return {"q": qe, "qd": qde, "qdd": qdde, "pose": pose, "vel": vel}

    motion_release = hand_state("mr_", a, t_r)
    motion_catch = hand_state("mc_", b, t_f)

    # ---- bar in flight, from the hand's release state as the motion gives it
    s = t_f * lam
    rp, rv = motion_release["pose"], motion_release["vel"]
    bar_pose = (D.add("o_x", rp[0] + rv[0] * s), D.add("o_y", rp[1] + rv[1] * s - g * s ** 2 / 2),
                D.add("o_th", rp[2] + rv[2] * s))
    bar_vel = (rv[0], D.add("ov_y", rv[1] - g * s), rv[2])
    # the bar at t_g (λ = 1), σ-only
    s1 = t_f
    bar_catch_pose = (D.add("oc_x", rp[0] + rv[0] * s1), D.add("oc_y", rp[1] + rv[1] * s1 - g * s1 ** 2 / 2),
                      D.add("oc_th", rp[2] + rv[2] * s1))
    bar_catch_vel = (rv[0], D.add("ocv_y", rv[1] - g * s1), rv[2])

    # ---- phase joint motions (λ-dependent)
    phases = []
    for name, coeffs, start, T, prefix in (("release", a, sympy.S.Zero, t_r, "r"),
                                           ("intercept", b, t_r, t_f, "i"), ("stop", c_stop, t_r + t_f, t_s, "s")):
        qs = [D.vector(f"{prefix}q{'d' * order}_", [_poly(c, lam, order) / T ** order for c in coeffs])
              for order in range(4)]
        phases.append(PhaseMotion(name, start, T, *qs))

    # ---- relative state (the paper's eqs. (2)–(3)) during the flight and at the catch
    def relative(hand_pose, hand_vel, obj_pose, obj_vel):
        phi = hand_pose[2]
        ex, ey = obj_pose[0] - hand_pose[0], obj_pose[1] - hand_pose[1]
        # "grasp": the object's material point at the hand's origin, v_c + ω (−r_y, r_x), r = −(ex, ey)
        vx, vy = ((obj_vel[0] + obj_vel[2] * ey, obj_vel[1] - obj_vel[2] * ex) if catch_velocity == "grasp"
                  else (obj_vel[0], obj_vel[1]))
        return (sympy.cos(phi) * ex + sympy.sin(phi) * ey, -sympy.sin(phi) * ex + sympy.cos(phi) * ey,
                obj_pose[2] - phi, hand_vel[0] - vx, hand_vel[1] - vy, hand_vel[2] - obj_vel[2])

    iq, iqd = phases[1].q, phases[1].qd
    hand_pose = tuple(at(fk[i], iq) for i in range(3))
    hand_vel = tuple(sum(at(jac[i, j], iq) * iqd[j] for j in range(n)) for i in range(3))
    xi = relative(hand_pose, hand_vel, bar_pose, bar_vel)
    xi_catch = relative(motion_catch["pose"], motion_catch["vel"], bar_catch_pose, bar_catch_vel)
    zeta = (zeta_x, zeta_y, zeta_th + 2 * sympy.pi * turns, sympy.S.Zero, sympy.S.Zero, sympy.S.Zero)

    return RegraspMotion(
        arm=arm, task=task, lam=lam, sigma=sigma, sigma_doc=sigma_doc, params=params,
        definitions=tuple(D.items), phases=tuple(phases),
        release={"q": q_r, "qd": qd_r, "qdd": qdd_r, "pose": pose_r, "vel": vel_r},
        catch={"q": q_g, "qd": qd_g, "pose": pose_g, "vel": vel_g, "bar_pose": bar_g},
        bar={"pose": bar_pose, "vel": bar_vel, "catch_pose": bar_catch_pose, "catch_vel": bar_catch_vel,
             "mass": m_o, "length": L_o, "inertia": I_o, "radius": r_o, "width": w_o, "shape": obj.shape},
        motion_release=motion_release, motion_catch=motion_catch,
        xi=xi, xi_catch=xi_catch, zeta=zeta, g=g, t_r=t_r, t_f=t_f, t_s=t_s,
        options={"release_degree": release_degree, "intercept_degree": intercept_degree,
                 "direction": direction, "turns": turns, "release_orientation": release_orientation,
                 "catch_velocity": catch_velocity, "object": obj.shape,
                 "limits": {"tau_max": tuple(tau_max), "q_min": tuple(q_min), "q_max": tuple(q_max),
                            "qd_max": tuple(qd_max), "floor": y_floor, "tol_release": tol_release,
                            "tol_catch": tol_catch, "clearance": clearance, "r_link": r_link, "palm": palm,
                            "a_sep": a_sep, "slip_max": slip_max}},
    )
