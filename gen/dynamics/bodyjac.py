"""The fast spatial-arm derivation: body Jacobians and Christoffel symbols in exact trig polynomials.

Same model as the ``method="expand"`` path of :mod:`gen.dynamics.spatial` (docs/theory.md
§11, Murray, Li & Sastry ch. 4), computed in :class:`gen.dynamics.trigpoly.TrigRing` instead
of on sympy trees:

- Link i's body Jacobian column j ≤ i is ``ξ_j^† = Ad⁻¹_{h_ij} ξ_j`` with
  ``h_ij = e^{ξ̂_{j+1} q_{j+1}} ⋯ e^{ξ̂_i q_i} g_sl_i(0)``: the factor ``e^{ξ̂_j q_j}`` is left
  out because ``Ad⁻¹_{e^{ξ̂ q}} ξ = ξ``, so column j never depends on q_j (and no link's
  Jacobian on q_1) — the cancellation happens before it could make terms.
- ``M = Σ_i J_iᵀ 𝓜_i J_i``, ``V = Σ_i m_i g up·p_ci``, ``G = ∂V/∂q``, each entry a polynomial
  in normal form (no ``expand``, no ``trigsimp``: the normal form is exact and unique).
- ``∂M/∂q_k`` entrywise in the ring, then the Christoffel symbols of the first kind
  ``c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`` (each computed once: ``c_ijk = c_jik``)
  and ``C[k, j] = Σ_i c_ijk q̇_i``.
- Tool pose ``g_st(q) = e^{ξ̂_1 q_1} ⋯ e^{ξ̂_n q_n} g_st(0)`` and the geometric Jacobian from
  the spatial twists ``ξ'_j = Ad_{e^{ξ̂_1 q_1} ⋯ e^{ξ̂_{j−1} q_{j−1}}} ξ_j``.

Back in sympy each entry is ``Σ_t t · P_t`` (trigonometric monomial t times a polynomial in the
parameters), which the kernels' CSE shares across entries. :data:`STAGES` names the stages
whose CPU times :func:`derive` reports.
"""

from __future__ import annotations

import time

import sympy

from .trigpoly import TrigRing, coefficient_domain, matmul, transpose

STAGES = ("kinematics", "mass_matrix", "christoffel", "gravity", "to_sympy")


def _constants(exprs, symbols):
    out = []
    for e in exprs:
        e = sympy.sympify(e)
        if e.free_symbols:
            out += sympy.Poly(e, *sorted(e.free_symbols & set(symbols), key=lambda s: s.name)).coeffs()
        elif e != 0:
            out.append(e)
    return out


def _cross(R, a, b):
    return [R.reduce(a[1] * b[2] - a[2] * b[1]), R.reduce(a[2] * b[0] - a[0] * b[2]),
            R.reduce(a[0] * b[1] - a[1] * b[0])]


def _hat(w):
    z = 0 * w[0]
    return [[z, -w[2], w[1]], [w[2], z, -w[0]], [-w[1], w[0], z]]


def _twist_exp(R, xi, j):
    """``e^{ξ̂ q_j}`` as a 4×4 list of ring elements (ω unit or 0, pitch 0 for revolute)."""
    v, w = xi[:3], xi[3:]
    one, zero = R.ring.one, R.ring.zero
    eye = [[one if a == b else zero for b in range(3)] for a in range(3)]
    if all(e == 0 for e in w):
        qj = R.joint(j)
        rot, p = eye, [e * qj for e in v]
    else:
        s, c = R.sin(j), R.cos(j)
        W = _hat(w)
        W2 = matmul(R, W, W)
        rot = [[R.reduce(eye[a][b] + W[a][b] * s + W2[a][b] * (one - c)) for b in range(3)] for a in range(3)]
        wxv = _cross(R, w, v)
        p = [R.reduce(sum(((eye[a][b] - rot[a][b]) * wxv[b] for b in range(3)), zero)) for a in range(3)]
    return [rot[0] + [p[0]], rot[1] + [p[1]], rot[2] + [p[2]], [zero, zero, zero, one]]


def _ad_inverse(R, g, xi):
    """``Ad⁻¹_g ξ = (Rᵀ (v − p × ω), Rᵀ ω)``: 6 ring elements."""
    rot, p = [row[:3] for row in g[:3]], [row[3] for row in g[:3]]
    v, w = xi[:3], xi[3:]
    pxw = _cross(R, p, w)
    rt = transpose(rot)
    lin = [R.reduce(sum((rt[a][b] * (v[b] - pxw[b]) for b in range(3)), R.ring.zero)) for a in range(3)]
    ang = [R.reduce(sum((rt[a][b] * w[b] for b in range(3)), R.ring.zero)) for a in range(3)]
    return lin + ang


def derive(q, qd, twists, com_frames, tool, masses, inertias, g, up, symbols, times=None):
    """Exact ``(M, C, G, V, g_st, J)`` of a serial arm as sympy objects.

    ``twists``: n 6-vectors (v, ω) (sympy constants and parameter symbols, ω unit or 0, pitch 0);
    ``com_frames``/``tool``: 4×4 sympy matrices at q = 0; ``masses``: n; ``inertias``: n (3, 3)
    sympy matrices; ``g``: gravity's magnitude, ``up``: (3,) unit vector; ``symbols``: every
    parameter symbol these use. Shapes: M, C (n, n), G (n, 1), V scalar, g_st (4, 4), J (6, n).
    ``times``: a dict that receives the CPU seconds of each stage of :data:`STAGES`.
    """
    n = len(twists)
    clock = time.process_time
    times = {} if times is None else times
    t0 = clock()
    entries = [e for xi in twists for e in xi] + [e for f in com_frames for e in f] + list(tool)
    entries += list(masses) + [e for I in inertias for e in I] + [g] + list(up)
    domain = coefficient_domain(_constants(entries, symbols) + [sympy.Rational(1, 2)])  # ½: Christoffel
    prismatic = [all(sympy.sympify(e) == 0 for e in xi[3:]) for xi in twists]
    R = TrigRing(q, prismatic, symbols, domain)
    conv = R.from_sympy
    xis = [[conv(e) for e in xi] for xi in twists]
    E = [_twist_exp(R, xis[j], j) for j in range(n)]

    # Link body Jacobians J_i (6, i + 1) and COM positions p_ci(q).
    jacobians, positions = [], []
    for i in range(n):
        h = [[conv(e) for e in com_frames[i].row(r)] for r in range(4)]
        cols = [None] * (i + 1)
        for j in range(i, -1, -1):
            cols[j] = _ad_inverse(R, h, xis[j])  # h = h_ij: e^{ξ̂_j q_j} left out on purpose
            h = matmul(R, E[j], h)
        jacobians.append(cols)
        positions.append([h[r][3] for r in range(3)])
    times["kinematics"] = clock() - t0

    t0 = clock()
    zero = R.ring.zero
    M = [[zero] * n for _ in range(n)]
    for i, cols in enumerate(jacobians):
        m = conv(masses[i])
        inertia = [[conv(inertias[i][a, b]) for b in range(3)] for a in range(3)]
        # 𝓘 ω_b for each column, then M[a, b] += m v_aᵀ v_b + ω_aᵀ 𝓘 ω_b (upper triangle).
        Iw = [[R.reduce(sum((inertia[r][k] * col[3 + k] for k in range(3)), zero)) for r in range(3)]
              for col in cols]
        for a in range(i + 1):
            for b in range(a, i + 1):
                ca, cb = cols[a], cols[b]
                lin = sum((ca[k] * cb[k] for k in range(3)), zero)
                ang = sum((ca[3 + k] * Iw[b][k] for k in range(3)), zero)
                M[a][b] = M[a][b] + R.reduce(m * R.reduce(lin) + ang)
    for a in range(n):
        for b in range(a):
            M[a][b] = M[b][a]
    times["mass_matrix"] = clock() - t0

    t0 = clock()
    dM = [[[R.diff_q(M[a][b], k) if b >= a else None for b in range(n)] for a in range(n)] for k in range(n)]

    def dm(k, a, b):
        return dM[k][a][b] if b >= a else dM[k][b][a]

    half = R.const(sympy.Rational(1, 2))
    christoffel = {}
    for k in range(n):
        for i in range(n):
            for j in range(i, n):
                c = half * (dm(i, k, j) + dm(j, k, i) - dm(k, i, j))
                christoffel[i, j, k] = christoffel[j, i, k] = c
    times["christoffel"] = clock() - t0

    t0 = clock()
    gc, upc = conv(g), [conv(u) for u in up]
    V = zero
    for i in range(n):
        V += conv(masses[i]) * gc * sum((upc[k] * positions[i][k] for k in range(3)), zero)
    V = R.reduce(V)
    G = [R.diff_q(V, j) for j in range(n)]
    times["gravity"] = clock() - t0

    # Tool pose and the spatial twists of the geometric Jacobian (kinematics, counted there).
    t0 = clock()
    prefix = [[R.ring.one if a == b else zero for b in range(4)] for a in range(4)]
    spatial_cols = []
    for j in range(n):
        rot, p = [row[:3] for row in prefix[:3]], [row[3] for row in prefix[:3]]
        v, w = xis[j][:3], xis[j][3:]
        w_s = [R.reduce(sum((rot[a][b] * w[b] for b in range(3)), zero)) for a in range(3)]
        v_s = [R.reduce(sum((rot[a][b] * v[b] for b in range(3)), zero)) for a in range(3)]
        pxw = _cross(R, p, w_s)
        spatial_cols.append(([v_s[a] + pxw[a] for a in range(3)], w_s))  # Ad_prefix ξ_j
        prefix = matmul(R, prefix, E[j])
    g_st = matmul(R, prefix, [[conv(e) for e in tool.row(r)] for r in range(4)])
    p_tool = [g_st[r][3] for r in range(3)]
    jac_cols = []
    for v_s, w_s in spatial_cols:
        wxp = _cross(R, w_s, p_tool)  # ṗ = v_s + ω_s × p
        jac_cols.append([v_s[a] + wxp[a] for a in range(3)] + w_s)
    times["kinematics"] += clock() - t0

    t0 = clock()
    S = R.to_sympy
    Ms = sympy.zeros(n, n)
    for a in range(n):
        for b in range(a, n):
            Ms[a, b] = Ms[b, a] = S(M[a][b])
    sym_c = {}
    Cs = sympy.zeros(n, n)
    for k in range(n):
        for j in range(n):
            total = []
            for i in range(n):
                key = (min(i, j), max(i, j), k)
                if key not in sym_c:
                    sym_c[key] = S(christoffel[key])
                if sym_c[key] != 0:
                    total.append(sym_c[key] * qd[i])
            Cs[k, j] = sympy.Add(*total)
    Gs = sympy.Matrix([S(e) for e in G])
    Vs = S(V)
    gs = sympy.Matrix(4, 4, [S(e) for row in g_st for e in row])
    Js = sympy.Matrix(6, n, lambda r, c: S(jac_cols[c][r]))
    times["to_sympy"] = clock() - t0
    return Ms, Cs, Gs, Vs, gs, Js
