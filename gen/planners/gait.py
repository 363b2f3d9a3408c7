"""A stratified finger-gaiting planner on a generated grasp module (the five steps of Goodwine n.d.-a).

Task: turn the object by ``angle`` about a palm-frame ``axis`` while every finger stays at its
*station* (a fixed direction d_i in the palm frame, so the fingertips do not travel with the
object: the fingers must gait). Stations (:func:`stations`): half the fingers at the spec's
``grasp.station_angle`` from +axis, the others at that angle from −axis, spread in azimuth.
The spec's ``grasp.lift_height`` and ``grasp.segment_angle`` (module constant ``GAIT``) are
the lifted fingers' gap and the most the object turns per segment.

1. Extended stratified system on S_B: the kernel ``extended_fields`` (eq. (14)). Its fields
   split: the object's twist V_po moves the pose only, and each finger's fields (its S_B
   rolling inputs, its sliding inputs on the stratum where only it is lifted, its bracket)
   act on its own five contact coordinates and depend on them only (``FINGER_LIE``). So the
   pose and each finger are planned as separate systems whose flows commute.
2. Nominal path γ on S_B, per segment (the object turns ``angle/segments``): the orientation
   ``q(t) = exp(t·angle·axis/2) ⊗ q0``; each finger's object coordinates α_o at the object
   point facing its station, α_f and ψ held; gaps 0. A segment's path for finger i starts at
   the state actually reached: ``η(t) = η_nom(t) + (1 − t)(x_i − η_nom(0))``, t ∈ [0, 1].
   Fictitious inputs ``v(t) = E_i(η(t))⁻¹ η̇(t)`` (E_i: the finger's 5×5 block of
   ``extended_fields``).
3. Backward P. Hall coordinates h(1) by integrating the CFS equation ``ḣ = A(h) v`` (the
   generated ``phall_rhs_m<m>``, free nilpotent of order 2 on the finger's generators) from 0.
4. Piecewise-constant controls realising h(1) on every coordinate of degree <= 2, grouped by
   stratum (``gen.planners.motions.grouped_flows``, closed form, exact in the free nilpotent
   group of order 2): blocks of rolling inputs (on S_B, ``roll``) and of sliding inputs (on
   S_B∖i, ``slide``, between a ``lift`` of the finger by ``lift_height`` and a ``lower``)
   alternate, roll | slide | roll | slide | roll — two lifts per finger and segment (three
   when its net slide is small against its brackets). Lifting, sliding and lowering is a
   motion on S_B because eq. (5) holds (eqs. (4)–(7)), and a finger's flows commute with
   every other finger's and the pose's, so each finger's flows form one group. The pose: one
   ``move`` on S_B with the constant body twist that reaches the segment's orientation.
5. The steps are simulated stratum by stratum on the generated kernels
   (``gen.planners.strata.flow``). The finger systems are not nilpotent, so a pass ends
   O(Δ³) off its target (~1e-4 for 3° segments); the next segment starts from the state
   reached, and after the last one correction passes (straight paths to the goal, same
   steps 2–5) run until the contact coordinates are within ``tol`` of the nominal goal.

Force closure is checked along every step (:class:`ClosureWatch`), clearance of the lifted
finger on the offset surface along every slide, and the distance of the moving fingertip to
the others along every step (:class:`FingertipWatch`); a plan that loses force closure or
makes two fingertips collide is refused.
The object's orientation is moved only by V_po, whose fields commute with every contact field,
so it ends at the target to integration tolerance whatever the contact errors are.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
from scipy.integrate import solve_ivp

from .closure import ClosureWatch, ForceClosureLost, grasp_margin
from .ls import flows_coordinates, realize_coordinates
from .motions import grouped_flows, merge_flows, parse_tree, tree_degree
from .strata import flow_samples, lift, stratum_field

CONTACT_TOL = 1e-10  # correction passes stop when every contact coordinate is this close to the goal
CORRECTIONS = 4  # at most this many correction passes per finger after the last segment


class GaitError(ValueError):
    """A gait that cannot be planned (not a sphere object, lost force closure, ...)."""


@dataclass
class GaitStep:
    stratum: str
    kind: str  # move (pose, S_B) | roll (S_B) | lift | slide (S_B∖i) | lower
    inputs: dict  # label → value (constant over the step)
    duration: float
    finger: str | None = None


@dataclass
class GaitPlan:
    steps: list
    segments: int
    axis: np.ndarray
    angle: float
    x0: np.ndarray
    target_q: np.ndarray
    final: np.ndarray | None = None
    orientation_error: float | None = None
    contact_error: float | None = None
    worst_margin: float | None = None
    min_contacts: int | None = None
    lift_height: float = 0.0
    margins: list = field(default_factory=list)  # per step, the worst force-closure margin bound along it
    states: list = field(default_factory=list)  # x0, then the state after each step
    contact_error_along: float | None = None  # max over segment ends of |contact coordinates − nominal|
    correction_passes: int = 0
    realisation_residual: float = 0.0  # max |h(flows) − h(1)| in the free nilpotent group
    clearance: float | None = None  # min gap of a sliding finger over its sampled states
    fingertip_distance: float | None = None  # min surface distance between two fingertip spheres (sampled states)
    fingertip_pair: tuple | None = None  # the two fingers at that distance
    closure_hulls: int = 0  # exact margins computed (convex hulls)
    closure_samples: int = 0  # states at which force closure was checked


def quat_mul(a, b):
    return np.array([a[0] * b[0] - a[1:] @ b[1:], *(a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:]))])


def quat_conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_rot(q):
    w, v = q[0], q[1:]
    hat = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return (w * w - v @ v) * np.eye(3) + 2 * np.outer(v, v) + 2 * w * hat


def quat_angle(a, b) -> float:
    """The rotation angle between unit quaternions a and b, in radians."""
    d = quat_mul(quat_conj(np.asarray(a, float) / np.linalg.norm(a)), np.asarray(b, float) / np.linalg.norm(b))
    return float(2 * np.arctan2(np.linalg.norm(d[1:]), abs(d[0])))  # well conditioned near 0


def gait_settings(k) -> dict:
    """The spec's gait keys (``GAIT``): station angle and segment angle in radians, lift height."""
    gait = getattr(k, "GAIT", None)
    if gait is None:
        raise GaitError("the grasp module has no GAIT constant (station_angle, lift_height): regenerate it")
    return {"station_angle": np.radians(gait["station_angle_deg"]), "lift_height": float(gait["lift_height"]),
            "segment_angle": np.radians(gait["segment_angle_deg"])}


def stations(axis, count, station_angle):
    """(count, 3) unit station directions in the palm frame: even fingers at ``station_angle``
    from +axis, odd ones from −axis, spread in azimuth."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([1.0, 0, 0]) if abs(a[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    out = []
    for i in range(count):
        side = 1.0 if i % 2 == 0 else -1.0
        phi = np.pi * i / max(count, 1) * 2 + (np.pi / 4 if side < 0 else 0.0)
        d = side * np.cos(station_angle) * a + np.sin(station_angle) * (np.cos(phi) * e1 + np.sin(phi) * e2)
        out.append(d / np.linalg.norm(d))
    return np.array(out)


def sphere_chart(d):
    """(u, v) of the sphere chart c = r (cos u cos v, −cos u sin v, sin u) at direction d."""
    return np.arcsin(np.clip(d[2], -1, 1)), np.arctan2(-d[1], d[0])


def initial_state(k, axis, station_angle=None):
    """The object at the identity, each finger at the object point facing its station
    (``station_angle`` in radians; default the spec's)."""
    station_angle = gait_settings(k)["station_angle"] if station_angle is None else station_angle
    x = np.zeros(len(k.STATE))
    x[k.STATE.index("q_w")] = 1.0
    for i, d in enumerate(stations(axis, len(k.FINGERS), station_angle)):
        x[5 * i + 2], x[5 * i + 3] = sphere_chart(d)
    return x


# --------------------------------------------------------------------------------------
# A finger's extended system as a module of its own (for gen.planners.ls)

_VIEWS: dict = {}


def finger_view(k, finger):
    """Finger ``finger``'s extended system in the shape :mod:`gen.planners.ls` reads:
    ``HALL_BASIS``, ``BASIS_INDEX``, ``BASIS``, ``INPUTS`` (its generators, EXTENDED_FIELDS
    labels), ``phall_rhs`` (the generated ``phall_rhs_m<m>``) and ``extended_fields(x)``, the
    generated ``finger_fields_<f>``: (..., 5, s), the grasp's ``extended_fields`` on the
    finger's contact rows ``rows`` and its basis columns ``cols``."""
    key = (id(k), finger)
    cached = _VIEWS.get(key)
    if cached is not None and cached[0] is k:
        return cached[1]
    if not hasattr(k, "FINGER_LIE"):
        raise GaitError("the grasp module has no FINGER_LIE/phall_rhs kernels: regenerate it")
    info = k.FINGER_LIE[finger]
    i = list(k.FINGERS).index(finger)
    rows, cols = slice(5 * i, 5 * i + 5), [list(k.EXTENDED_FIELDS).index(label) for label in info["basis"]]
    view = SimpleNamespace(HALL_BASIS=tuple(info["hall_basis"]), BASIS_INDEX=tuple(info["basis_index"]),
                           BASIS=tuple(info["basis"]), INPUTS=tuple(info["generators"]),
                           phall_rhs=getattr(k, info["phall_rhs"]),
                           extended_fields=getattr(k, f"finger_fields_{finger}"), rows=rows, cols=cols, finger=finger,
                           order=max(tree_degree(parse_tree(info["hall_basis"][j])) for j in info["basis_index"]))
    _VIEWS[key] = (k, view)
    return view


def _chebyshev(nodes: int):
    """Chebyshev–Lobatto nodes t (nodes,) on [0, 1] and the matrix W with (W f)(t_j) = ∫_0^{t_j} f
    for f sampled at the nodes (exact for polynomials of degree < nodes)."""
    from numpy.polynomial import chebyshev as C

    n = nodes - 1
    s = -np.cos(np.pi * np.arange(nodes) / n)  # on [−1, 1], increasing
    V = C.chebvander(s, n)
    integral = np.array([C.chebval(s, C.chebint(np.eye(nodes)[j], lbnd=-1)) for j in range(nodes)]).T
    return (s + 1) / 2, 0.5 * integral @ np.linalg.inv(V)


NODES, WEIGHTS = _chebyshev(33)


def path_coordinates(k, view, x, eta, deta, p=None):
    """Steps 2–3 for one finger: h(1) (N,) of the path ``eta`` on t ∈ [0, 1].

    ``eta(t)``, ``deta(t)``: (S, 5) contact coordinates of the finger and their t-derivative at
    the times t (S,). Fictitious inputs ``v = E(η) \\ η̇`` at Chebyshev nodes (one batched
    kernel call), placed at BASIS_INDEX; ``ḣ = phall_rhs(h, v)`` from h(0) = 0 by Picard
    iteration on the nodes' spectral integration matrix (the CFS equation of order 2 is
    triangular: three sweeps solve it to the quadrature's accuracy)."""
    X = np.repeat(np.asarray(x, float)[None], len(NODES), axis=0)
    X[:, view.rows] = eta(NODES)
    E = view.extended_fields(X, p)
    try:
        w = np.linalg.solve(E, deta(NODES)[..., None])[..., 0]
    except np.linalg.LinAlgError:
        raise GaitError(f"finger {view.finger}: its extended fields lose rank along the nominal path") from None
    V = np.zeros((len(NODES), len(view.HALL_BASIS)))
    V[:, list(view.BASIS_INDEX)] = w
    H = np.zeros_like(V)
    for _ in range(3):
        H = WEIGHTS @ np.asarray(view.phall_rhs(H, V))
    return H[-1]


def _nominal(axis, angle, q0, d, segments, seg, near):
    """The object coordinates (u, v) of the point facing station d over segment ``seg``, as
    functions of t ∈ [0, 1] → (S, 2): values (v continued from ``near``) and t-derivatives.

    The object frame's view of d is b(τ) = R(τ)ᵀ d with R(τ) = Rot(τ·angle·axis) R0, so
    ḃ = −(R(τ)ᵀ ω) × b with ω = angle·axis, and R(τ)ᵀ ω = R0ᵀ ω (ω is along the axis)."""
    R0 = quat_rot(q0)
    body = (angle * axis) @ R0  # R0ᵀ ω

    def b(t):
        th = ((seg + np.asarray(t, float)) / segments * angle)[:, None]
        # Rodrigues: Rot(θ a)ᵀ d = d cos θ − (a × d) sin θ + a (a·d)(1 − cos θ)
        rd = d * np.cos(th) - np.cross(axis, d) * np.sin(th) + axis * (axis @ d) * (1 - np.cos(th))
        return rd @ R0  # rows R0ᵀ Rot(θa)ᵀ d

    def values(t):
        bb = b(t)
        u = np.arcsin(np.clip(bb[:, 2], -1, 1))
        v = np.unwrap(np.arctan2(-bb[:, 1], bb[:, 0]))
        return np.column_stack([u, v + 2 * np.pi * np.round((near - v[0]) / (2 * np.pi))])

    def rates(t):
        bb = b(t)
        db = -np.cross(body, bb) / segments
        du = db[:, 2] / np.sqrt(np.maximum(1 - bb[:, 2] ** 2, 1e-300))
        dv = (bb[:, 1] * db[:, 0] - bb[:, 0] * db[:, 1]) / (bb[:, 0] ** 2 + bb[:, 1] ** 2)
        return np.column_stack([du, dv])

    return values, rates


def _finger_path(x, rows, values=None, rates=None, goal=None, hold=None):
    """η(t) = η_nom(t) + (1 − t)(x_i − η_nom(0)) and η̇ for a finger's rows, and η_nom(1):
    η_nom holds α_f and ψ at ``hold``'s values (5,) and moves α_o by ``values``/``rates``, or
    is the constant ``goal``."""
    xi = np.asarray(x[rows], float)

    def nominal(t):
        t = np.atleast_1d(np.asarray(t, float))
        if goal is not None:
            return np.repeat(goal[None], len(t), axis=0)
        out = np.repeat(np.asarray(hold, float)[None], len(t), axis=0)
        out[:, 2:4] = values(t)
        return out

    e0 = xi - nominal(0.0)[0]

    def eta(t):
        t = np.atleast_1d(np.asarray(t, float))
        return nominal(t) + (1 - t)[:, None] * e0

    def deta(t):
        t = np.atleast_1d(np.asarray(t, float))
        out = np.repeat(-e0[None], len(t), axis=0)
        if goal is None:
            out[:, 2:4] += rates(t)
        return out

    return eta, deta, nominal(1.0)[0]


class FingertipWatch:
    """Fingertip–fingertip distances along a plan (spherical fingertips, ``FINGERTIP_RADII``).

    A fingertip's centre, in the object's frame, is its object point (``position_object_at_<f>``:
    the contact point, or the point a lifted finger faces) plus ``(r_f + h)`` times the object's
    outward unit normal there (``frame_object_at_<f>``'s third column): the fingertip touches
    the object along that normal, or hovers at gap h above it. Two fingertips are apart when
    their centres are more than r_i + r_j apart; :meth:`check` records the least surface
    distance ``|c_i − c_j| − r_i − r_j`` of the moving finger to every other one over a step's
    sampled states and raises :class:`GaitError` when it is negative (the tips overlap).
    Fingertips that are not spheres are not checked (``skipped``)."""

    def __init__(self, k, p=None):
        self.k, self.p = k, p
        radii = getattr(k, "FINGERTIP_RADII", None) or {}
        self.radii = {f: r for f, r in radii.items() if r is not None}
        self.skipped = [f for f in k.FINGERS if f not in self.radii]
        self.distance, self.pair = np.inf, None

    def centres(self, X, finger) -> np.ndarray:
        """(S, 3) centres of ``finger``'s fingertip at the states X (S, n), object frame."""
        X = np.atleast_2d(X)
        points = np.asarray(getattr(self.k, f"position_object_at_{finger}")(X, self.p, check=False))
        normal = np.asarray(getattr(self.k, f"frame_object_at_{finger}")(X, self.p, check=False))[..., 2]
        normal = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
        gap = X[:, self.k.STATE.index(f"h_{finger}")]
        return points + (self.radii[finger] + gap)[:, None] * normal

    def check(self, X, finger, where="", all_pairs=False) -> float:
        """The least distance of ``finger`` to the others (of every pair, ``all_pairs``) over
        the states X (S, n); the other fingers do not move during a step, so their centres
        are taken at X[0]."""
        X = np.atleast_2d(X)
        names = list(self.radii)
        if all_pairs:
            pairs = [(f, g) for i, f in enumerate(names) for g in names[i + 1:]]
        elif finger in self.radii:
            pairs = [(finger, g) for g in names if g != finger]
        else:
            return np.inf
        cache = {}

        def centres(f):
            if f not in cache:
                cache[f] = self.centres(X if all_pairs or f == finger else X[:1], f)
            return cache[f]

        worst = np.inf
        for f, g in pairs:
            d = float(np.min(np.linalg.norm(centres(f) - centres(g), axis=-1))) - self.radii[f] - self.radii[g]
            if d < self.distance:
                self.distance, self.pair = d, (f, g)
            worst = min(worst, d)
            if d < 0:
                raise GaitError(f"fingertips {f} and {g} collide{' ' + where if where else ''}: their "
                                f"spheres overlap by {-d:.3g}")
        return worst


@dataclass
class _Run:
    """The simulation of a plan: steps, states, force closure, clearance."""

    k: object
    p: object
    x: np.ndarray
    watch: ClosureWatch | None
    rtol: float
    atol: float
    samples: int
    steps: list = field(default_factory=list)
    states: list = field(default_factory=list)
    margins: list = field(default_factory=list)
    clearance: float = np.inf
    tips: "FingertipWatch | None" = None

    def record(self, stratum, kind, inputs, duration, finger, field_fn, tau, rows=None):
        """Append a step and simulate it: flow ``field_fn`` for ``tau`` — on the whole state, or
        (``rows``) on those coordinates only, the field being a function of them."""
        self.steps.append(GaitStep(stratum, kind, inputs, duration, finger))
        try:
            if kind in ("lift", "lower"):  # flows along the constant field ∂/∂h: x + τ ∂/∂h exactly
                end = self.x + tau * field_fn(self.x)
                X = self.x + np.linspace(0.0, 1.0, self.samples)[:, None] * (end - self.x)
            elif rows is None:  # the field skips the domain check: it is made at the sampled states
                end, X = flow_samples(field_fn, self.x, tau, self.samples, self.rtol, self.atol)
            else:
                y, Y = flow_samples(field_fn, self.x[rows], tau, self.samples, self.rtol, self.atol)
                end, X = self.x.copy(), np.repeat(self.x[None], len(Y), axis=0)
                end[rows], X[:, rows] = y, Y
            self.k.check_domain(X, self.p, where=f"{kind} on {stratum}")
        except ValueError as err:  # the kernels' SingularityError: a chart pole, a singular contact
            raise GaitError(f"step {len(self.steps)} ({kind} on {stratum}) reaches a singular state: {err}") from None
        if self.watch is not None:
            try:
                self.margins.append(self.watch.check(X, stratum, len(self.steps)))
            except ForceClosureLost as err:
                raise GaitError(f"force closure lost during step {len(self.steps)} ({kind} on {stratum}"
                                f"{', finger ' + finger if finger else ''}): margin {err.margin:.3g}") from None
        if kind == "slide":
            h = self.k.STATE.index(f"h_{finger}")
            self.clearance = min(self.clearance, float(np.min(X[:, h])))
        if self.tips is not None and finger is not None:
            self.tips.check(X, finger, f"during step {len(self.steps)} ({kind} on {stratum}, finger {finger})")
        self.x = end
        self.states.append(end)


def _finger_field(k, view, x, column, sign, p):
    """Column ``column`` of finger ``view.finger``'s ``finger_fields`` (times ``sign``) as a field
    of its contact coordinates (the rest of the state held at x): the stratum's field of that
    input, which is zero off those rows."""
    fields = getattr(k, f"finger_fields_{view.finger}")
    z = np.array(x, float)

    def field_fn(y):
        z[view.rows] = y
        return sign * fields(z, p, check=False)[:, column]

    return field_fn


def _finger_pass(run, k, view, eta, deta, lift_height, p, realisation="grouped"):
    """Steps 3–5 for one finger along (eta, deta): CFS coordinates, their flows, the steps.
    Returns the max |residual| of the realisation in the free nilpotent group.

    ``realisation``: ``"grouped"`` (:func:`grouped_flows`, the default) or ``"single"``
    (``gen.planners.ls.realize_coordinates``: eq. (11)'s bracket motions for every coordinate
    refined by Gauss–Newton, flows of the two strata interleaved — the one-system LS
    machinery, kept as the benchmark's baseline)."""
    h = path_coordinates(k, view, run.x, eta, deta, p)
    if realisation == "single":
        flows = merge_flows(realize_coordinates(view, h, order=view.order)[0], drop_zero=True)
    else:
        flows, _ = grouped_flows(h, view.HALL_BASIS, [":" in label for label in view.INPUTS], view.order)
    # the realisation checked on the generated CFS equation (independent of the closed form)
    reached = flows_coordinates(view, [i for i, _ in flows], [t for _, t in flows]) if flows else np.zeros_like(h)
    coords = [j for j, label in enumerate(view.HALL_BASIS) if tree_degree(parse_tree(label)) <= view.order]
    residual = float(np.max(np.abs(reached[coords] - h[coords])))
    finger = view.finger
    up = False
    for i, tau in merge_flows(flows, drop_zero=True):
        label = view.INPUTS[i]
        sign = float(np.sign(tau))
        field_fn = _finger_field(k, view, run.x, i, sign, p)
        if ":" in label:  # a sliding input of the stratum where only this finger is lifted
            stratum, name = label.split(":")
            if not up:
                run.record(stratum, "lift", {f"v_z_{finger}": 1.0}, lift_height, finger, lift(k, finger, p),
                           lift_height)
                up = True
            run.record(stratum, "slide", {name: sign}, abs(tau), finger, field_fn, abs(tau), view.rows)
        else:
            if up:
                run.record("S_B", "lower", {f"v_z_{finger}": -1.0}, lift_height, finger, lift(k, finger, p),
                           -lift_height)
                up = False
            run.record("S_B", "roll", {label: sign}, abs(tau), finger, field_fn, abs(tau), view.rows)
    if up:
        run.record("S_B", "lower", {f"v_z_{finger}": -1.0}, lift_height, finger, lift(k, finger, p), -lift_height)
    return residual


def plan_gait(k, axis, angle, segments=None, lift_height=None, x0=None, p=None, check=True, say=None,
              rtol=1e-12, atol=1e-13, station_angle=None, directions=None, tol=CONTACT_TOL,
              corrections=CORRECTIONS, samples=5, realisation="grouped"):
    """Plan and simulate a gait turning the object by ``angle`` (rad) about ``axis`` (module doc).

    ``lift_height``, ``station_angle`` (rad): default the spec's (``GAIT``); ``segments``:
    default ``ceil(|angle| / segment_angle)``, at least 12.
    ``directions`` (N, 3): the stations (default :func:`stations` at ``station_angle``);
    ``x0``: the start (default: the object at the identity, each finger at the point facing its
    station); ``samples``: states per flow at which force closure is checked."""
    say = say or (lambda message: None)
    settings = gait_settings(k)
    lift_height = settings["lift_height"] if lift_height is None else lift_height
    station_angle = settings["station_angle"] if station_angle is None else station_angle
    if getattr(k, "OBJECT_SURFACE", None) != "sphere":
        raise GaitError("the gait planner needs a sphere object (its chart is inverted in closed form)")
    axis = np.asarray(axis, float)
    if np.linalg.norm(axis) == 0:
        raise GaitError("the rotation axis must not be zero")
    if realisation not in ("grouped", "single"):
        raise GaitError(f"realisation: expected 'grouped' or 'single'; got {realisation!r}")
    if not lift_height > 0:
        raise GaitError(f"the lift height must be positive; got {lift_height!r}")
    axis = axis / np.linalg.norm(axis)
    fingers = list(k.FINGERS)
    n_f = len(fingers)
    segments = segments or max(12, int(np.ceil(abs(angle) / settings["segment_angle"] - 1e-9)))
    dirs = stations(axis, n_f, station_angle) if directions is None else np.asarray(directions, float)
    dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    x = initial_state(k, axis, station_angle) if x0 is None else np.asarray(x0, float).copy()
    x_start = x.copy()  # α_f and ψ of the nominal path
    iq = k.STATE.index("q_w")
    q0 = x[iq:iq + 4].copy()
    views = [finger_view(k, f) for f in fingers]
    lifted_of = {f: next(s for s, d in k.STRATA.items() if d["lifted"] == [f]) for f in fingers}
    watch = ClosureWatch(k, p) if check else None
    run = _Run(k, p, x, watch, rtol, atol, samples)
    if check:
        run.tips = FingertipWatch(k, p)
        run.tips.check(x, None, "at the start", all_pairs=True)
    run.states.append(x.copy())
    plan = GaitPlan(run.steps, segments, axis, angle, x.copy(), None, lift_height=lift_height)
    if check:  # the grasp must hold at the start on every stratum the gait uses
        for stratum in ["S_B"] + [lifted_of[f] for f in fingers]:
            margin = grasp_margin(k, x, stratum, p)
            if margin <= 0:
                raise GaitError(f"force closure lost at the start on {stratum}: margin {margin:.3g}")
    dt = 1.0 / segments
    residual, along = 0.0, 0.0
    for seg in range(segments):
        half = 0.5 * angle * (seg + 1) * dt
        q_target = quat_mul(np.array([np.cos(half), *(np.sin(half) * axis)]), q0)
        dq = quat_mul(quat_conj(run.x[iq:iq + 4]), q_target)  # body rotation of this segment
        dq = dq if dq[0] >= 0 else -dq
        s = np.linalg.norm(dq[1:])
        omega = (2 * np.arctan2(s, dq[0]) * dq[1:] / s if s > 0 else np.zeros(3)) / dt
        move = {label: 0.0 for label in k.STRATA["S_B"]["inputs"]}
        for j, name in enumerate(("omega_po_x", "omega_po_y", "omega_po_z")):
            move[name] = float(omega[j])
        run.record("S_B", "move", move, dt, None, stratum_field(k, "S_B", move, p, check=False), dt)
        goals = []
        for view, d in zip(views, dirs):
            values, rates = _nominal(axis, angle, q0, d, segments, seg, run.x[view.rows][3])
            eta, deta, goal = _finger_path(run.x, view.rows, values, rates, hold=x_start[view.rows])
            residual = max(residual, _finger_pass(run, k, view, eta, deta, lift_height, p, realisation))
            goals.append(goal)
            along = max(along, float(np.max(np.abs(run.x[view.rows] - goal))))
        if seg % max(1, segments // 10) == 0:
            say(f"gait: segment {seg + 1} of {segments} (contact coordinates within {along:.2g} of the nominal)")
    passes = 0
    for view, goal in zip(views, goals):  # correction passes: straight paths to the nominal goal
        for _ in range(corrections):
            error = float(np.max(np.abs(run.x[view.rows] - goal)))
            if error <= tol:
                break
            eta, deta, _ = _finger_path(run.x, view.rows, goal=goal)
            residual = max(residual, _finger_pass(run, k, view, eta, deta, lift_height, p, realisation))
            passes += 1
            if float(np.max(np.abs(run.x[view.rows] - goal))) >= error:
                break
    x = run.x
    plan.target_q = q_target
    plan.final = x
    plan.states = run.states
    plan.orientation_error = quat_angle(x[iq:iq + 4], q_target)
    plan.contact_error = float(max(np.max(np.abs(x[v.rows] - g)) for v, g in zip(views, goals)))
    plan.contact_error_along = along
    plan.correction_passes = passes
    plan.realisation_residual = residual
    plan.clearance = run.clearance if np.isfinite(run.clearance) else None  # None: no finger slid
    if run.tips is not None and np.isfinite(run.tips.distance):
        plan.fingertip_distance, plan.fingertip_pair = run.tips.distance, run.tips.pair
    if check:
        run.margins.append(grasp_margin(k, x, "S_B", p))
        plan.closure_hulls, plan.closure_samples = watch.exact + 1, watch.samples + 1
    plan.margins = run.margins
    plan.worst_margin = float(min(run.margins)) if run.margins else None
    plan.min_contacts = min(len(k.STRATA[step.stratum]["contacts"]) for step in run.steps)
    return plan


def plan_json(plan: GaitPlan, k) -> dict:
    """plan.json of a gait (schema in README, Finger gaiting)."""
    return {
        "kind": "gait",
        "axis": [float(a) for a in plan.axis],
        "angle_rad": float(plan.angle),
        "segments": plan.segments,
        "lift_height": plan.lift_height,
        "state_names": list(k.STATE),
        "x0": [float(v) for v in plan.x0],
        "final": [float(v) for v in plan.final],
        "target_quaternion": [float(v) for v in plan.target_q],
        "orientation_error_rad": plan.orientation_error,
        "contact_error": plan.contact_error,
        "contact_error_along": plan.contact_error_along,
        "correction_passes": plan.correction_passes,
        "clearance": plan.clearance,
        "fingertip_distance": plan.fingertip_distance,
        "fingertip_pair": list(plan.fingertip_pair) if plan.fingertip_pair else None,
        "worst_force_closure_margin": plan.worst_margin,
        "force_closure_samples": plan.closure_samples,
        "min_contacts": plan.min_contacts,
        "steps": [{"stratum": s.stratum, "kind": s.kind, "finger": s.finger, "duration": s.duration,
                   "inputs": s.inputs} for s in plan.steps],
    }


def contact_paths(plan: GaitPlan, k, p=None) -> dict:
    """Each finger's contact point on the object along the plan, in the object's body frame:
    ``{finger: (points (S, 3), lifted (S,) bool)}`` over ``plan.states`` (S = steps + 1), the
    point being where the finger touches (or, lifted, faces) the object — the generated
    ``position_object_at_<f>`` at the finger's object coordinates."""
    X = np.asarray(plan.states, float)
    out = {}
    for f in k.FINGERS:
        points = np.asarray(getattr(k, f"position_object_at_{f}")(X, p), float)
        out[f] = (points, X[:, k.STATE.index(f"h_{f}")] > 0)
    return out


def plot_gait(plan: GaitPlan, k, path, title="") -> str:
    """Left: the object's turned angle and each finger's gap against (step) time; right: the
    fingertip paths on the object in 3-D (body frame; solid in contact, dotted while lifted,
    a dot where each starts), like Goodwine's Fig. 11."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    t = np.concatenate([[0.0], np.cumsum([step.duration for step in plan.steps])])
    X = np.asarray(plan.states)
    iq = k.STATE.index("q_w")
    turned = [2 * np.arctan2(np.linalg.norm(quat_mul(quat_conj(plan.x0[iq:iq + 4]), x[iq:iq + 4])[1:]),
                             abs(quat_mul(quat_conj(plan.x0[iq:iq + 4]), x[iq:iq + 4])[0])) for x in X]
    fig = plt.figure(figsize=(13, 6.5))
    grid = fig.add_gridspec(len(k.FINGERS) + 1, 2, width_ratios=(1.1, 1))
    ax = fig.add_subplot(grid[0, 0])
    ax.plot(t, np.degrees(turned), color="k")
    ax.set_ylabel("turned (deg)")
    paths = contact_paths(plan, k)
    colours = dict(zip(k.FINGERS, ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")))
    for row, f in enumerate(k.FINGERS, start=1):
        ax = fig.add_subplot(grid[row, 0], sharex=ax)
        ax.plot(t, X[:, k.STATE.index(f"h_{f}")], color=colours.get(f, "k"))
        ax.set_ylabel(f"h_{f}")
    ax.set_xlabel("time")
    ax3 = fig.add_subplot(grid[:, 1], projection="3d")
    radius = max(float(np.max(np.linalg.norm(points, axis=1))) for points, _ in paths.values())
    u, v = np.meshgrid(np.linspace(-np.pi, np.pi, 37), np.linspace(-np.pi / 2, np.pi / 2, 19))
    ax3.plot_wireframe(radius * np.cos(v) * np.cos(u), radius * np.cos(v) * np.sin(u), radius * np.sin(v),
                       color="0.8", linewidth=0.4)
    for f, (points, lifted) in paths.items():
        colour = colours.get(f, "k")
        touching = np.where(lifted[:, None], np.nan, points)
        ax3.plot(*touching.T, color=colour, lw=1.2, label=f"finger {f}")
        ax3.plot(*np.where(lifted[:, None], points, np.nan).T, color=colour, lw=0.8, ls=":")
        ax3.scatter(*points[0], color=colour, s=25)
    ax3.set(xlabel="x", ylabel="y", zlabel="z", title="fingertip paths on the object (body frame)")
    ax3.set_box_aspect((1, 1, 1))
    ax3.legend(loc="upper left", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return str(path)
