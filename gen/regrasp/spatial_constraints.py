"""Constraint functions ``Ψ(λ, σ) ≤ 0`` of a spatial regrasp (:mod:`gen.regrasp.spatial`) and
their ``∂Ψ/∂λ``, emitted through the kernel IR with the same kernel names as the planar module
(:func:`gen.regrasp.constraints.regrasp_module`), so ``nhgen regrasp`` and SKIP plan both.

Every component is dimensionless and ≤ 0 when satisfied:

- per phase (release ``t = λ t_r``, intercept ``t = t_r + λ t_f``, stop ``t = t_g + λ t_s``):
  the torque, joint and speed limits (:func:`gen.regrasp.constraints.limit_constraints`) with
  the inverse dynamics ``M q̈ + C q̇ + G + Γ`` of the arm plus, while the bar is held (release
  and stop), its wrench — by the recursive Newton–Euler algorithm with the bar a body of link 6
  (:func:`phase_torques`, :mod:`gen.dynamics.newton_euler`); ``bar_end{1,2}_floor``:
  ``(floor + r_o − z_end)/(L_o + 2 r_o)``; ``hand_floor``: the wrist centre above the floor.
- the interception (the bar in flight): ``clear_seg<j>_pt<k>``:
  ``((R + h/2)² − d²)/(L_o + 2 r_o)²`` with ``d`` the distance of the bar's sample point k to
  link segment j (:class:`Distances`: the point–segment distance of
  :func:`gen.regrasp.geometry.point_segment_distance2` in 3-D, as definitions),
  ``R = r_o + r_link + clearance`` and ``h = L_o/bar_points``. The samples sit at
  ``−L/2 + h (k + ½)`` along the axis, so every point of the bar's segment is within ``h/2`` of
  one, and ``d_k ≥ R + h/2`` for all k implies a segment–segment distance ``≥ R`` — a
  conservative form without the 3-D segment–segment case analysis (it can reject a toss that
  clears by less than ``h/2``). The segments: the skeleton's
  (:func:`gen.regrasp.spatial.dh_chain_points`, offsets included) and the hand, from the wrist
  centre ``palm`` along the approach axis.
- events (σ only): ``release_parallel``: ``sin²∠(a, v_w)/tol_release² − 1`` from the
  polynomials' end state (the paper's eq. (6)); ``release_spin``: ``|ω|² (L/2)²/slip_max² − 1``
  (the flight model has no spin); ``release_separation``: ``(a_sep − a·(−g e_z − ĉ̈))/g``, the bar's
  acceleration away from the hand point at its centre along the approach axis;
  ``catch``: ``‖ξ(t_g) − ζ‖²/tol_catch² − 1`` with ξ = (centre in the tool frame minus
  ``(0, 0, hold + shift)``, chord of the axes, hand-point minus bar velocity, hand ω);
  ``catch_slip{1,2}``: ``|Δv|²/slip_max² − 1`` at the jaw contacts ``c ± (w_o/2) x_tool``;
  ``wrist_release``/``wrist_catch``: ``(wrist_margin − sin q5)/wrist_margin``.

``∂Ψ/∂λ``: :func:`gen.regrasp.constraints.lambda_derivative` through the definitions (the
recursion's intermediates, the distances' pieces, Ψ in CSE'd form), as the planar module does.
Every kernel is emitted with ``shared_definitions`` (the emitter takes these small definitions
as statements and CSEs the outputs only) and ``sorted_terms=False`` (:class:`gen.ir.Kernel`):
the module's ~2 500 statements print in about a second per backend.
"""

from __future__ import annotations

import sympy

from ..dynamics.newton_euler import Body, inverse_dynamics
from ..ir import (AUXILIARY, Argument, Kernel, KernelModule, ModuleMetadata, column, parameter_argument,
                  prune_definitions)
from ..symbols import symbol
from .constraints import EPS_SPEED2, constraint_set, limit_constraints, module_constants, shared_pieces
from .geometry import EPS_SEGMENT, clamp01
from .spatial import SpatialRegraspMotion, _cross, _dot


def object_scale(motion):
    return motion.bar["length"] + 2 * motion.bar["radius"]


def held_bar(motion: SpatialRegraspMotion, offset):
    """The bar held at ``offset`` along the approach axis as a body of the last link: mass
    ``m_o``, centre ``(0, 0, offset)`` in the tool frame (frame 6, whose z is the approach
    axis), inertia ``diag(I_t, I_t, I_a)`` about its centre."""
    bar = motion.bar
    return Body(bar["mass"], (sympy.S.Zero, sympy.S.Zero, offset), sympy.diag(bar["I_t"], bar["I_t"], bar["I_a"]))


def phase_torques(motion: SpatialRegraspMotion, define=None):
    """``[τ_release, τ_intercept, τ_stop]`` (6-lists): the bar held at ``hold`` while released,
    free while intercepted, held at ``hold + shift`` while stopping; by the recursive
    Newton–Euler algorithm on the arm's DH rows (``motion.dynamics``), the bar a body of link 6,
    its intermediates passed to ``define(name, expr)`` (prefixes ``ner_``, ``nei_``, ``nes_``)."""
    bar = motion.bar
    out = []
    for phase, offset in zip(motion.phases, (bar["hold"], None, bar["hold"] + bar["shift"])):
        payload = () if offset is None else (held_bar(motion, offset),)
        out.append(inverse_dynamics(motion.dynamics, phase.q, phase.qd, phase.qdd, define=define,
                                    prefix=f"ne{phase.name[0]}_", payload=payload))
    return out


def bar_samples(motion, centre, axis):
    """The bar's sample points ``c + (−L/2 + h (k + ½)) u``, k = 0 … m − 1, h = L/m."""
    m = motion.task.bar_points
    L = motion.bar["length"]
    return [tuple(centre[i] + (-L / 2 + L * sympy.Rational(2 * k + 1, 2 * m)) * axis[i] for i in range(3))
            for k in range(m)]


def link_segments(motion, hand):
    """``[(name, a, b)]``: the skeleton's segments at the hand's joints and the hand's capsule."""
    points = hand.skeleton
    segs = [(f"seg{j + 1}", points[j], points[j + 1]) for j in range(len(points) - 1)]
    palm = motion.options["limits"]["palm"]
    segs.append(("hand", hand.w, tuple(hand.w[i] + palm * hand.a[i] for i in range(3))))
    return segs


class Distances:
    """The squared distances of the flying bar's samples to the link segments of one hand
    state, as definitions made by ``define(name, expr) → symbol``: per segment ``seg_<name>_u``
    (3, its direction ``b − a``) and ``seg_<name>_uu`` (``|u|² + ε``), per (segment, sample)
    ``w_<tag>`` (3, ``p − a``), ``clamp_<tag>`` (the projection parameter ``w·u/uu``),
    ``t_<tag>`` (it clamped to [0, 1]), ``e_<tag>`` (3, ``w − t u``) and ``dist2_<tag>``
    (``|e|²``); tag ``<segment>_pt<k>``. Each piece is small, so
    ∂/∂λ through them (:func:`gen.regrasp.constraints.lambda_derivative`) stays small too.
    ``items()``: ``[(segment name, [d² symbol per sample])]``, segments in
    :func:`link_segments` order."""

    def __init__(self, motion, hand, define):
        bar = motion.bar
        samples = bar_samples(motion, bar["centre"], bar["axis"])
        self._items = []
        # u from the points' expressions, not their symbols: the common terms of consecutive
        # skeleton points cancel (a3's 2 cm segment is a difference of two ~0.5 m points), so the
        # interval enclosure of the certified S_max (gen.planners.skip) sees u, not two wide
        # intervals subtracted
        exprs = dict(motion.definitions)
        points = {s: exprs[s] for point in hand.skeleton for s in point if s in exprs}
        for name, a, b in link_segments(motion, hand):
            u = _named(define, f"seg_{name}_u", [sympy.sympify(b[i]).xreplace(points) - sympy.sympify(a[i]).xreplace(points)
                                                  for i in range(3)])
            uu = define(f"seg_{name}_uu", _dot(u, u) + EPS_SEGMENT)
            d2s = []
            for k, p in enumerate(samples):
                tag = f"{name}_pt{k + 1}"
                w = _named(define, f"w_{tag}", [p[i] - a[i] for i in range(3)])
                t = define(f"t_{tag}", clamp01(define(f"clamp_{tag}", _dot(w, u) / uu)))
                e = _named(define, f"e_{tag}", [w[i] - t * u[i] for i in range(3)])
                d2s.append(define(f"dist2_{tag}", _dot(e, e)))
            self._items.append((name, d2s))

    def items(self):
        return list(self._items)


def _named(define, prefix, exprs):
    """``exprs`` (3) as definitions ``<prefix>1…3``; atoms (0, a symbol) stay as they are."""
    return tuple(e if sympy.sympify(e).is_Atom else define(f"{prefix}{i + 1}", e) for i, e in enumerate(exprs))


def _phase_constraints(motion, phase, hand, torque, distances):
    lim = motion.options["limits"]
    bar = motion.bar
    L, r_o = bar["length"], bar["radius"]
    scale = object_scale(motion)
    out = limit_constraints(6, lim, phase, torque)
    if phase.name == "intercept":
        centre, axis = bar["centre"], bar["axis"]
    else:
        off = bar["hold"] if phase.name == "release" else bar["hold"] + bar["shift"]
        centre, axis = tuple(hand.w[i] + off * hand.a[i] for i in range(3)), hand.a
    for k, sign in ((1, 1), (2, -1)):
        out.append((f"bar_end{k}_floor", (lim["floor"] + r_o - (centre[2] + sign * L / 2 * axis[2])) / scale))
    out.append(("hand_floor", (lim["floor"] - hand.w[2]) / scale))
    if phase.name == "intercept":
        R = r_o + lim["link_radius"] + lim["clearance"]
        h = L / motion.task.bar_points
        for name, d2s in distances.items():
            for k, d2 in enumerate(d2s):
                out.append((f"clear_{name}_pt{k + 1}", ((R + h / 2) ** 2 - d2) / scale ** 2))
    return [(f"{phase.name}.{name}", e) for name, e in out]


def relative_state(motion, hand, centre, vel, axis):
    """ξ (12): the bar's centre in the tool frame minus ``(0, 0, hold + shift)``, the axis
    chord ``u − a``, the hand point's velocity at the bar's centre minus the bar's, the hand's ω."""
    bar = motion.bar
    R = [hand.x, _cross(hand.a, hand.x), hand.a]  # the tool frame's axes x, y = z × x, z
    e = tuple(centre[i] - hand.w[i] for i in range(3))
    local = [_dot(R[k], e) for k in range(3)]
    local[2] = local[2] - (bar["hold"] + bar["shift"])
    vh = hand.point_velocity(e)
    return tuple(local) + tuple(axis[i] - hand.a[i] for i in range(3)) + tuple(
        vh[i] - vel[i] for i in range(3)) + tuple(hand.omega)


def event_constraints(motion):
    lim = motion.options["limits"]
    bar, g = motion.bar, motion.g
    hr, hc = motion.hand_release, motion.hand_catch
    out = []
    v = hr.v
    cr = _cross(hr.a, v)
    out.append(("event.release_parallel", _dot(cr, cr) / ((_dot(v, v) + EPS_SPEED2) * lim["tol_release"] ** 2) - 1))
    out.append(("event.release_spin", _dot(hr.omega, hr.omega) * (bar["length"] / 2) ** 2 / lim["slip_max"] ** 2 - 1))
    off = tuple(bar["hold"] * ai for ai in hr.a)
    acc = hr.point_acceleration(off)
    rel = -_dot(hr.a, acc) - g * hr.a[2]  # a · ((0, 0, −g) − c̈_hand)
    out.append(("event.release_separation", (lim["sep_margin"] - rel) / g))
    xi = relative_state(motion, hc, bar["catch_centre"], bar["catch_vel"], bar["axis"])
    out.append(("event.catch", _dot(xi, xi) / lim["tol_catch"] ** 2 - 1))
    half = bar["width"] / 2
    for k, sign in enumerate((1, -1), start=1):
        contact = tuple(bar["catch_centre"][i] + sign * half * hc.x[i] - hc.w[i] for i in range(3))
        vh = hc.point_velocity(contact)
        dv = tuple(vh[i] - bar["catch_vel"][i] for i in range(3))
        out.append((f"event.catch_slip{k}", _dot(dv, dv) / lim["slip_max"] ** 2 - 1))
    out.append(("event.wrist_release", (lim["wrist_margin"] - motion.release["s5"]) / lim["wrist_margin"]))
    out.append(("event.wrist_catch", (lim["wrist_margin"] - motion.catch["s5"]) / lim["wrist_margin"]))
    return out


def spatial_regrasp_constraints(motion: SpatialRegraspMotion):
    """``(ConstraintSet, Distances)``: Ψ, ∂Ψ/∂λ and the definitions (the recursion's
    intermediates, the torques as ``tau_<phase>_<j>``, the clearance's pieces of
    :class:`Distances`), and those distances (the ``clearance`` kernel reads them too)."""
    definitions = list(motion.definitions)

    def define(name, expr):
        sym = symbol(name)
        definitions.append((sym, expr))
        return sym

    torques = []
    for phase, tau in zip(motion.phases, phase_torques(motion, define)):
        torques.append(sympy.Matrix([define(f"tau_{phase.name}_{j + 1}", tau[j]) for j in range(6)]))
    if motion.dynamics is None:  # the expanded torques in CSE'd form (tau_part<k>); the recursion's already are
        n_motion = len(motion.definitions)
        chain, reduced = shared_pieces(definitions[n_motion:], "tau_part")
        definitions[n_motion:] = list(chain) + list(reduced)

    distances = Distances(motion, motion.phase_hands[1], define)  # the bar flies in the interception
    items = []
    for phase, hand, tau in zip(motion.phases, motion.phase_hands, torques):
        items += _phase_constraints(motion, phase, hand, tau, distances)
    items += event_constraints(motion)
    return constraint_set(items, definitions, motion.lam, torques), distances


def link_gaps(motion, distances: Distances):
    """Per segment (skeleton and hand), the sampled gap ``min_k d_k − r_o − r_link`` [m] to the
    flying bar (a plotting output; the certified gap is ``h/2`` less), from the constraints'
    squared distances (:class:`Distances`; min as ``(a + b − |a − b|)/2``, each running minimum
    a definition ``gapmin_<segment>_<k>``, so that ``Abs`` acts on a difference of symbols).
    ``(definitions, gaps)``."""
    lim, bar = motion.options["limits"], motion.bar
    defs, gaps = [], []
    for name, values in distances.items():
        m = values[0]
        for k, v in enumerate(values[1:], start=2):
            sym = symbol(f"gapmin_{name}_{k}")
            defs.append((sym, (m + v - sympy.Abs(m - v)) / 2))
            m = sym
        gaps.append(sympy.sqrt(m) - bar["radius"] - lim["link_radius"])
    return tuple(defs), gaps


def spatial_regrasp_module(name: str, motion: SpatialRegraspMotion, spec_hash: str = "0" * 64,
                           description: str | None = None) -> KernelModule:
    """The regrasp kernels of a spatial ``motion`` (names as the planar module's):

    - ``psi``/``dpsi_dlam(lam, sigma, p)`` → (..., n_c), names in ``CONSTRAINTS``
    - ``torques(lam, sigma, p)`` → (..., 3, 6): per phase (release, intercept, stop)
    - ``reference(lam, sigma, p)`` → (..., 3, 18): per phase (q, q̇, q̈)
    - ``flight(lam, sigma, p)`` → (..., 9): the bar's centre, velocity and (fixed) axis at t_r + λ t_f
    - ``relative_state(lam, sigma, p)`` → ξ (..., 12) during the flight (goal: 0 at λ = 1)
    - ``release_state``/``catch_state(sigma, p)`` → (..., 18): q, q̇, wrist centre, its velocity
    - ``goal_time``, ``rest_time(sigma, p)`` → (..., 1); ``effort_density`` (..., 1);
      ``clearance(lam, sigma, p)`` → (..., n_seg): sampled gaps per segment during the flight
    - ``skeleton(lam, sigma, p)`` → (..., 3, 3 (n_pts + 3)): per phase the skeleton's points, the
      hand's tip and the bar's ends (for plots)
    """
    cs, distances = spatial_regrasp_constraints(motion)
    lam = Argument("lam", (motion.lam,), "normalised phase time λ in [0, 1], last axis (1): t = λ t_r in "
                   "the release phase, t = t_r + λ t_f in the interception, t = t_g + λ t_s in the stop", AUXILIARY)
    sigma = Argument("sigma", tuple(motion.sigma), "motion parameters σ, last axis ("
                     + ", ".join(motion.sigma_names()) + ")", AUXILIARY)
    p = parameter_argument(motion.params)
    defs, torques = cs.definitions, cs.torques
    rel, inter, stop = motion.phases
    n_c = len(cs.names)
    free = {}

    def kernel(kname, args, entries, shape, output_name, doc, extra_defs=()):
        entries = list(entries)
        used = prune_definitions(tuple(defs) + tuple(extra_defs), entries, free)
        matrix = column(entries) if len(shape) == 1 else sympy.Matrix(shape[0], shape[1], entries)
        return Kernel(kname, args, matrix, shape, output_name, doc, definitions=used, shared_definitions=True,
                      sorted_terms=False)

    lim = motion.options["limits"]
    gap_defs, gaps = link_gaps(motion, distances)
    effort = sympy.Add(*[T * sympy.Add(*[(tau[j] / lim["tau_max"][j]) ** 2 for j in range(6)])
                         for T, tau in ((motion.t_r, torques[0]), (motion.t_f, torques[1]), (motion.t_s, torques[2]))])
    R, C = motion.release, motion.catch
    bar = motion.bar
    xi = relative_state(motion, motion.phase_hands[1], bar["centre"], bar["vel"], bar["axis"])
    sk_rows = []
    for phase, hand in zip(motion.phases, motion.phase_hands):
        if phase.name == "intercept":
            centre, axis = bar["centre"], bar["axis"]
        else:
            off = bar["hold"] if phase.name == "release" else bar["hold"] + bar["shift"]
            centre, axis = tuple(hand.w[i] + off * hand.a[i] for i in range(3)), hand.a
        row = [c for pt in hand.skeleton for c in pt]
        row += [hand.w[i] + lim["palm"] * hand.a[i] for i in range(3)]
        for sign in (-1, 1):
            row += [centre[i] + sign * bar["length"] / 2 * axis[i] for i in range(3)]
        sk_rows.append(row)
    n_pts = len(motion.chain)
    kernels = (
        kernel("psi", (lam, sigma, p), cs.psi, (n_c,), "psi",
               f"Constraint values Ψ(λ, σ), feasible where every entry is <= 0; entries in CONSTRAINTS order. "
               f"Shape (..., {n_c})."),
        kernel("dpsi_dlam", (lam, sigma, p), cs.dpsi, (n_c,), "dpsi",
               f"∂Ψ/∂λ (symbolic, through the motion's definitions). Shape (..., {n_c}).",
               cs.derivative_definitions),
        kernel("torques", (lam, sigma, p), list(torques[0]) + list(torques[1]) + list(torques[2]), (3, 6), "tau",
               "Inverse-dynamics joint torques of the planned motion: row 0 release phase (bar held) at "
               "t = λ t_r, row 1 interception at t = t_r + λ t_f, row 2 stop (bar held at hold + shift) at "
               "t = t_g + λ t_s. Shape (..., 3, 6)."),
        kernel("reference", (lam, sigma, p), list(rel.q + rel.qd + rel.qdd) + list(inter.q + inter.qd + inter.qdd)
               + list(stop.q + stop.qd + stop.qdd), (3, 18), "ref",
               "Planned joint motion (q1..6, qd1..6, qdd1..6): row 0 release phase at t = λ t_r, row 1 "
               "interception at t = t_r + λ t_f, row 2 stop at t = t_g + λ t_s. Shape (..., 3, 18)."),
        kernel("flight", (lam, sigma, p), list(bar["centre"]) + list(bar["vel"]) + list(bar["axis"]), (9,), "bar",
               "The bar in free flight at t = t_r + λ t_f: centre (x, y, z), velocity, axis (fixed: no spin). "
               "Shape (..., 9)."),
        kernel("relative_state", (lam, sigma, p), xi, (12,), "xi",
               "Relative state ξ at t = t_r + λ t_f: bar centre in the tool frame minus (0, 0, hold + shift), axis "
               "chord, hand-point minus bar velocity, hand angular velocity; the goal is ξ(1) = 0. Shape (..., 12)."),
        kernel("release_state", (sigma, p), list(R["q"] + R["qd"] + R["w"] + R["v"]), (18,), "release",
               "Required state at release t_r: q, q̇, wrist centre and its velocity. Shape (..., 18)."),
        kernel("catch_state", (sigma, p), list(C["q"] + C["qd"] + C["w"] + C["v"]), (18,), "catch",
               "Required state at the catch t_g: q, q̇, wrist centre and its velocity. Shape (..., 18)."),
        kernel("goal_time", (sigma, p), [motion.t_g], (1,), "t_g", "Catch time t_g = t_r + t_f. Shape (..., 1)."),
        kernel("rest_time", (sigma, p), [motion.t_g + motion.t_s], (1,), "t_end",
               "Time at rest t_g + t_s (the end of the stop phase). Shape (..., 1)."),
        kernel("effort_density", (lam, sigma, p), [effort], (1,), "effort",
               "Σ over phases of T_phase Σ_j (τ_j/τ_max,j)²: its integral over λ in [0, 1] is the effort "
               "∫ Σ_j (τ_j/τ_max,j)² dt over [0, t_g + t_s]. Shape (..., 1)."),
        kernel("clearance", (lam, sigma, p), gaps, (len(gaps),), "gap",
               "Sampled gap [m] between each segment's capsule (skeleton, then the hand) and the flying bar's at "
               f"t = t_r + λ t_f (min over the bar's samples minus both radii). Shape (..., {len(gaps)}).", gap_defs),
        kernel("skeleton", (lam, sigma, p), [e for row in sk_rows for e in row], (3, 3 * (n_pts + 3)), "points",
               f"Per phase (rows: release, intercept, stop) the arm's skeleton points (x, y, z) × {n_pts} (base to "
               "wrist centre), the hand's tip (wrist centre + palm · a), and the bar's two ends, at the phase's "
               f"λ. Shape (..., 3, {3 * (n_pts + 3)})."),
    )
    constants = module_constants(motion, cs)
    return KernelModule(
        name=name,
        description=(description if description is not None else
                     f"Dynamic regrasp (SKIP, Sintov & Shapiro 2014) of a {bar['shape']} by a 6-axis arm with a "
                     f"spherical wrist: constraints Ψ(λ, σ) over {len(motion.sigma)} motion parameters; arm: "
                     f"{motion.arm.description}"),
        state=(), inputs=(),
        params=dict((s.name, float(v)) for s, v in motion.params.items()),
        domain=(), kernels=kernels, spec_hash=spec_hash,
        metadata=ModuleMetadata(
            convention="sigma (..., k) in SIGMA order: the motion parameters; lam (..., 1): the normalised "
                       "phase time; no state, no inputs and no domain conditions"),
        constants=constants, kind="regrasp",
    )
