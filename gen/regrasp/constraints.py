"""Constraint functions ``Ψ(λ, σ) ≤ 0`` of a regrasp motion and their ``∂Ψ/∂λ`` (Sintov &
Shapiro 2014, §5.2; docs/theory.md §11), emitted through the kernel IR.

    from gen.regrasp import regrasp_motion, regrasp_module
    module = regrasp_module("regrasp3", regrasp_motion(arm, task))
    render_module(module, "numpy")     # psi(lam, sigma, p), dpsi_dlam(lam, sigma, p), …

Every component is dimensionless and ≤ 0 when satisfied, so that one margin ``ε_p`` and one
slope bound ``S_max`` serve all of them (the paper's eq. (14): ``Ψ_λ = max_i Ψ_i``):

- per phase (``release`` at ``t = λ t_r``, ``intercept`` at ``t = t_r + λ t_f``; see
  :mod:`gen.regrasp.motion`, "Time"):
  ``tau{j}_max/min``: ``±τ_j/τ_max,j − 1`` with the inverse dynamics
  ``τ = M q̈ + C q̇ + G + Γ`` (+ the bar's load ``Jᵀ (m_o (ẍ, ÿ + g), I_o φ̈)`` while it is
  held); ``q{j}_max/min``: ``(q_j − q_max,j)/(q_max,j − q_min,j)`` and ``(q_min,j − q_j)/(…)``;
  ``qd{j}_max/min``: ``±q̇_j/q̇_max,j − 1``; ``bar_end{1,2}_floor``: ``(y_floor − y_end)/L_o``
  for both ends of the bar (held, then flying); ``hand_floor`` (interception):
  ``(y_floor − y_ee)/L_o``.
- the interception, physical clearance (:mod:`gen.regrasp.geometry`): ``clear_<piece>``:
  ``(R² − d²)/(L_o + 2 r_o)²`` for each endpoint-to-segment distance ``d`` between the flying
  object's bounding capsule and a link capsule (the last link ending ``palm`` behind the
  jaw centre), ``R = r_o + r_link + clearance``.
- the stop phase (``stop`` at ``t = t_g + λ t_s``): torques with the object held at ζ, joint
  and speed limits, both object ends and the hand above the floor.
- events (functions of σ only, constant in λ, ``∂/∂λ = 0``):
  ``release_parallel``: ``sin²α/tol_release² − 1``, α the angle between the last link and
  the hand's velocity at ``t_r`` (the paper's eq. (6)); ``catch``: ``‖ξ(t_g) − ζ‖²/tol_catch² − 1``
  (the paper's eq. (5)), the angle part as the chord ``(2 sin(Δθ/2))² = 2 − 2 cos Δθ``. Both are recomputed from the
  polynomials (FK at the phase ends), not taken from the construction that satisfies them.
  ``release_separation``: ``(a_sep − ρ̈_x)/g``, ρ̈_x the object's acceleration away from the
  palm along the opening axis at ``t_r`` (:func:`release_separation`); ``catch_slip{1,2}``:
  ``|Δv_k|²/slip_max² − 1`` at the two jaw contacts (:func:`catch_slip`);
  ``uncrossed_link{j}``: the object's and link j's segments do not cross at the release
  (with the endpoint distances along the flight this makes the segment distance ≥ R).

``∂Ψ/∂λ`` is derived symbolically by forward differentiation through the ordered
definitions (:func:`lambda_derivative`): each λ-dependent definition ``s`` gets
``ds/dλ = ∂e/∂λ + Σ ∂e/∂s_j ds_j/dλ``, so the torque's derivative uses the jerk polynomial
and ``∂τ/∂(q, q̇, q̈)`` without expanding the trajectory into the dynamics. The torques, the
clearance's and crossing test's definitions and Ψ itself are first put in CSE'd form
(:func:`shared_pieces`: definitions ``tau_part<k>``, ``geo_part<k>``, ``psi_part<k>``), so the
forward mode runs through small pieces (its size grows with the chain's length, not with the
expanded products' depth), and each partial is taken by :class:`gen.regrasp.derivative.Differentiator`
(sympy's rules, memoised subtrees).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..ir import (AUXILIARY, Argument, Kernel, KernelModule, ModuleMetadata, column, parameter_argument,
                  prune_definitions)
from ..symbols import symbol
from .derivative import Differentiator
from .geometry import chain_points, object_ends, point_segment_distance2, uncrossed
from .motion import PHASES, RegraspMotion

# keeps the release angle's sine finite at zero hand speed [m²/s²]; exact (a Rational), so the
# kernels hold no Float and the emitter's constant hoisting can memoise shared subtrees
EPS_SPEED2 = sympy.Rational(1, 10 ** 12)

KERNEL_NAMES = ("psi", "dpsi_dlam", "torques", "reference", "flight", "relative_state",
                "release_state", "catch_state", "goal_time", "rest_time", "effort_density", "clearance")


@dataclass(frozen=True)
class ConstraintSet:
    """``names[i]`` ↔ ``psi[i]`` ↔ ``dpsi[i]``; ``definitions`` (the motion's) and
    ``derivative_definitions`` (``d_<name>`` = d/dλ of λ-dependent definitions)."""

    names: tuple
    psi: tuple
    dpsi: tuple
    definitions: tuple
    derivative_definitions: tuple
    lam: sympy.Symbol
    torques: tuple = ()


def inverse_dynamics(arm, q, qd, qdd, payload=None) -> sympy.Matrix:
    """``M(q) q̈ + C(q, q̇) q̇ + G(q) + Γ(q̇)`` (n, 1) at the given symbols or expressions.

    ``payload = (mass, inertia, g)`` or ``(mass, inertia, g, (o_x, o_y))``: a rigidly held
    body whose centre is at ``c = p + R(φ) o`` (``p`` the end effector's origin, fk entries 0,
    1; ``o = 0`` by default): adds ``J_cᵀ (m c̈_x, m (c̈_y + g), I φ̈)`` with ``J_c = ∂(c, φ)/∂q``
    and ``(c̈, φ̈) = J_c q̈ + J̇_c q̇``, ``J̇_c = Σ_k ∂J_c/∂q_k q̇_k``.
    """
    n = arm.n
    qdd_m = sympy.Matrix(qdd)
    qd_m = sympy.Matrix(arm.qd)
    tau = arm.M * qdd_m + arm.C * qd_m + arm.G + arm.friction
    if payload is not None:
        mass, inertia, g = payload[:3]
        J = arm.jacobian
        if len(payload) > 3 and any(o != 0 for o in payload[3]):
            ox, oy = payload[3]
            fk = arm.fk
            c, s_ = sympy.cos(fk[2]), sympy.sin(fk[2])
            J = sympy.Matrix([fk[0] + c * ox - s_ * oy, fk[1] + s_ * ox + c * oy, fk[2]]).jacobian(list(arm.q))
        Jdot = sympy.zeros(*J.shape)
        for k in range(n):
            Jdot += J.diff(arm.q[k]) * arm.qd[k]
        acc = J * qdd_m + Jdot * qd_m
        wrench = sympy.Matrix([mass * acc[0], mass * (acc[1] + g), inertia * acc[2]])
        tau = tau + J.T * wrench
    mapping = dict(zip(arm.q, q))
    mapping.update(zip(arm.qd, qd))
    return tau.xreplace(mapping)


def lambda_derivative(entries, definitions, lam, prefix="d_"):
    """Forward-mode ``d/dλ`` of ``entries`` through ordered ``definitions``.

    Returns ``(derivative_definitions, derivatives)``: ``d_<name>`` for every definition
    that depends on λ (directly or through earlier ones), in order, and the entries'
    derivatives in terms of definitions and those symbols.
    """
    deriv: dict = {}
    new = []
    partial = Differentiator()  # shared: the torques and distances repeat subtrees

    def total(expr):
        expr = sympy.sympify(expr)
        out = partial(expr, lam) if expr.has(lam) else sympy.S.Zero
        for s in sorted(expr.free_symbols & deriv.keys(), key=lambda s: s.name):
            out += partial(expr, s) * deriv[s]
        return out

    for s, e in definitions:
        de = total(e)
        if de != 0:
            ds = symbol(prefix + s.name)
            new.append((ds, de))
            deriv[s] = ds
    return tuple(new), tuple(total(e) for e in entries)


def object_scale(motion: RegraspMotion):
    """The object's extent ``L_o + 2 r_o`` (> 0 for every shape): the length that makes the
    floor and clearance constraints dimensionless."""
    return motion.bar["length"] + 2 * motion.bar["radius"]


def held_object_pose(motion: RegraspMotion, q, offset=True):
    """``(c_x, c_y, θ)`` of the object held at ``ζ`` (``offset``) or at the jaw centre with
    ``ξ = 0`` (not ``offset``) by the hand at joint values ``q``."""
    fk = motion.arm.fk
    at = lambda e: e.xreplace(dict(zip(motion.arm.q, q)))  # noqa: E731
    x, y, phi = at(fk[0]), at(fk[1]), at(fk[2])
    if not offset:
        return x, y, phi
    zx, zy, zth = motion.zeta[0], motion.zeta[1], motion.zeta[2]
    return (x + sympy.cos(phi) * zx - sympy.sin(phi) * zy, y + sympy.sin(phi) * zx + sympy.cos(phi) * zy,
            phi + zth)


def limit_constraints(n, lim, phase, torque):
    """``[(name, expr)]``: ``tau{j}_max/min``, ``q{j}_max/min``, ``qd{j}_max/min`` of one phase
    (module docstring) for joints 1…n; ``lim`` the motion's ``options["limits"]``. Shared by
    the planar and the spatial (:mod:`gen.regrasp.spatial`) constraint sets."""
    out = []
    for j in range(n):
        out.append((f"tau{j + 1}_max", torque[j] / lim["tau_max"][j] - 1))
        out.append((f"tau{j + 1}_min", -torque[j] / lim["tau_max"][j] - 1))
    for j in range(n):
        span = lim["q_max"][j] - lim["q_min"][j]
        out.append((f"q{j + 1}_max", (phase.q[j] - lim["q_max"][j]) / span))
        out.append((f"q{j + 1}_min", (lim["q_min"][j] - phase.q[j]) / span))
    for j in range(n):
        out.append((f"qd{j + 1}_max", phase.qd[j] / lim["qd_max"][j] - 1))
        out.append((f"qd{j + 1}_min", -phase.qd[j] / lim["qd_max"][j] - 1))
    return out


def _phase_constraints(motion: RegraspMotion, phase, torque, hoist=None):
    lim = motion.options["limits"]
    fk = motion.arm.fk
    at = lambda e: e.xreplace(dict(zip(motion.arm.q, phase.q)))  # noqa: E731
    L = motion.bar["length"]
    r_o = motion.bar["radius"]
    scale = object_scale(motion)
    out = limit_constraints(motion.arm.n, lim, phase, torque)
    if phase.name == "release":
        _, cy, theta = held_object_pose(motion, phase.q, offset=False)
    elif phase.name == "intercept":
        cy, theta = motion.bar["pose"][1], motion.bar["pose"][2]
    else:
        _, cy, theta = held_object_pose(motion, phase.q)
    for k, sign in ((1, 1), (2, -1)):  # object axis along the end effector's (object's) y axis
        out.append((f"bar_end{k}_floor", (lim["floor"] + r_o - (cy + sign * L / 2 * sympy.cos(theta))) / scale))
    if phase.name != "release":
        out.append(("hand_floor", (lim["floor"] - at(fk[1])) / scale))
    if phase.name == "intercept":
        out += clearance_constraints(motion, phase, hoist)
    return [(f"{phase.name}.{name}", e) for name, e in out]


def _capsule_pieces(motion: RegraspMotion, q, centre, theta, hoist=None):
    """The squared endpoint-to-segment distances between the links at ``q`` and the object
    at ``(centre, θ)``: ``[(link j, name, d²)]``; see :mod:`gen.regrasp.geometry`.
    ``hoist(name)`` → a function making an expression a named definition (or None)."""
    h = (lambda name: None) if hoist is None else hoist
    lim = motion.options["limits"]
    points = chain_points(motion.arm, q, lim["palm"])
    ends = object_ends(centre, theta, motion.bar["length"])
    sphere = motion.bar["shape"] == "sphere"
    pieces = []
    for j in range(motion.arm.n):
        seg = (points[j], points[j + 1])
        for k, end in enumerate(ends[:1] if sphere else ends):
            name = f"link{j + 1}_end{k + 1}"
            pieces.append((j, name, point_segment_distance2(end, *seg, h(name))))
    if not sphere:
        labels = ["base"] + [f"joint{i + 2}" for i in range(motion.arm.n - 1)] + ["palm"]
        for i, (label, point) in enumerate(zip(labels, points)):  # each chain point once
            pieces.append((min(i, motion.arm.n - 1), label, point_segment_distance2(point, *ends, h(label))))
    return pieces


def clearance_constraints(motion: RegraspMotion, phase, hoist=None):
    """``clear_<piece>``: ``(R² − d²)/(L_o + 2 r_o)²`` for every endpoint-to-segment piece
    between the links (capsules of radius ``r_link``) and the flying object (its capsule),
    ``R = r_o + r_link + clearance``. Squared, so that ∂/∂λ has no ``1/d`` (whose enclosure
    is unbounded where an interval of d reaches 0)."""
    lim = motion.options["limits"]
    R = motion.bar["radius"] + lim["r_link"] + lim["clearance"]
    scale = object_scale(motion)
    pose = motion.bar["pose"]
    return [(f"clear_{name}", (R ** 2 - d2) / scale ** 2)
            for _, name, d2 in _capsule_pieces(motion, phase.q, pose[:2], pose[2], hoist)]


def link_gaps(motion: RegraspMotion, phase):
    """Per link, the gap between its capsule and the flying object's: ``min d − r_o − r_link``
    (a plotting output; min as ``(a + b − |a − b|)/2``). Returns ``(definitions, gaps)``: the
    squared distances and projection parameters are definitions ``gap_*`` (``Abs`` of symbols
    is cheap to build; of the expanded expressions it is not)."""
    lim = motion.options["limits"]
    pose = motion.bar["pose"]
    points = chain_points(motion.arm, phase.q, lim["palm"])
    ends = object_ends(pose[:2], pose[2], motion.bar["length"])
    defs = []

    def named(name, expr):
        sym = symbol(name)
        defs.append((sym, expr))
        return sym

    gaps = []
    for j in range(motion.arm.n):
        seg = (points[j], points[j + 1])
        pairs = [(ends[0], seg)]
        if motion.bar["shape"] != "sphere":  # the other end, and both ends of the link against the object
            pairs += [(ends[1], seg), (points[j], ends), (points[j + 1], ends)]
        values = []
        for k, (point, (a, b)) in enumerate(pairs):
            tag = f"gap_link{j + 1}_{k + 1}"
            d2 = point_segment_distance2(point, a, b, lambda e, tag=tag: named(f"{tag}_t", e))
            values.append(named(f"{tag}_d2", d2))
        m = values[0]
        for v in values[1:]:
            m = (m + v - sympy.Abs(m - v)) / 2
        gaps.append(sympy.sqrt(m) - motion.bar["radius"] - lim["r_link"])
    return tuple(defs), gaps


def phase_torques(motion: RegraspMotion):
    """``[τ_release, τ_intercept, τ_stop]``: (n, 1) matrices in the phases' definition symbols
    (the object held at the jaw centre while released, free while intercepted, held at ζ
    while stopping)."""
    arm, bar = motion.arm, motion.bar
    rel, inter, stop = motion.phases
    return [inverse_dynamics(arm, rel.q, rel.qd, rel.qdd, (bar["mass"], bar["inertia"], motion.g)),
            inverse_dynamics(arm, inter.q, inter.qd, inter.qdd),
            inverse_dynamics(arm, stop.q, stop.qd, stop.qdd,
                             (bar["mass"], bar["inertia"], motion.g, (motion.zeta[0], motion.zeta[1])))]


def release_separation(motion: RegraspMotion):
    """``ρ̈_x``: the object's acceleration away from the palm along the opening axis (the
    hand's x) at ``t_r``, in the hand's frame. With ``ρ = R(φ)ᵀ (c − p)`` and ``ρ = ρ̇ = 0`` at
    the release, ``ρ̈ = R(φ)ᵀ (a_obj − a_hand)``: ``e_x(φ) · ((0, −g) − (J q̈ + J̇ q̇))``."""
    arm, mr = motion.arm, motion.motion_release
    q, qd, qdd = mr["q"], mr["qd"], mr["qdd"]
    J = arm.jacobian
    mapping = dict(zip(arm.q, q))
    mapping.update(zip(arm.qd, qd))
    acc = []
    for i in range(2):
        jdot_qd = sum((J[i, j].diff(arm.q[k]) * arm.qd[k] * arm.qd[j] for j in range(arm.n) for k in range(arm.n)),
                      sympy.S.Zero)
        acc.append((sum((J[i, j] * qdd[j] for j in range(arm.n)), sympy.S.Zero) + jdot_qd).xreplace(mapping))
    phi = mr["pose"][2]
    return sympy.cos(phi) * (-acc[0]) + sympy.sin(phi) * (-motion.g - acc[1])


def catch_slip(motion: RegraspMotion):
    """The relative velocities (2-vectors) of the jaws' contact points ``p ± (w_o/2) e_x(φ)``
    and the object's material there at ``t_g``, from the motion's hand state and the flight:
    ``(v_p + ω_h × d) − (v_c + ω_o × (p + d − c))``."""
    mc, bar = motion.motion_catch, motion.bar
    p, vh = mc["pose"], mc["vel"]
    c, vo = bar["catch_pose"], bar["catch_vel"]
    half = bar["width"] / 2
    out = []
    for sign in (1, -1):
        dx, dy = sign * half * sympy.cos(p[2]), sign * half * sympy.sin(p[2])
        rx, ry = p[0] + dx - c[0], p[1] + dy - c[1]
        out.append((vh[0] - vh[2] * dy - (vo[0] - vo[2] * ry), vh[1] + vh[2] * dx - (vo[1] + vo[2] * rx)))
    return out


def event_constraints(motion: RegraspMotion, hoist=None):
    """``[(name, expr)]`` of the events; ``hoist(name) → (tag, expr) → symbol``: makes the
    crossing test's products definitions ``cross_link<j>_<tag>`` (see :func:`uncrossed`)."""
    lim = motion.options["limits"]
    phi = motion.motion_release["pose"][2]
    vx, vy = motion.motion_release["vel"][0], motion.motion_release["vel"][1]
    cross = sympy.cos(phi) * vy - sympy.sin(phi) * vx
    parallel = cross ** 2 / ((vx ** 2 + vy ** 2 + EPS_SPEED2) * lim["tol_release"] ** 2) - 1
    e = [motion.xi_catch[i] - motion.zeta[i] for i in range(6)]
    # the angle's chord 2 − 2 cos Δθ written as (2 sin(Δθ/2))²: the same value without the
    # cancellation near Δθ = 0, which the division by tol_catch² (1e-6) would amplify a millionfold
    dist2 = e[0] ** 2 + e[1] ** 2 + (2 * sympy.sin(e[2] / 2)) ** 2 + e[3] ** 2 + e[4] ** 2 + e[5] ** 2
    catch = dist2 / lim["tol_catch"] ** 2 - 1
    out = [("event.release_parallel", parallel), ("event.catch", catch),
           ("event.release_separation", (lim["a_sep"] - release_separation(motion)) / motion.g)]
    for k, (sx, sy) in enumerate(catch_slip(motion)):
        out.append((f"event.catch_slip{k + 1}", (sx ** 2 + sy ** 2) / lim["slip_max"] ** 2 - 1))
    if motion.bar["shape"] != "sphere":  # a point cannot cross a segment it keeps away from
        q = motion.motion_release["q"]
        points = chain_points(motion.arm, q, lim["palm"])
        cx, cy, theta = held_object_pose(motion, q, offset=False)
        ends = object_ends((cx, cy), theta, motion.bar["length"])
        scale = object_scale(motion)
        for j in range(motion.arm.n):
            link = sympy.sqrt((points[j + 1][0] - points[j][0]) ** 2 + (points[j + 1][1] - points[j][1]) ** 2)
            out.append((f"event.uncrossed_link{j + 1}",
                        -uncrossed(points[j], points[j + 1], *ends, hoist and hoist(f"link{j + 1}"))
                        / (scale * link) ** 2))
    return out


def regrasp_constraints(motion: RegraspMotion) -> ConstraintSet:
    """Ψ (names and expressions) and ∂Ψ/∂λ of ``motion``; see the module docstring.

    The phases' torques become definitions ``tau_<phase>_<j>`` (after the motion's), so their
    λ-derivative is formed once and shared by ``tau_max``/``tau_min`` and the effort."""
    definitions = list(motion.definitions)
    torques = []
    for phase, tau in zip(motion.phases, phase_torques(motion)):
        syms = []
        for j in range(motion.arm.n):
            sym = symbol(f"tau_{phase.name}_{j + 1}")
            definitions.append((sym, tau[j]))
            syms.append(sym)
        torques.append(sympy.Matrix(syms))
    def hoist(name):  # the clearance's projection parameters as definitions clamp_<piece>
        def make(expr):
            sym = symbol(f"clamp_{name}")
            definitions.append((sym, expr))
            return sym
        return make

    # The torques, then the geometry's definitions, then Ψ itself in CSE'd form (chains of pieces
    # tau_part<k>, geo_part<k>, psi_part<k>): each piece is small, so forward mode through them
    # (lambda_derivative) stays linear in the chains' length, where the derivatives of the
    # expanded expressions are ~5× their size (the torques', the distances'); the kernels that
    # use them get the pieces as definitions.
    chain, reduced = shared_pieces(definitions[len(motion.definitions):], "tau_part")
    definitions = definitions[:len(motion.definitions)] + list(chain) + list(reduced)
    n_torques = len(definitions)
    items = []
    for phase, tau in zip(motion.phases, torques):
        items += _phase_constraints(motion, phase, tau, hoist)

    def cross(name):  # the crossing test's products as definitions cross_<name>_<tag>
        def make(tag, expr):
            sym = symbol(f"cross_{name}_{tag}")
            definitions.append((sym, expr))
            return sym
        return make

    items += event_constraints(motion, cross)
    chain, reduced = shared_pieces(definitions[n_torques:], "geo_part")
    definitions = definitions[:n_torques] + list(chain) + list(reduced)
    return constraint_set(items, definitions, motion.lam, torques)


def constraint_set(items, definitions, lam, torques) -> ConstraintSet:
    """The :class:`ConstraintSet` of the named entries ``items`` ((name, expr), in Ψ's order) over
    ``definitions``: one CSE of the entries into ``psi_part`` pieces, then ∂Ψ/∂λ through them.
    Shared by the planar and the spatial Ψ."""
    names = tuple(n for n, _ in items)
    chain, reduced = shared_pieces([(None, e) for _, e in items], "psi_part")
    definitions = tuple(definitions) + chain
    psi = tuple(e for _, e in reduced)
    dd, dpsi = lambda_derivative(psi, prune_definitions(definitions, psi), lam)
    return ConstraintSet(names, psi, dpsi, definitions, dd, lam, tuple(torques))


def shared_pieces(definitions, prefix):
    """``(chain, reduced)``: one CSE over the ``definitions``' expressions (``(symbol, expr)``
    pairs). ``chain``: ordered ``(<prefix><k>, piece)`` (real symbols; each piece in earlier
    pieces and the expressions' own symbols), ``reduced``: the definitions' symbols with their
    expressions in the pieces (the same values up to rounding)."""
    counter = iter(range(10 ** 9))
    pieces = (symbol(f"{prefix}{k}") for k in counter)
    replacements, exprs = sympy.cse([e for _, e in definitions], symbols=pieces, order="canonical")
    return tuple(replacements), tuple((s, e) for (s, _), e in zip(definitions, exprs))


def module_constants(motion, cs: ConstraintSet) -> dict:
    """The constants a regrasp module exports (planar or spatial): σ's names and meanings, the
    constraint names, the phases and their time maps, the motion's options without limits."""
    return {
        "SIGMA": motion.sigma_names(),
        "SIGMA_DOC": tuple(motion.sigma_doc),
        "CONSTRAINTS": cs.names,
        "PHASES": PHASES,
        "TIME_MAP": "release: t = lam * t_r; intercept: t = t_r + lam * t_f; stop: t = t_g + lam * t_s; "
                    "t_g = t_r + t_f",
        "OPTIONS": {k: v for k, v in motion.options.items() if k != "limits"},
    }


def regrasp_module(name: str, motion: RegraspMotion, spec_hash: str = "0" * 64,
                   description: str | None = None) -> KernelModule:
    """The regrasp kernels of ``motion``, vectorised over leading batch axes (numpy: σ
    (N, 1, k) with λ (1, T, 1) broadcast to (N, T, …); CasADi: one Function per kernel).

    - ``psi(lam, sigma, p)`` → Ψ, (..., n_c), names in ``CONSTRAINTS``
    - ``dpsi_dlam(lam, sigma, p)`` → ∂Ψ/∂λ, (..., n_c)
    - ``torques(lam, sigma, p)`` → (..., 2, 3): row 0 the release phase (bar held), row 1 the interception
    - ``reference(lam, sigma, p)`` → (..., 2, 9): per phase (q, q̇, q̈) of the planned joint motion
    - ``flight(lam, sigma, p)`` → (..., 6): the bar's (x, y, θ, ẋ, ẏ, θ̇) at t_r + λ t_f
    - ``relative_state(lam, sigma, p)`` → ξ (..., 6) at t_r + λ t_f (the paper's eqs. (2)–(3))
    - ``release_state(sigma, p)`` / ``catch_state(sigma, p)`` → (..., 12): (q, q̇, EE pose,
      EE velocity) required at t_r / t_g by the construction
    - ``goal_time(sigma, p)`` → (..., 1): t_g = t_r + t_f
    - ``effort_density(lam, sigma, p)`` → (..., 1): Σ_phases T_phase Σ_j (τ_j/τ_max,j)², whose
      integral over λ ∈ [0, 1] is ∫_0^{t_g} Σ_j (τ_j/τ_max,j)² dt

    Module constants: ``SIGMA`` (σ names), ``SIGMA_DOC``, ``CONSTRAINTS``, ``PHASES``,
    ``TIME_MAP``, ``OPTIONS``.
    """
    cs = regrasp_constraints(motion)
    lam = Argument("lam", (motion.lam,), "normalised phase time λ in [0, 1], last axis (1): t = λ t_r in "
                   "the release phase, t = t_r + λ t_f in the interception", AUXILIARY)
    sigma = Argument("sigma", tuple(motion.sigma), "motion parameters σ, last axis ("
                     + ", ".join(motion.sigma_names()) + ")", AUXILIARY)
    p = parameter_argument(motion.params)
    defs = cs.definitions
    torques = cs.torques
    rel, inter, stop = motion.phases
    n_c = len(cs.names)
    n = motion.arm.n

    free = {}  # definition symbol → free symbols, shared by the kernels' prunes (names are unique)

    def kernel(kname, args, entries, shape, output_name, doc, extra_defs=()):
        entries = list(entries)
        used = prune_definitions(tuple(defs) + tuple(extra_defs), entries, free)
        matrix = column(entries) if len(shape) == 1 else sympy.Matrix(shape[0], shape[1], entries)
        return Kernel(kname, args, matrix, shape, output_name, doc, definitions=used)

    gap_defs, gaps = link_gaps(motion, inter)
    lim = motion.options["limits"]
    effort = sum((T * sum(((tau[j] / lim["tau_max"][j]) ** 2 for j in range(motion.arm.n)), sympy.S.Zero)
                  for T, tau in ((motion.t_r, torques[0]), (motion.t_f, torques[1]), (motion.t_s, torques[2]))),
                 sympy.S.Zero)
    R, C = motion.release, motion.catch
    kernels = (
        kernel("psi", (lam, sigma, p), cs.psi, (n_c,), "psi",
               f"Constraint values Ψ(λ, σ), feasible where every entry is <= 0; entries in CONSTRAINTS order. "
               f"Shape (..., {n_c})."),
        kernel("dpsi_dlam", (lam, sigma, p), cs.dpsi, (n_c,), "dpsi",
               f"∂Ψ/∂λ (symbolic, through the motion's definitions). Shape (..., {n_c}).",
               cs.derivative_definitions),
        kernel("torques", (lam, sigma, p), list(torques[0]) + list(torques[1]) + list(torques[2]), (3, n), "tau",
               "Inverse-dynamics joint torques of the planned motion: row 0 release phase (object held) at "
               "t = λ t_r, row 1 interception at t = t_r + λ t_f, row 2 stop (object held at ζ) at "
               f"t = t_g + λ t_s. Shape (..., 3, {n})."),
        kernel("reference", (lam, sigma, p), list(rel.q + rel.qd + rel.qdd) + list(inter.q + inter.qd + inter.qdd)
               + list(stop.q + stop.qd + stop.qdd), (3, 3 * n), "ref",
               f"Planned joint motion (q1..{n}, qd1..{n}, qdd1..{n}): row 0 release phase at t = λ t_r, row 1 "
               f"interception at t = t_r + λ t_f, row 2 stop at t = t_g + λ t_s. Shape (..., 3, {3 * n})."),
        kernel("flight", (lam, sigma, p), list(motion.bar["pose"]) + list(motion.bar["vel"]), (6,), "bar",
               "The bar in free flight at t = t_r + λ t_f: centre (x, y), angle θ and their rates. "
               "Shape (..., 6)."),
        kernel("relative_state", (lam, sigma, p), motion.xi, (6,), "xi",
               "Relative state ξ = ({p_obj}_ee, ṗ_ee − ṗ_obj) at t = t_r + λ t_f (Sintov & Shapiro 2014, eqs. (2)-(3)); "
               "the goal is ξ(1) = (zeta_x, zeta_y, zeta_th, 0, 0, 0). Shape (..., 6)."),
        kernel("release_state", (sigma, p), list(R["q"] + R["qd"] + R["pose"] + R["vel"]), (2 * n + 6,), "release",
               "Required state at release t_r: q, q̇, end-effector pose (x, y, φ) and velocity. "
               f"Shape (..., {2 * n + 6})."),
        kernel("catch_state", (sigma, p), list(C["q"] + C["qd"] + C["pose"] + C["vel"]), (2 * n + 6,), "catch",
               "Required state at the catch t_g: q, q̇, end-effector pose (x, y, φ) and velocity. "
               f"Shape (..., {2 * n + 6})."),
        kernel("goal_time", (sigma, p), [motion.t_g], (1,), "t_g", "Catch time t_g = t_r + t_f. Shape (..., 1)."),
        kernel("rest_time", (sigma, p), [motion.t_g + motion.t_s], (1,), "t_end",
               "Time at rest t_g + t_s (the end of the stop phase). Shape (..., 1)."),
        kernel("effort_density", (lam, sigma, p), [effort], (1,), "effort",
               "Σ over phases of T_phase Σ_j (τ_j/τ_max,j)²: its integral over λ in [0, 1] is the effort "
               "∫ Σ_j (τ_j/τ_max,j)² dt over [0, t_g + t_s]. Shape (..., 1)."),
        kernel("clearance", (lam, sigma, p), gaps, (n,), "gap",
               f"Gap [m] between each link's capsule and the flying object's capsule at t = t_r + λ t_f "
               f"(the least endpoint-to-segment distance minus both radii). Shape (..., {n}).", gap_defs),
    )
    constants = module_constants(motion, cs)
    return KernelModule(
        name=name,
        description=(description if description is not None else
                     f"Dynamic regrasp (SKIP, Sintov & Shapiro 2014) of a {motion.bar['shape']} by a planar "
                     f"{n}-R arm: constraints Ψ(λ, σ) "
                     f"over {len(motion.sigma)} motion parameters; arm: {motion.arm.description}"),
        state=(),
        inputs=(),
        params=dict((s.name, float(v)) for s, v in motion.params.items()),
        domain=(),
        kernels=kernels,
        spec_hash=spec_hash,
        metadata=ModuleMetadata(
            convention="sigma (..., k) in SIGMA order: the motion parameters; lam (..., 1): the normalised "
                       "phase time; no state, no inputs and no domain conditions"),
        constants=constants,
        kind="regrasp",
    )
