"""Capsule geometry for the arm–object clearance, as sympy expressions (no numerics): planar
chains here; :func:`point_segment_distance2` also serves the spatial arm (:mod:`gen.regrasp.spatial`).

    from gen.regrasp.geometry import chain_points, point_segment_distance2
    points = chain_points(arm, q, palm)      # [(x, y)] joint 1, …, joint n, palm point
    d2 = point_segment_distance2(p, a, b)   # squared distance of point p to segment [a, b]

Links are capsules: segments between consecutive chain points, radius ``r_link``; the last
link ends at the palm point, ``palm`` behind the jaw centre along the hand's x axis. The
object is a capsule too (:mod:`gen.spec.objects`). Two capsules keep a gap ≥ c iff their
segments keep a distance ≥ ``R = r_o + r_link + c``. In the plane the segment distance is
the least of the four endpoint-to-segment distances *unless the segments cross*; a motion
that starts uncrossed cannot cross without one endpoint distance passing through 0
(continuity), so the four endpoint distances along the flight plus "uncrossed at the
release" (:func:`uncrossed`) are equivalent to the segment distance along the flight.

The clamp of the projection parameter is ``(|t| − |t − 1| + 1)/2`` (exact; ``Abs`` and its
derivative ``sign`` print in every backend), so ∂/∂λ needs no ``Piecewise``.
"""

from __future__ import annotations

import sympy

# keeps a zero-length segment (a sphere) finite: t = 0. Exact (a Rational, not Float(1e-12): the
# same double in the kernels), so that kernels without Floats get the emitter's memoised hoisting
EPS_SEGMENT = sympy.Rational(1, 10 ** 12)


def chain_points(arm, q, palm):
    """``[(x, y)]``: the base (joint 1), joints 2…n and the palm point of a planar arm
    (:func:`gen.dynamics.planar_arm`: link lengths ``l1…ln`` among its parameters, absolute
    angles ``θ_i = q1 + … + qi``) at joint values ``q``; the last point lies ``palm`` behind
    the tip along the last link."""
    lengths = []
    by_name = {s.name: s for s in arm.params}
    for i in range(arm.n):
        name = f"l{i + 1}"
        if name not in by_name:
            raise ValueError(f"the arm has no length parameter {name} (planar_arm geometry expected)")
        lengths.append(by_name[name])
    points = [(sympy.S.Zero, sympy.S.Zero)]
    theta = sympy.S.Zero
    x = y = sympy.S.Zero
    for i in range(arm.n):
        theta = theta + q[i]
        length = lengths[i] - palm if i == arm.n - 1 else lengths[i]
        x, y = x + length * sympy.cos(theta), y + length * sympy.sin(theta)
        points.append((x, y))
    return points


def clamp01(t):
    """``min(max(t, 0), 1)`` as ``(|t| − |t − 1| + 1)/2``."""
    return (sympy.Abs(t) - sympy.Abs(t - 1) + 1) / 2


def point_segment_distance2(p, a, b, hoist=None):
    """Squared distance of point ``p`` to the segment ``[a, b]`` (2- or 3-tuples of
    expressions, all of one length). ``hoist(expr) → symbol``: makes the projection parameter
    a definition (so that ``Abs`` acts on a real symbol: sympy then differentiates it without
    assumption queries on a large expression)."""
    if not len(p) == len(a) == len(b):
        raise ValueError(f"points of different dimensions: {len(p)}, {len(a)}, {len(b)}")
    u = [bi - ai for ai, bi in zip(a, b)]
    w = [pi - ai for ai, pi in zip(a, p)]
    t = sympy.Add(*[wi * ui for wi, ui in zip(w, u)]) / (sympy.Add(*[ui ** 2 for ui in u]) + EPS_SEGMENT)
    t = clamp01(hoist(t) if hoist is not None else t)
    return sympy.Add(*[(wi - t * ui) ** 2 for wi, ui in zip(w, u)])


def object_ends(centre, theta, length):
    """The ends ``c ± (L/2) (−sin θ, cos θ)`` of an object's segment (long axis along its y)."""
    hx, hy = -length / 2 * sympy.sin(theta), length / 2 * sympy.cos(theta)
    return (centre[0] + hx, centre[1] + hy), (centre[0] - hx, centre[1] - hy)


def cross2(u, v):
    return u[0] * v[1] - u[1] * v[0]


def uncrossed(a, b, c, d, hoist=None):
    """``max(s_c s_d, s_a s_b)``: ≥ 0 iff the segments ``[a, b]`` and ``[c, d]`` do not cross
    (in general position), ``s_x`` the signed area of x against the other segment's line.
    ``hoist(tag, expr) → symbol`` (tag ``"a"`` for ``s_c s_d``, ``"b"`` for ``s_a s_b``): makes
    both products definitions, so that ``Abs`` acts on symbols (each rebuild of an ``Abs``
    of the polynomials asks sign questions of all of them)."""
    u, v = (b[0] - a[0], b[1] - a[1]), (d[0] - c[0], d[1] - c[1])
    p1 = cross2(u, (c[0] - a[0], c[1] - a[1])) * cross2(u, (d[0] - a[0], d[1] - a[1]))
    p2 = cross2(v, (a[0] - c[0], a[1] - c[1])) * cross2(v, (b[0] - c[0], b[1] - c[1]))
    if hoist is not None:
        p1, p2 = hoist("a", p1), hoist("b", p2)
    return (p1 + p2 + sympy.Abs(p1 - p2)) / 2
