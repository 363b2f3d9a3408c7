"""Lie bracket motions: piecewise-constant controls approximating the flow along a bracket.

Trees (P. Hall basis elements) are ``int`` i for the generator g_{i+1} (0-based) and pairs
``(X, Y)`` for ``[X, Y]``, exactly as ``gen.lie.HallBasis.elements``; they are parsed here
from the generated modules' ``HALL_BASIS`` labels (``'g1'``, ``'[g1,[g1,g2]]'``) so that no
sympy-importing package is needed at run time.

A *flow list* is a list ``[(i, tau), …]`` in **time order** (first element acts first):
flow along ``g_{i+1}`` for the signed time ``tau`` (``tau < 0`` is the flow of ``−g_{i+1}``
for ``|tau|``). In composition notation the list ``[(i1, t1), (i2, t2)]`` is
``φ_{g_{i2}}^{t2} ∘ φ_{g_{i1}}^{t1}`` and, in the formal (Chen–Fliess) product, the
*left-to-right* product ``e^{t1 B_{i1}} e^{t2 B_{i2}}``.

Bracket motion (Goodwine n.d.-a eq. (11), docs/theory.md §5), ``t >= 0``, ``a = √t``:
``φ_{[g1,g2]}^t ≈ φ_{−g2}^{a} ∘ φ_{−g1}^{a} ∘ φ_{g2}^{a} ∘ φ_{g1}^{a}`` — flow list
``[(0, a), (1, a), (0, −a), (1, −a)]``, g1 first. For ``[X, Y]`` of degree d the motion is
the group commutator ``M_X(α) M_Y(β) M_X(α)⁻¹ M_Y(β)⁻¹`` (time order) of the motions of X
for ``α = |t|^{deg X / d}`` and of Y for ``β = |t|^{deg Y / d}``; ``t < 0`` swaps the roles
of X and Y, which gives exactly the inverse motion: ``M(−t) = M(t)⁻¹``. The end point
differs from ``φ_{[X,Y]}^t(x0)`` by ``O(|t|^{(d+1)/d})``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["parse_tree", "tree_label", "tree_degree", "hall_trees", "bracket_flows",
           "inverse_flows", "merge_flows", "flows_to_segments", "bracket_motion", "step2_element",
           "step2_coordinates", "step2_flows_element", "grouped_flows"]


def parse_tree(label: str):
    """``'g1'`` → 0, ``'[g1,[g1,g2]]'`` → ``(0, (0, 1))`` (generators 0-based)."""
    text = label.replace(" ", "")

    def parse(pos):
        if text.startswith("g", pos):
            end = pos + 1
            while end < len(text) and text[end].isdigit():
                end += 1
            if end == pos + 1:
                raise ValueError(f"bad Lie label {label!r} at {pos}")
            return int(text[pos + 1:end]) - 1, end
        if text.startswith("[", pos):
            left, pos = parse(pos + 1)
            if not text.startswith(",", pos):
                raise ValueError(f"bad Lie label {label!r}: expected ',' at {pos}")
            right, pos = parse(pos + 1)
            if not text.startswith("]", pos):
                raise ValueError(f"bad Lie label {label!r}: expected ']' at {pos}")
            return (left, right), pos + 1
        raise ValueError(f"bad Lie label {label!r} at {pos}")

    tree, end = parse(0)
    if end != len(text):
        raise ValueError(f"bad Lie label {label!r}: trailing text")
    return tree


def tree_label(tree) -> str:
    if isinstance(tree, (int, np.integer)):
        return f"g{int(tree) + 1}"
    return f"[{tree_label(tree[0])},{tree_label(tree[1])}]"


def tree_degree(tree) -> int:
    if isinstance(tree, (int, np.integer)):
        return 1
    return tree_degree(tree[0]) + tree_degree(tree[1])


def hall_trees(k) -> tuple:
    """The trees of ``k.HALL_BASIS``, in that order (same as ``gen.lie.HallBasis(m, depth).elements``)."""
    return tuple(parse_tree(label) for label in k.HALL_BASIS)


def _as_tree(tree):
    return parse_tree(tree) if isinstance(tree, str) else tree


def inverse_flows(flows) -> list:
    """Flow list of the inverse motion: reversed, times negated."""
    return [(i, -tau) for i, tau in reversed(flows)]


def bracket_flows(tree, t: float) -> list:
    """Flow list (time order) approximating ``φ_B^t`` for the bracket tree B (see module doc).

    ``tree``: a tree or a label. Generators give ``[(i, t)]``. The list always has the same
    structure for a given tree (zero times are kept when ``t = 0``), of length ``4^(d−1)``-ish.
    """
    tree = _as_tree(tree)
    if isinstance(tree, (int, np.integer)):
        return [(int(tree), float(t))]
    left, right = tree
    d = tree_degree(tree)
    mag = abs(float(t))
    a = mag ** (tree_degree(left) / d)
    b = mag ** (tree_degree(right) / d)
    mx, my = bracket_flows(left, a), bracket_flows(right, b)
    if t >= 0:
        return mx + my + inverse_flows(mx) + inverse_flows(my)
    return my + mx + inverse_flows(my) + inverse_flows(mx)


def merge_flows(flows, drop_zero: bool = False) -> list:
    """Merge consecutive flows along the same generator (times add); optionally drop zeros."""
    if drop_zero:
        flows = [(i, tau) for i, tau in flows if tau != 0.0]
    out: list = []
    for i, tau in flows:
        if out and out[-1][0] == i:
            out[-1] = (i, out[-1][1] + tau)
        else:
            out.append((i, float(tau)))
    if drop_zero:
        out = [(i, tau) for i, tau in out if tau != 0.0]
    return out


def flows_to_segments(flows, m: int, speed: float | None = None, duration: float | None = None,
                      eps: float = 0.0) -> list:
    """Flow list → control segments ``[(duration, u)]`` (u shape (m,), INPUTS order), time order.

    Every segment runs one input at constant speed: ``u = sign(tau)·speed·e_i`` for
    ``|tau|/speed``. Give either ``speed`` (default 1) or the total ``duration`` (then
    speed = Σ|tau| / duration). Flows with ``|tau| <= eps`` are dropped.
    """
    total = sum(abs(tau) for _, tau in flows)
    if duration is not None:
        if speed is not None:
            raise ValueError("give speed or duration, not both")
        speed = total / duration if duration > 0 and total > 0 else 1.0
    speed = 1.0 if speed is None else float(speed)
    if speed <= 0:
        raise ValueError("speed must be positive")
    segments = []
    for i, tau in flows:
        if abs(tau) <= eps:
            continue
        u = np.zeros(m)
        u[i] = np.sign(tau) * speed
        segments.append((abs(tau) / speed, u))
    return segments


def bracket_motion(tree, t: float, m: int = 2, speed: float = 1.0, merge: bool = True) -> list:
    """Piecewise-constant controls ``[(duration, u)]`` (time order, u (m,) in INPUTS order)
    whose flow approximates ``φ_B^t`` for the P. Hall tree/label B, error ``O(|t|^{(d+1)/d})``
    (d = deg B). Each segment drives one input at ``±speed``; total time ``Σ|tau|/speed``.
    """
    flows = bracket_flows(tree, t)
    if merge:
        flows = merge_flows(flows, drop_zero=True)
    return flows_to_segments(flows, m, speed=speed)


# --------------------------------------------------------------------------------------
# Flows grouped by stratum, exact in the free nilpotent group of order 2
#
# An element of the free nilpotent Lie group of order 2 on m generators is written
# ``(x, A)``: exp(Σ_i x_i g_i + Σ_{i<j} A_ij [g_i, g_j]), x (m,), A (m, m) antisymmetric.
# In the formal product (time order, first flow leftmost) the Baker–Campbell–Hausdorff
# formula is exact at order 2: ``(x, A)·(y, B) = (x + y, A + B + ½(x yᵀ − y xᵀ))``.


def step2_element(h, labels):
    """``(x, A)`` of the element whose backward P. Hall coordinates are ``h`` (N,), ``labels``
    the Hall basis (``'g1'`` … ``'[g1,g2]'`` …, generators first, degree <= 2).

    ``S = e^{h_N B_N} ⋯ e^{h_1 B_1}``: the brackets are central, and the generators' product
    ``e^{h_m g_m} ⋯ e^{h_1 g_1}`` contributes ``½ h_p h_q [g_p, g_q]`` for p > q, so
    ``A_ij = h_[gi,gj] − ½ h_i h_j`` for i < j."""
    trees = [parse_tree(label) if isinstance(label, str) else label for label in labels]
    m = sum(1 for t in trees if isinstance(t, (int, np.integer)))
    x, A = np.zeros(m), np.zeros((m, m))
    for tree, value in zip(trees, np.asarray(h, float)):
        if isinstance(tree, (int, np.integer)):
            x[int(tree)] = value
        elif tree_degree(tree) == 2:
            i, j = int(tree[0]), int(tree[1])
            A[i, j] += value
            A[j, i] -= value
        elif value != 0.0:
            raise ValueError(f"step2_element: a coordinate of degree {tree_degree(tree)} is not zero")
    upper = np.triu(np.outer(x, x), 1)
    return x, A - 0.5 * (upper - upper.T)


def step2_coordinates(x, A, labels):
    """The inverse of :func:`step2_element`: h (N,) in ``labels`` order (degree > 2: 0)."""
    out = []
    for label in labels:
        tree = parse_tree(label) if isinstance(label, str) else label
        if isinstance(tree, (int, np.integer)):
            out.append(x[int(tree)])
        elif tree_degree(tree) == 2:
            i, j = int(tree[0]), int(tree[1])
            out.append(A[i, j] + (0.5 * x[i] * x[j] if i < j else -0.5 * x[i] * x[j]))
        else:
            out.append(0.0)
    return np.array(out, float)


def step2_flows_element(flows, m: int):
    """``(x, A)`` of a flow list (time order) in the free nilpotent group of order 2."""
    x, A = np.zeros(m), np.zeros((m, m))
    for i, tau in flows:
        e = np.zeros(m)
        e[int(i)] = tau
        A = A + 0.5 * (np.outer(x, e) - np.outer(e, x))
        x = x + e
    return x, A


def _block_flows(idx, x, W):
    """Flows of the generators ``idx`` only (time order) with degree-one part ``x`` (len(idx),)
    and bracket part ``W`` (antisymmetric, on idx): exact at order 2.

    Two generators p, q: three flows p q p (``x_p = t1 + t3``, ``x_q = t2``, ``W_pq = ½ t2 (t1 − t3)``)
    or q p q, whichever has the larger middle time, when that is at least √|W_pq| (the outer
    times then stay within |x| + 2√|W_pq|); otherwise, and for more generators, one flow per
    generator followed by a commutator ``e^{σ g_p} e^{σ' g_q} e^{−σ g_p} e^{−σ' g_q} =
    e^{σσ' [g_p, g_q]}`` for each pair's remainder."""
    idx, x = list(idx), np.asarray(x, float)
    if len(idx) == 2:
        w = float(W[0, 1])
        (p, xp), (q, xq) = (idx[0], x[0]), (idx[1], x[1])
        if w == 0.0 and xp * xq == 0.0:
            return [(p, xp), (q, xq)]
        root = np.sqrt(abs(w))
        if abs(xq) >= abs(xp) and abs(xq) >= root and xq != 0.0:  # p q p
            d = 2 * w / xq
            return [(p, (xp + d) / 2), (q, xq), (p, (xp - d) / 2)]
        if abs(xp) >= root and xp != 0.0:  # q p q: W_pq = ½ t2 (t3 − t1)
            d = 2 * w / xp
            return [(q, (xq - d) / 2), (p, xp), (q, (xq + d) / 2)]
    flows = [(i, float(v)) for i, v in zip(idx, x)]
    upper = np.triu(np.outer(x, x), 1)
    rest = np.asarray(W, float) - 0.5 * (upper - upper.T)
    for a in range(len(idx)):
        for b in range(a + 1, len(idx)):
            if rest[a, b] != 0.0:
                s = np.sqrt(abs(rest[a, b]))
                flows += [(idx[a], s), (idx[b], np.sign(rest[a, b]) * s), (idx[a], -s), (idx[b], -np.sign(rest[a, b]) * s)]
    return flows


def _simplex(d: int) -> np.ndarray:
    """(d + 1, d) unit vectors summing to zero that span R^d (a regular simplex's vertices)."""
    if d == 0:
        return np.zeros((1, 0))
    Q = np.linalg.qr(np.column_stack([np.ones(d + 1), np.eye(d + 1)[:, :d]]))[0][:, 1:]
    return Q / np.linalg.norm(Q, axis=1, keepdims=True)


def _alternating(X, Y, M, A_R, A_S, roll, slide, ys):
    """The flows R_0 S_1 R_1 … S_K R_K for the slide parts ``ys`` (K, m_S), or None.

    With c_j = 2 Σ_{i<j} x_i − X the cross brackets are ½ Σ_j c_j y_jᵀ = M, solved (least
    squares, exact when the y_j span R^{m_S}) for C = (c_1 … c_K); then x_0 = (X + c_1)/2,
    x_j = (c_{j+1} − c_j)/2, x_K = (X − c_K)/2. The blocks' own brackets make up the rest of
    A_R and A_S (put in the block with the largest time, where the three-flow form is best
    conditioned)."""
    K = len(ys)
    Ymat = np.asarray(ys, float).T  # (m_S, K)
    C = 2 * M @ np.linalg.pinv(Ymat.T)  # C Yᵀ = 2M
    if not np.allclose(C @ Ymat.T, 2 * M, rtol=1e-10, atol=1e-14 * max(1.0, np.abs(M).max())):
        return None
    xs = [(X + C[:, 0]) / 2] + [(C[:, j + 1] - C[:, j]) / 2 for j in range(K - 1)] + [(X - C[:, -1]) / 2]

    def rest(target, parts):
        W = np.array(target, float)
        for a in range(len(parts)):
            for b in range(a + 1, len(parts)):
                W -= 0.5 * (np.outer(parts[a], parts[b]) - np.outer(parts[b], parts[a]))
        return W

    def blocks_of(generators, parts, target):
        """One flow per generator in every block but the one with the largest time, which
        makes up the rest of the bracket part ``target`` (its own and the plain blocks')."""
        home = int(np.argmax([np.abs(v).max() if len(v) else 0.0 for v in parts]))
        W = rest(target, parts)
        out = []
        for i, v in enumerate(parts):
            plain = [(g, float(t)) for g, t in zip(generators, v)]
            out.append(plain)
            if i != home:
                W -= step2_flows_element([(j, t) for j, (_, t) in enumerate(plain)], len(generators))[1]
        out[home] = _block_flows(generators, parts[home], W)
        return out

    rolls, slides = blocks_of(roll, xs, A_R), blocks_of(slide, list(ys), A_S)
    blocks = []
    for i in range(K + 1):
        blocks.append(rolls[i])
        if i < K:
            blocks.append(slides[i])
    return blocks


def grouped_flows(h, labels, lifted, order: int = 2):
    """Flows ``[(i, tau)]`` (time order) with backward P. Hall coordinates ``h`` on every
    coordinate of degree <= ``order`` (1 or 2) in the free nilpotent group of order 2, grouped
    by stratum: blocks of the in-contact generators and of the ``lifted`` ones (``lifted[i]``:
    generator i acts only while its finger is lifted) alternate, R_0 S_1 R_1 … S_K R_K, so a
    finger is lifted K times (K = 0 when no lifted generator's coordinate is needed).

    Order 1: one block of each (K = 1). Order 2: with m_S lifted generators, K = m_S blocks
    when the lifted part Y of x is large enough, else K = m_S + 1 (the y_j = Y/K + s u_j,
    u_j spanning R^{m_S}, span it whatever Y); of the candidates, the one with the least total
    flow time Σ|tau| (the non-nilpotent remainder grows with it), K = m_S unless it is more than
    1.5× longer. Returns ``(flows, lifts)``; the flows are exact at order 2 (no iteration):
    :func:`step2_flows_element` of them equals :func:`step2_element` of h on those coordinates."""
    lifted = np.asarray(lifted, bool)
    roll, slide = list(np.flatnonzero(~lifted)), list(np.flatnonzero(lifted))
    x, A = step2_element(h, labels)
    if order < 2:
        A = np.zeros_like(A)
    X, Y = x[roll], x[slide]
    M, A_R, A_S = A[np.ix_(roll, slide)], A[np.ix_(roll, roll)], A[np.ix_(slide, slide)]
    if not (np.any(Y) or np.any(M) or np.any(A_S)):
        return merge_flows(_block_flows(roll, X, A_R), drop_zero=True), 0
    if order < 2:
        return merge_flows([(i, float(v)) for i, v in zip(roll, X)] + [(i, float(v)) for i, v in zip(slide, Y)],
                           drop_zero=True), 1
    m_s = len(slide)
    size = max(float(np.linalg.norm(Y)), float(np.sqrt(np.abs(M).max())), float(np.sqrt(np.abs(A_S).max())))
    candidates = {}
    norm_Y = float(np.linalg.norm(Y))
    for K in (m_s, m_s + 1):
        if K == m_s:
            if norm_Y == 0.0:
                continue
            # Y/K plus a simplex of Y's orthogonal complement
            basis = np.linalg.svd(Y[None, :])[2][1:]  # (m_S − 1, m_S) orthonormal, ⟂ Y
            u = _simplex(m_s - 1) @ basis if m_s > 1 else np.zeros((1, 1))
        else:
            u = _simplex(m_s)
        for scale in (0.25, 0.5, 1.0, 2.0):
            blocks = _alternating(X, Y, M, A_R, A_S, roll, slide, Y / K + scale * size * u)
            if blocks is None:
                continue
            flows = [f for block in blocks for f in block]
            cost = sum(abs(t) for _, t in flows)
            if K not in candidates or cost < candidates[K][0]:
                candidates[K] = (cost, blocks)
    K = m_s if m_s in candidates and candidates[m_s][0] <= 1.5 * candidates.get(m_s + 1, (np.inf,))[0] else m_s + 1
    blocks = candidates[K][1]
    flows = merge_flows([f for block in blocks for f in block], drop_zero=True)
    return flows, K
