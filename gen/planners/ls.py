"""Lafferriere–Sussmann steering with the generated kernels (Goodwine n.d.-a §3, docs/theory.md §5).

Run time uses numpy, scipy and the generated module only.

Conventions (stated once, used everywhere here):

* ``h`` is the vector of backward P. Hall coordinates over the whole ``k.HALL_BASIS``
  (shape (N,)), ``S = e^{h_N B_N} ⋯ e^{h_1 B_1}``, and ``ḣ = A(h) v`` is
  ``k.phall_rhs(h, v)`` for ``Ṡ = S Σ B_i v_i`` (v in HALL_BASIS slots, zero outside BASIS).
* Right multiplication appends a flow: under the controls ``[(t1, u1), (t2, u2)]`` (first
  segment first) ``S = e^{t1 Σu1_i B_i} e^{t2 Σu2_i B_i}`` — the formal product's *leftmost*
  factor is the *first* flow. Hence ``x(T) = φ_{b_1}^{h_1} ∘ ⋯ ∘ φ_{b_N}^{h_N}(x0)`` (exact
  for a system nilpotent of order ≤ the truncation): the factor ``e^{h_N B_N}`` acts first.
* Coordinates reached by given piecewise-constant controls are computed by integrating
  ``phall_rhs`` along the actual input sequence (:func:`phall_coordinates`), so no ordering
  of factors has to be mapped by hand. With constant v the solution of the graded
  (triangular) CFS equation is a polynomial of degree ≤ depth in t, which Picard iteration
  on depth+1 collocation nodes integrates exactly.

Algorithm (:func:`steer_ls`), per pass from the current state x to a target w:
1. nominal path ``x(t) = x + (t/T)(w − x)``; fictitious inputs ``v(t)`` solving
   ``extended_fields(x(t)) v = ẋ`` (exact solve when s = n, least squares otherwise);
2. ``h(T)`` by integrating ``phall_rhs`` from ``h(0) = 0`` with ``v`` placed at
   ``BASIS_INDEX`` (:func:`nominal_coordinates`);
3. real controls realising ``h(T)`` on the coordinates of degree ≤ ``order`` (default: the
   highest degree in BASIS): a sequence of single-input flows, started from the bracket
   motions of ``gen.planners.motions`` for ``e^{h_N B_N}`` … ``e^{h_1 B_1}`` (that order in
   time) and refined by Gauss–Newton on all flow times (:func:`realize_coordinates`),
   using the dilation symmetry of the free nilpotent group to work at unit scale;
4. the controls are simulated on the real generated ODE; for non-nilpotent systems the
   pass is repeated from the reached state until the error stops decreasing, and the
   straight line is split into waypoints (``subdivide``) when a pass does not contract.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .motions import bracket_flows, flows_to_segments, hall_trees, merge_flows, tree_degree
from .simulate import PlannerSingularity, Trajectory, _state_text, simulate

__all__ = ["LSPass", "LSResult", "steer_ls", "nominal_coordinates", "realize_coordinates",
           "phall_coordinates", "flows_coordinates", "hall_structure"]


# --------------------------------------------------------------------------------------
# Structure of the generated Hall basis


@dataclass(frozen=True)
class HallStructure:
    """What the planners need to know about ``k.HALL_BASIS``.

    trees: P. Hall trees (ints = generators, 0-based; pairs = brackets), HALL_BASIS order.
    degrees: (N,) their degrees. m: number of generators (= len(INPUTS)). depth: max degree.
    basis_index: (s,) indices of BASIS in HALL_BASIS. weights: (depth+1, depth+1)
    integration matrix on the collocation nodes ``linspace(0, 1, depth+1)``.
    """

    trees: tuple
    degrees: np.ndarray
    m: int
    depth: int
    basis_index: np.ndarray
    weights: np.ndarray


_STRUCTURES: dict = {}


def hall_structure(k) -> HallStructure:
    key = id(k)
    cached = _STRUCTURES.get(key)
    if cached is not None and cached[0] is k:
        return cached[1]
    for name in ("HALL_BASIS", "BASIS_INDEX", "phall_rhs", "extended_fields"):
        if not hasattr(k, name):
            raise ValueError(f"the generated module has no {name}: its spec needs a `lie:` section")
    trees = hall_trees(k)
    m = len(k.INPUTS)
    if tuple(trees[:m]) != tuple(range(m)):
        raise ValueError(f"HALL_BASIS must start with the generators g1..g{m}; got {k.HALL_BASIS[:m]}")
    degrees = np.array([tree_degree(t) for t in trees])
    depth = int(degrees.max())
    nodes = np.linspace(0.0, 1.0, depth + 1)
    powers = np.arange(depth + 1)
    vander = nodes[:, None] ** powers[None, :]
    integral = nodes[:, None] ** (powers[None, :] + 1) / (powers[None, :] + 1)
    weights = integral @ np.linalg.inv(vander)
    st = HallStructure(trees, degrees, m, depth, np.asarray(k.BASIS_INDEX, dtype=int), weights)
    _STRUCTURES[key] = (k, st)
    return st


# --------------------------------------------------------------------------------------
# Exact CFS flows for constant inputs


_BOUND = threading.local()  # per thread: (id(k), count) → (k, phall_rhs bound to count points)


def _bound_phall(k, count):
    """``k.point("phall_rhs", count=count)`` of a compiled module, cached per thread (the
    Picard iterations call it thousands of times on a few batch sizes); None for a numpy module."""
    if not callable(getattr(k, "point", None)):
        return None
    cache = _BOUND.__dict__
    hit = cache.get((id(k), count))
    if hit is None or hit[0] is not k:
        if len(cache) > 64:
            cache.clear()
        hit = cache[(id(k), count)] = (k, k.point("phall_rhs", count=count))
    return hit[1]


def _flow(k, st, h, v):
    """Solution at t = 1 of ḣ = A(h) v, h(0) = h, v constant. h, v: (P, N) → (P, N). Exact."""
    P, N, nodes = h.shape[0], h.shape[1], st.depth + 1
    bound = _bound_phall(k, P * nodes)
    if bound is None:
        H = np.repeat(h[:, None, :], nodes, axis=1)
        vv = np.repeat(v[:, None, :], nodes, axis=1)  # contiguous once, not broadcast per call
        for _ in range(st.depth):
            F = k.phall_rhs(H, vv)
            H = h[:, None, :] + st.weights @ F  # (a, b) @ (P, b, N): a tenth of einsum's overhead here
        return H[:, -1, :]
    Hb, Vb = (buffer.reshape(P, nodes, N) for buffer in bound.inputs)
    Hb[...] = h[:, None, :]
    Vb[...] = v[:, None, :]
    F = bound.out.reshape(P, nodes, N)
    for _ in range(st.depth):
        bound.run()
        np.add(h[:, None, :], st.weights @ F, out=Hb)
    return Hb[:, -1, :].copy()


def flows_coordinates(k, inputs, times, h0=None):
    """Backward P. Hall coordinates after single-input flows, batched over parameter rows.

    Arguments:
        inputs: (K,) generator index (0-based) of each flow, in time order.
        times: (K,) or (P, K) signed flow times (flow of g_i for time tau).
        h0: (N,) or (P, N) starting coordinates (default 0).
    Returns:
        (N,) or (P, N), HALL_BASIS order.
    """
    st = hall_structure(k)
    times = np.asarray(times, dtype=float)
    single = times.ndim == 1
    lam = np.atleast_2d(times)
    P, N = lam.shape[0], len(st.trees)
    h = np.zeros((P, N)) if h0 is None else np.broadcast_to(np.asarray(h0, float), (P, N)).copy()
    for j, i in enumerate(inputs):
        v = np.zeros((P, N))
        v[:, int(i)] = lam[:, j]
        h = _flow(k, st, h, v)
    return h[0] if single else h


def phall_coordinates(k, controls, h0=None):
    """Backward P. Hall coordinates (N,) reached under ``[(duration, u)]`` (first segment
    first, u (m,) in INPUTS order), from ``h0`` (default 0): integrates ``k.phall_rhs`` with
    ``v = (u, 0, …, 0)`` exactly, segment by segment."""
    st = hall_structure(k)
    N = len(st.trees)
    h = np.zeros((1, N)) if h0 is None else np.asarray(h0, float).reshape(1, N).copy()
    for duration, u in controls:
        v = np.zeros((1, N))
        v[0, :st.m] = float(duration) * np.asarray(u, dtype=float)
        h = _flow(k, st, h, v)
    return h[0]


# --------------------------------------------------------------------------------------
# Step 1–2: nominal path and its P. Hall coordinates


def _check_path(k, x0, xf, p, T, samples, what):
    """Domain margins and extended-field rank along the straight line; raise where they fail."""
    s = np.linspace(0.0, 1.0, samples)
    X = x0[None, :] + s[:, None] * (xf - x0)[None, :]
    conditions = tuple(getattr(k, "DOMAIN_CONDITIONS", ()))
    tol = getattr(k, "DOMAIN_TOLERANCE", 1e-9)
    if conditions:
        margins = np.asarray(k.domain_margins(X, p))
        bad = ~(margins > tol)
        if np.any(bad):
            row, c = (int(i) for i in np.argwhere(bad)[0])
            if row > 0:  # bisect the crossing between the last good and the first bad sample
                lo, hi = s[row - 1], s[row]
                for _ in range(50):
                    mid = 0.5 * (lo + hi)
                    if np.asarray(k.domain_margins(x0 + mid * (xf - x0), p))[c] > tol:
                        lo = mid
                    else:
                        hi = mid
                s = s.copy()
                s[row] = hi
                X[row] = x0 + hi * (xf - x0)
                margins[row] = np.asarray(k.domain_margins(X[row], p))
            raise PlannerSingularity(
                f"{what}: the nominal straight path crosses the singular set at t = {s[row] * T:.6g} "
                f"(fraction {s[row]:.4f} of the way): {conditions[c]} (margin {margins[row, c]:.3g}); "
                f"state ({_state_text(k, X[row])})",
                t=float(s[row] * T), condition=conditions[c], condition_index=c, state=X[row].copy())
    E = np.asarray(k.extended_fields(X, p, check=False))
    sv = np.linalg.svd(E, compute_uv=False)
    ratio = sv[:, -1] / np.maximum(sv[:, 0], 1e-300) if E.shape[-1] >= E.shape[-2] else np.zeros(samples)
    bad = np.flatnonzero(~(ratio > 1e-10))
    if len(bad):
        row = int(bad[0])
        raise PlannerSingularity(
            f"{what}: the extended fields {tuple(k.BASIS)} do not span the tangent space at "
            f"t = {s[row] * T:.6g} (fraction {s[row]:.4f}; smallest/largest singular value "
            f"{ratio[row]:.3g}); state ({_state_text(k, X[row])})",
            t=float(s[row] * T), condition="extended fields lose rank", state=X[row].copy())


def nominal_coordinates(k, x0, xf, p=None, T=1.0, rtol=1e-12, atol=1e-14, samples=201):
    """h(T) (N,) of the nominal straight path x0 → xf in time T (steps 1–2).

    v(t) solves ``extended_fields(x(t)) v = (xf − x0)/T`` (least squares if s ≠ n) and is put
    in the ``BASIS_INDEX`` slots; ``phall_rhs`` is integrated from h(0) = 0 (DOP853). The
    result is independent of T (driftless, reparametrisation invariant). Raises
    :class:`PlannerSingularity` if the path meets the singular set or the extended fields
    lose rank, naming the place.
    """
    st = hall_structure(k)
    x0, xf = np.asarray(x0, float), np.asarray(xf, float)
    _check_path(k, x0, xf, p, T, samples, "steer_ls")
    N = len(st.trees)
    d = xf - x0
    square = len(st.basis_index) == len(x0)

    def f(t, h):
        x = x0 + (t / T) * d
        E = k.extended_fields(x, p, check=False)
        w = np.linalg.solve(E, d / T) if square else np.linalg.lstsq(E, d / T, rcond=None)[0]
        v = np.zeros(N)
        v[st.basis_index] = w
        return k.phall_rhs(h, v)

    sol = solve_ivp(f, (0.0, T), np.zeros(N), method="DOP853", rtol=rtol, atol=atol)
    if sol.status != 0:
        raise RuntimeError(f"nominal_coordinates: integration failed: {sol.message}")
    return sol.y[:, -1]


# --------------------------------------------------------------------------------------
# Step 3: controls realising given coordinates


def _coords_for_order(st, order):
    order = int(st.degrees[st.basis_index].max()) if order is None else int(order)
    if not 1 <= order <= st.depth:
        raise ValueError(f"order must be in 1..{st.depth}; got {order}")
    return np.flatnonzero(st.degrees <= order)


def realize_coordinates(k, h_target, order=None, coords=None, max_iter=60, tol=1e-13, restarts=6,
                        seed=0):
    """Single-input flows whose backward P. Hall coordinates equal ``h_target`` on ``coords``.

    Arguments:
        h_target: (N,) target coordinates, HALL_BASIS order.
        order: match every coordinate of degree ≤ order (default: max degree in BASIS).
        coords: explicit indices to match instead (must be closed under lower degrees).
    Returns:
        ``(flows, residual)``: flows ``[(i, tau)]`` in time order, and the max abs residual on
        ``coords`` (0 up to round-off when solved).

    Method: the dilation ``δ_ρ h_j = ρ^{deg_j} h_j`` is an automorphism of the free
    nilpotent group, so the target is scaled to unit homogeneous size, solved there and the
    times scaled back by ρ. Initial guess: bracket motions for ``e^{h_N B_N}`` first …
    ``e^{h_1 B_1}`` last (leftmost factor = first flow), merged; then damped Gauss–Newton
    (minimum-norm steps, central-difference Jacobian) on all flow times.
    """
    st = hall_structure(k)
    h_target = np.asarray(h_target, float)
    coords = _coords_for_order(st, order) if coords is None else np.asarray(coords, int)
    deg = st.degrees[coords].astype(float)
    rho = float(np.max(np.abs(h_target[coords]) ** (1.0 / deg))) if len(coords) else 0.0
    if rho == 0.0:
        return [], 0.0
    scaled = h_target[coords] / rho ** deg
    full = np.zeros(len(st.trees))
    full[coords] = scaled
    guess = []
    for j in sorted(coords, reverse=True):
        guess += bracket_flows(st.trees[j], full[j])
    guess = merge_flows(guess)
    inputs = np.array([i for i, _ in guess], dtype=int)
    lam0 = np.array([tau for _, tau in guess], dtype=float)

    def residual(lam):
        return flows_coordinates(k, inputs, lam)[..., coords] - scaled

    def gauss_newton(lam):
        r = residual(lam)
        K, eps = len(lam), 1e-6
        for _ in range(max_iter):
            if np.max(np.abs(r)) < tol:
                break
            probes = np.concatenate([lam + eps * np.eye(K), lam - eps * np.eye(K)])
            R = residual(probes)
            J = (R[:K] - R[K:]).T / (2 * eps)
            step = -np.linalg.lstsq(J, r, rcond=1e-12)[0]
            norm, alpha = np.linalg.norm(r), 1.0
            while alpha > 1e-6:
                trial = lam + alpha * step
                r_trial = residual(trial)
                if np.linalg.norm(r_trial) < norm:
                    lam, r = trial, r_trial
                    break
                alpha *= 0.5
            else:
                break
        return lam, float(np.max(np.abs(r)))

    rng = np.random.default_rng(seed)
    best = None
    for attempt in range(restarts + 1):
        start = lam0 if attempt == 0 else lam0 + 0.3 * rng.standard_normal(len(lam0))
        lam, res = gauss_newton(start)
        if best is None or res < best[1]:
            best = (lam, res)
        if res < tol:
            break
    lam = best[0]
    flows = [(int(i), float(rho * t)) for i, t in zip(inputs, lam)]
    actual = flows_coordinates(k, inputs, rho * lam)[coords] - h_target[coords]
    return flows, float(np.max(np.abs(actual)))


# --------------------------------------------------------------------------------------
# Steering


@dataclass
class LSPass:
    """One Lafferriere–Sussmann pass from ``start`` to ``target``.

    h_target: (N,) nominal h(T), HALL_BASIS order. flows: [(i, tau)] time order.
    controls: [(duration, u)] time order. reached: (n,) simulated end state.
    error: max |reached − target|. residual: max |h(controls) − h_target| on the matched
    coordinates. stage: waypoint number (1-based; the last is the final target).
    """

    start: np.ndarray
    target: np.ndarray
    h_target: np.ndarray
    flows: list
    controls: list
    reached: np.ndarray
    error: float
    residual: float
    stage: int


@dataclass
class LSResult:
    """Result of :func:`steer_ls`.

    controls: [(duration, u)] for the whole plan, time order, u (m,) in INPUTS order.
    h_target: (N,) h(T) targeted by the first pass (``passes[i].h_target`` for the others).
    iterations: number of passes (waypoint passes + correction passes).
    error: max-norm of ``final − xf``, ``final`` from a fresh :func:`simulate` of all
    controls from x0 on the generated ODE. converged: error <= tol.
    wall_time: seconds. subdivisions: number of waypoints used. duration: total time.
    trajectory: the verifying :class:`Trajectory`. history: error after each pass.
    """

    controls: list
    h_target: np.ndarray
    iterations: int
    error: float
    final: np.ndarray
    converged: bool
    wall_time: float
    subdivisions: int
    duration: float
    passes: list = field(default_factory=list, repr=False)
    trajectory: Trajectory | None = field(default=None, repr=False)
    history: list = field(default_factory=list)


class _NoContraction(Exception):
    pass


def _one_pass(k, st, x, w, p, T, order, stage, sim_kw):
    h = nominal_coordinates(k, x, w, p, T)
    flows, residual = realize_coordinates(k, h, order=order)
    flows = merge_flows(flows, drop_zero=True)
    total = sum(abs(tau) for _, tau in flows)
    controls = flows_to_segments(flows, st.m, duration=T, eps=1e-15 * total) if total > 0 else []
    reached = simulate(k, x, controls, p, **sim_kw).final if controls else np.array(x, float)
    error = float(np.max(np.abs(reached - w)))
    return LSPass(np.array(x, float), np.array(w, float), h, flows, controls, reached, error,
                  residual, stage)


def steer_ls(k, x0, xf, p=None, T=1.0, max_iterations=12, tol=1e-10, subdivide="auto", order=None,
             max_subdivide=64, lost=10.0, patience=2, rtol=1e-12, atol=1e-13, progress=None) -> LSResult:
    """Steer ``ẋ = G(x) u`` from x0 to xf (both (n,), STATE order) by Lafferriere–Sussmann.

    Arguments:
        k: generated numpy module with a Lie section (HALL_BASIS, BASIS, phall_rhs, …).
        p: parameters in PARAMS order (None: defaults).
        T: time of the nominal path x0 → xf. With w waypoints every pass (waypoint or
           correction) lasts ``T / w``, so the plan's total time is (passes)·T/w.
        max_iterations: most passes towards the final target xf (1 = a single pass);
           correction passes stop earlier when the error is ≤ tol or has not decreased for
           more than ``patience`` passes (the plan is then cut after its best pass).
        tol: target max-norm error.
        subdivide: number w of equal steps of the straight line (waypoints
           ``x0 + (i/w)(xf − x0)``, one pass each, the last one iterated), or ``"auto"``:
           w = 1, 2, 4, … ≤ ``max_subdivide`` until a plan reaches tol. An attempt is
           abandoned when its simulated trajectory meets the singular set or a pass ends
           farther than ``lost × |xf − x0|∞`` from its target.
        order: degree up to which P. Hall coordinates are matched (default: max BASIS degree;
           exact for systems nilpotent of that order).
        rtol, atol: tolerances of every simulation.
    Returns:
        :class:`LSResult`; its ``error`` comes from a fresh :func:`simulate` of the whole plan
        from x0 on the generated ODE. If no attempt reaches tol, the best one is returned
        with ``converged=False``.
    Raises:
        PlannerSingularity: x0, xf or the nominal straight path lies on the singular set (or
        the extended fields lose rank there) — the message says where; or, with a fixed
        ``subdivide``, the simulated plan meets the singular set.
    """
    started = time.perf_counter()
    st = hall_structure(k)
    x0, xf = np.asarray(x0, float), np.asarray(xf, float)
    n = len(k.STATE)
    if x0.shape != (n,) or xf.shape != (n,):
        raise ValueError(f"x0 and xf must have shape ({n},) (state {k.STATE}); got {x0.shape}, {xf.shape}")
    _check_path(k, x0, xf, p, T, 401, "steer_ls")
    sim_kw = dict(rtol=rtol, atol=atol)
    span = float(np.max(np.abs(xf - x0)))
    if subdivide == "auto":
        counts = [1]
        while counts[-1] * 2 <= max_subdivide:
            counts.append(counts[-1] * 2)
    else:
        counts = [int(subdivide)]
        if counts[0] < 1:
            raise ValueError("subdivide must be >= 1 or 'auto'")

    say = progress or (lambda message: None)
    best, last_exc = None, None
    for count in counts:
        say(f"LS passes over {count} waypoint(s)")
        passes: list = []
        try:
            x = x0
            for stage in range(1, count + 1):
                w = xf if stage == count else x0 + (stage / count) * (xf - x0)
                ps = _one_pass(k, st, x, w, p, T / count, order, stage, sim_kw)
                passes.append(ps)
                if not ps.error <= lost * max(span, tol):
                    raise _NoContraction(f"pass {len(passes)} ended {ps.error:.3g} from its target")
                x = ps.reached
            err, final_passes, keep, stale = passes[-1].error, 1, len(passes), 0
            while err > tol and final_passes < max_iterations and stale <= patience:
                say(f"LS pass {final_passes + 1} of at most {max_iterations} at the goal (error {err:.3g})")
                ps = _one_pass(k, st, x, xf, p, T / count, order, count, sim_kw)
                final_passes += 1
                if not ps.error <= lost * max(span, tol):
                    break
                passes.append(ps)
                x = ps.reached
                if ps.error < err:
                    err, keep, stale = ps.error, len(passes), 0
                else:
                    stale += 1
            del passes[keep:]
        except (_NoContraction, PlannerSingularity) as exc:
            if len(counts) == 1:
                raise
            last_exc = exc
            continue
        if best is None or err < best[2]:
            best = (count, passes, err)
        if err <= tol:
            break

    if best is None:
        raise RuntimeError(f"steer_ls: no subdivision up to {counts[-1]} produced a plan; "
                           f"last failure: {last_exc}")
    count, passes, _ = best
    controls = [seg for ps in passes for seg in ps.controls]
    say(f"simulating the plan ({len(controls)} segments)")
    trajectory = simulate(k, x0, controls, p, **sim_kw) if controls else None
    final = trajectory.final if trajectory is not None else x0.copy()
    error = float(np.max(np.abs(final - xf)))
    return LSResult(controls=controls, h_target=passes[0].h_target, iterations=len(passes),
                    error=error, final=final, converged=error <= tol,
                    wall_time=time.perf_counter() - started, subdivisions=count,
                    duration=float(sum(d for d, _ in controls)), passes=passes,
                    trajectory=trajectory, history=[ps.error for ps in passes])


def plan_json(result: LSResult, hall_labels) -> dict:
    """The plan.json fields of an LS result: segments as (duration, u), h(T) by label."""
    return {
        "method": "ls",
        "T": float(result.duration),
        "durations": [float(d) for d, _ in result.controls],
        "lambdas": [[float(v) for v in np.atleast_1d(u)] for _, u in result.controls],
        "mu": {f"h{i + 1}": float(v) for i, v in enumerate(result.h_target)},
        "h_labels": list(hall_labels)[:len(result.h_target)],
        "iterations": result.iterations,
        "waypoints": result.subdivisions,
        "converged": bool(result.converged),
        "error_history": [float(e) for e in result.history],
        "final_state": [float(v) for v in result.final],
        "final_error": float(result.error),
        "planning_time_s": float(result.wall_time),
    }
