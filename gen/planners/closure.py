"""Force closure of a grasp and its margin (numpy/scipy and the generated kernels only).

Each contact i, at ``p_i`` on the object with inward normal ``n_i`` (= −N_o, in the object's
frame), transmits forces in its Coulomb cone ``|f_t| <= μ f_n``, linearised by ``edges``
generators ``n_i + μ (cos θ t_1 + sin θ t_2)``; a soft finger also transmits a torsional
moment ``|τ_n| <= γ f_n`` about n_i (γ, a length: ``torsion``), i.e. the two wrenches
``(n_i, p_i × n_i ± γ n_i)``. Torques are divided by ``ρ = max |p_i|`` so that forces and
torques have one unit. The grasp is in force closure when these primitive wrenches positively
span R⁶, i.e. the origin is interior to their convex hull; the *margin* is the distance from
the origin to the hull's boundary (the Ferrari–Canny ε of the linearised cones; ≤ 0 when not
in force closure).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

__all__ = ["ForceClosureLost", "primitive_wrenches", "primitive_wrenches_batch", "closure_margin",
           "grasp_contacts", "grasp_margin", "check_force_closure", "ClosureWatch"]


class ForceClosureLost(ValueError):
    """A plan loses force closure: ``index`` of the first state, its stratum and margin."""

    def __init__(self, index, stratum, margin):
        super().__init__(f"force closure lost at state {index} (stratum {stratum}): margin {margin:.3g} <= 0")
        self.index, self.stratum, self.margin = index, stratum, margin


def _tangents(n):
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def primitive_wrenches(points, normals, mu, soft, torsion=0.0, edges=8) -> np.ndarray:
    """(K, 6) primitive wrenches ``(f, τ/ρ)`` of the contacts (see the module doc); ``soft``:
    per contact, True for a soft finger."""
    points, normals = np.asarray(points, float), np.asarray(normals, float)
    rho = max(float(np.max(np.linalg.norm(points, axis=1))), 1e-300)
    out = []
    for p, n, is_soft in zip(points, normals, soft):
        n = n / np.linalg.norm(n)
        t1, t2 = _tangents(n)
        for theta in np.arange(edges) * 2 * np.pi / edges:
            f = n + mu * (np.cos(theta) * t1 + np.sin(theta) * t2)
            out.append(np.concatenate([f, np.cross(p, f) / rho]))
        if is_soft and torsion > 0:
            for sign in (1.0, -1.0):
                out.append(np.concatenate([n, (np.cross(p, n) + sign * torsion * n) / rho]))
    return np.array(out)


def closure_margin(wrenches) -> float:
    """Distance from the origin to the boundary of the convex hull of ``wrenches`` (K, 6):
    positive iff the origin is interior (force closure), else ≤ 0 (0 when the hull is flat)."""
    W = np.asarray(wrenches, float)
    if len(W) < 7 or np.linalg.matrix_rank(W, tol=1e-10) < 6:
        return 0.0
    try:
        hull = ConvexHull(W)
    except QhullError:
        return 0.0
    # facets: normal · w + offset <= 0 inside, unit normals; the origin's signed distance is −offset
    return float(np.min(-hull.equations[:, -1]))


def grasp_contacts(k, x, fingers, p=None):
    """``(points, inward normals)`` in the object's frame of ``fingers`` at state x, from the
    kernels ``position_object_at_<f>`` and ``frame_object_at_<f>`` of a grasp module."""
    points = [np.asarray(getattr(k, f"position_object_at_{f}")(x, p)) for f in fingers]
    normals = [-np.asarray(getattr(k, f"frame_object_at_{f}")(x, p))[:, 2] for f in fingers]
    return np.array(points), np.array(normals)


def grasp_margin(k, x, stratum, p=None, edges=8) -> float:
    """The force-closure margin of the fingers in contact on ``stratum`` at x (μ = ``k.FRICTION``,
    γ = ``k.TORSION``, soft fingers from ``k.CONTACT_MODELS``)."""
    fingers = k.STRATA[stratum]["contacts"]
    points, normals = grasp_contacts(k, x, fingers, p)
    soft = [k.CONTACT_MODELS[f] == "soft_finger" for f in fingers]
    return closure_margin(primitive_wrenches(points, normals, k.FRICTION, soft, k.TORSION, edges))


def check_force_closure(k, states, strata, p=None, edges=8) -> float:
    """The worst margin over ``states`` (each on the matching stratum of ``strata``); raises
    :class:`ForceClosureLost` at the first state without force closure."""
    worst = np.inf
    for i, (x, stratum) in enumerate(zip(states, strata)):
        margin = grasp_margin(k, x, stratum, p, edges)
        if margin <= 0:
            raise ForceClosureLost(i, stratum, margin)
        worst = min(worst, margin)
    return float(worst)


def _cross(a, b):
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def primitive_wrenches_batch(points, normals, mu, soft, torsion=0.0, edges=8) -> np.ndarray:
    """:func:`primitive_wrenches` of S grasps at once: points, normals (S, F, 3) → (S, K, 6),
    the same wrenches in the same order."""
    P, Nn = np.asarray(points, float), np.asarray(normals, float)
    Nn = Nn / np.linalg.norm(Nn, axis=-1, keepdims=True)
    rho = np.maximum(np.max(np.linalg.norm(P, axis=-1), axis=-1), 1e-300)[:, None, None, None]  # (S,1,1,1)
    helper = np.where((np.abs(Nn[..., 0]) < 0.9)[..., None], np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t1 = _cross(Nn, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = _cross(Nn, t1)
    theta = np.arange(edges) * 2 * np.pi / edges
    force = Nn[:, :, None] + mu * (np.cos(theta)[None, None, :, None] * t1[:, :, None]
                                  + np.sin(theta)[None, None, :, None] * t2[:, :, None])  # (S, F, E, 3)
    cone = np.concatenate([force, _cross(P[:, :, None], force) / rho], axis=-1)  # (S, F, E, 6)
    S, F = P.shape[:2]
    soft = np.asarray(list(soft), bool)
    if torsion > 0 and soft.any():
        twist = np.stack([np.concatenate([Nn, (_cross(P, Nn) + sign * torsion * Nn) / rho[:, :, 0]], axis=-1)
                          for sign in (1.0, -1.0)], axis=2)  # (S, F, 2, 6)
        blocks = [np.concatenate([cone[:, f], twist[:, f]], axis=1) if soft[f] else cone[:, f] for f in range(F)]
        return np.concatenate(blocks, axis=1)
    return cone.reshape(S, F * edges, 6)


class ClosureWatch:
    """Force closure along a plan, at every sampled state, with few convex hulls.

    The margin is the Ferrari–Canny ε = min over unit u of max_k u·w_k (the support function of
    the wrench hull at its minimum), so moving every primitive wrench by at most δ changes it
    by at most δ. Per stratum a *reference* (wrenches, exact margin) is kept; a sampled state
    whose wrenches are within δ of the reference's has margin >= reference − δ, and only when
    that bound falls below ``keep`` × the reference is the exact margin computed there (it
    becomes the new reference). States whose in-contact coordinates equal those of the last state
    checked on the stratum (the contacts did not move: lifts, slides, the object's own motion)
    have its bound.
    :meth:`check` returns the worst lower bound over its states and raises
    :class:`ForceClosureLost` at an exact margin <= 0.
    """

    def __init__(self, k, p=None, edges=8, keep=0.5):
        self.k, self.p, self.edges, self.keep = k, p, edges, keep
        self.refs: dict = {}  # stratum → (wrenches, exact margin)
        self.last: dict = {}  # stratum → (in-contact coordinates, bound) of the last state checked
        self.exact = 0  # convex hulls computed
        self.samples = 0  # states checked
        rows = {f: [k.STATE.index(name) for name in k.STATE[5 * i:5 * i + 5]] for i, f in enumerate(k.FINGERS)}
        self._rows = {s: sum((rows[f] for f in d["contacts"]), []) for s, d in k.STRATA.items()}

    def wrenches(self, X, stratum) -> np.ndarray:
        """(S, K, 6) primitive wrenches of ``stratum``'s contacts at the states X (S, n)."""
        fingers = self.k.STRATA[stratum]["contacts"]
        # no domain check here: the caller keeps only states it has checked
        points = np.stack([np.asarray(getattr(self.k, f"position_object_at_{f}")(X, self.p, check=False))
                           for f in fingers], 1)
        normals = np.stack([-np.asarray(getattr(self.k, f"frame_object_at_{f}")(X, self.p, check=False))[..., 2]
                            for f in fingers], 1)
        soft = [self.k.CONTACT_MODELS[f] == "soft_finger" for f in fingers]
        return primitive_wrenches_batch(points, normals, self.k.FRICTION, soft, self.k.TORSION, self.edges)

    def check(self, X, stratum, index=0) -> float:
        """The worst margin bound over the states X (S, n) on ``stratum`` (``index``: the plan
        position, for the error)."""
        X = np.atleast_2d(np.asarray(X, float))
        rows = self._rows[stratum]
        last = self.last.get(stratum)
        if last is not None and np.array_equal(X[:, rows], np.broadcast_to(last[0], (len(X), len(rows)))):
            self.samples += len(X)  # the contacts have not moved since the last check: the same bound
            return last[1]
        worst = np.inf
        for w in self.wrenches(X, stratum):
            self.samples += 1
            ref = self.refs.get(stratum)
            value = None
            if ref is not None:
                value = ref[1] - float(np.max(np.linalg.norm(w - ref[0], axis=1)))
                if value < self.keep * ref[1]:
                    value = None
            if value is None:
                value = closure_margin(w)
                self.exact += 1
                if value <= 0:
                    raise ForceClosureLost(index, stratum, value)
                self.refs[stratum] = (w, value)
            worst = min(worst, value)
        self.last[stratum] = (X[-1, rows].copy(), value)  # the last state's bound
        return float(worst)
