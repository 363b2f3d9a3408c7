"""Rational functions of sines and cosines, reduced modulo ``sin² x + cos² x = 1``.

An expression that is a fraction N/D of polynomials in ``sin x_i``, ``cos x_i`` (x_i plain
symbols) and other symbols is simplified by trying, for every angle x_i, three ways of
writing N and D: as they are, with every ``sin² x_i`` rewritten as ``1 − cos² x_i``, or
every ``cos² x_i`` as ``1 − sin² x_i`` (each rewriting is exact: it changes the polynomial
by a multiple of ``sin² x_i + cos² x_i − 1``). The common factors of each pair are
cancelled, the numerator and the denominator are each rewritten again their shortest way
(fewest terms), and the shortest fraction (sympy's ``count_ops``) is kept, the unrewritten
one on ties. 3^k pairs for k angles, each one polynomial gcd and 2·3^k dictionary passes — no
``trigsimp``, no ``factor``.
"""

from __future__ import annotations

from itertools import product
from math import comb

import sympy

MAX_ANGLES = 3  # 27 rewritings; more angles than that is not an expression of this kind


def pythagorean_cancel(expr: sympy.Expr):
    """The shortest of the rewritten, cancelled forms of ``expr`` (see the module), or
    ``None`` when ``expr`` is not a fraction of polynomials in sines, cosines and symbols."""
    trig = expr.atoms(sympy.sin, sympy.cos)
    angles = sorted({f.args[0] for f in trig}, key=sympy.default_sort_key)
    if not angles or len(angles) > MAX_ANGLES or not all(x.is_Symbol for x in angles):
        return None
    others = sorted(expr.free_symbols - set(angles), key=lambda s: s.name)
    if any(f.func not in (sympy.sin, sympy.cos) for f in expr.atoms(sympy.Function)):  # tan, exp, K(u, v) …
        return None
    pairs = [(sympy.sin(x), sympy.cos(x)) for x in angles]
    gens = list(others) + [g for pair in pairs for g in pair]
    num, den = sympy.fraction(sympy.cancel(expr))
    try:
        p = sympy.Poly(num, *gens)
        q = sympy.Poly(den, *gens)
    except sympy.PolynomialError:
        return None
    if not (p.domain.is_QQ or p.domain.is_ZZ) or not (q.domain.is_QQ or q.domain.is_ZZ):
        return None
    offset = len(others)
    choices = list(product((None, 0, 1), repeat=len(angles)))
    rulesets = [[(offset + 2 * i + which, offset + 2 * i + 1 - which)
                 for i, which in enumerate(choice) if which is not None] for choice in choices]
    best = None
    for rules in rulesets:
        coeff, pp, qq = _rewritten(p, rules).cancel(_rewritten(q, rules))
        # Each of the cancelled numerator and denominator is then written its shortest way
        # on its own (a denominator shared with other entries keeps its form).
        pp, qq = _shortest(pp, rulesets), _shortest(qq, rulesets)
        candidate = coeff * pp.as_expr() / qq.as_expr()
        ops = sympy.count_ops(candidate)
        if best is None or ops < best[0]:
            best = (ops, candidate)
    return best[1]


def _shortest(poly: sympy.Poly, rulesets) -> sympy.Poly:
    """The rewriting of ``poly`` with the fewest terms (the first of them on ties; the
    first ruleset is the empty one, so ``poly`` itself wins its ties)."""
    best = poly
    for rules in rulesets[1:]:
        other = _rewritten(poly, rules)
        if len(other.terms()) < len(best.terms()):
            best = other
    return best


def _rewritten(poly: sympy.Poly, rules) -> sympy.Poly:
    """``poly`` with g_a^(2k+r) → g_a^r (1 − g_b²)^k for each (a, b) of ``rules``
    (generator indices of one angle's sine and cosine, or cosine and sine)."""
    terms = dict(poly.as_dict())
    for a, b in rules:
        out: dict = {}
        for monom, coeff in terms.items():
            k, r = divmod(monom[a], 2)
            for t in range(k + 1):  # g_a^(2k) = (1 − g_b²)^k = Σ C(k, t) (−g_b²)^t
                m = list(monom)
                m[a] = r
                m[b] += 2 * t
                m = tuple(m)
                out[m] = out.get(m, 0) + coeff * comb(k, t) * (-1) ** t
        terms = {m: c for m, c in out.items() if c}
    return sympy.Poly.from_dict(terms, *poly.gens, domain=poly.domain) if terms else sympy.Poly(0, *poly.gens, domain=poly.domain)
