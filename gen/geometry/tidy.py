"""Targeted, bounded simplification for small geometric expressions.

``sympy.simplify`` on large expressions is slow and unpredictable, so nothing here calls it.
Expressions above ``OPS_LIMIT`` operations are returned unchanged: the emitter's CSE deals
with their size. So are those that ``cancel`` blows up past ``OPS_LIMIT`` and more than
``GROWTH_LIMIT`` times their size, where ``trigsimp`` would be slow and gain nothing.

An expression with a square root of a trigonometric radicand that ``positive_sqrt`` could
not take out (an ellipsoid's |c_u| and |w|: irreducible surds of already tidied radicands)
is not given to ``trigsimp``: each root is held as one positive symbol and the rest is
cancelled and reduced modulo sin² + cos² = 1 as polynomials (:mod:`.pythagoras`), and the
result is kept only when shorter. ``trigsimp`` walking into the radicands again is where
the time went, and it gave back longer radicands than the tidied ones. No other bundled
example has such roots, so their simplification is unchanged.
"""

from __future__ import annotations

import sympy
from sympy.core.traversal import bottom_up

from .pythagoras import pythagorean_cancel
from .trigsimp import trigsimp

OPS_LIMIT = 150
GROWTH_LIMIT = 2  # trigsimp is skipped when ``cancel`` more than doubles an expression past OPS_LIMIT


MEMO_SIZE = 4096  # tidied expressions kept per process (one spec needs a few hundred)

_memo: dict = {}  # canonical expression → (tidied expression, its symbols in name order)


def tidy(expr: sympy.Expr) -> sympy.Expr:
    """trigsimp + cancel ``expr`` when it is small; return it unchanged otherwise.

    Results are memoised up to a renaming of the symbols that keeps their name order: the
    four fingers of a grasp, or a finger and an object of the same kind, give the same
    expressions in different coordinates (``u_a`` / ``u_b``, ``r_f`` / ``r_o``), and sympy's
    canonical orderings compare symbols by name only, so the renamed result (rebuilt node
    by node, not evaluated again) is the one tidying the renamed expression gives.
    Renaming is exact, so a hit is always a correct simplification.
    """
    expr = sympy.sympify(expr)
    if expr.is_Number:
        return expr
    key, symbols = _canonical(expr)
    if key is None or expr.has(sympy.Float):  # sympy < 1.13: Float(2.0) == 2 would mix up keys
        return _tidy(expr)
    hit = _memo.get(key)
    if hit is not None:
        result, first = hit
        return result if first == symbols else _renamed(result, dict(zip(first, symbols)))
    result = _tidy(expr)
    if len(_memo) >= MEMO_SIZE:
        _memo.clear()
    _memo[key] = (result, symbols)
    return result


def _tidy(expr: sympy.Expr) -> sympy.Expr:
    ops = sympy.count_ops(expr)
    if ops > OPS_LIMIT:
        return expr
    cancelled = sympy.cancel(expr)
    if sympy.count_ops(cancelled) > max(OPS_LIMIT, GROWTH_LIMIT * ops):
        # Expanding into one fraction blew the expression up (an ellipsoid's curvature:
        # 141 → 893 operations); trigsimp on that costs seconds and does not give back
        # anything smaller, so the expression is left as it is, like a large one.
        return expr
    surds = _trig_surds(expr)
    if surds:
        held = _tidy_around_surds(expr, surds, ops)
        if held is not None:
            return held
    return sympy.factor_terms(trigsimp(cancelled))


def _trig_surds(expr: sympy.Expr) -> list:
    """The radicands P of the half-integer powers √P^k in ``expr`` whose P is trigonometric,
    in sympy's default order (so the placeholders below are numbered deterministically)."""
    bases = {p.base for p in expr.atoms(sympy.Pow)
             if p.exp.is_Rational and p.exp.q == 2 and p.base.has(sympy.sin, sympy.cos)}
    return sorted(bases, key=sympy.default_sort_key)


def _tidy_around_surds(expr: sympy.Expr, radicands: list, ops: int) -> sympy.Expr:
    """``expr`` as one fraction with each √P held as a positive placeholder w (√P^k → w^k),
    its numerator and denominator reduced modulo sin² + cos² = 1, common factors cancelled,
    then √P put back; ``expr`` itself when that is not shorter; ``None`` when the rest is not
    a fraction of polynomials in sines and cosines (``tidy`` then runs ``trigsimp`` as usual).

    Exact: w stands for the principal root of P, positive wherever the kernel is defined
    (the domain check guards P > 0), and the rest is polynomial arithmetic. ``trigsimp`` is
    not used here: with the radicands hidden its greedy measure prefers sums of angles
    (``sin u sin v cos u cos v`` → ``(cos 2(u−v) − cos 2(u+v))/8``), which the frame's later
    products and squares then blow up. The placeholders are plain symbols with reserved
    names (not Dummies, whose numbering depends on what ran before): the result does not
    depend on the run.
    """
    roots = {rad: sympy.Symbol(f"_tidy_surd_{i}", positive=True) for i, rad in enumerate(radicands)}

    def held(node):
        if node.is_Pow and node.exp.is_Rational and node.exp.q == 2 and node.base in roots:
            return roots[node.base] ** int(2 * node.exp)
        return node

    inner = bottom_up(expr, held)
    result = pythagorean_cancel(inner)
    if result is None:
        return None
    result = sympy.factor_terms(result).xreplace({w: sympy.sqrt(rad) for rad, w in roots.items()})
    return result if sympy.count_ops(result) < ops else expr


def tidy_fraction(expr: sympy.Expr) -> sympy.Expr:
    """A fraction of polynomials in sines and cosines, cancelled and reduced modulo
    sin² + cos² = 1 (:func:`gen.geometry.pythagoras.pythagorean_cancel`) without ``trigsimp``;
    ``tidy(expr)`` when ``expr`` is not of that form.

    For the square of a non-orthogonal chart's |w| (an ellipsoid's ``|c_v|² − (x·c_v)²``),
    where ``trigsimp`` spends most of a second to find what the polynomial reduction finds
    in a tenth of it.
    """
    expr = sympy.sympify(expr)
    result = pythagorean_cancel(expr) if sympy.count_ops(expr) <= OPS_LIMIT else None
    return tidy(expr) if result is None else sympy.factor_terms(result)


def _canonical(expr: sympy.Expr):
    """``(key, symbols)``: ``expr`` with its k free symbols, sorted by name, renamed to fixed
    placeholders ``_tidy_0 … _tidy_{k-1}`` (same assumptions), and those symbols. ``(None, ())``
    when two symbols share a name (their order would not be decided by name)."""
    symbols = tuple(sorted(expr.free_symbols, key=lambda s: s.name))
    names = [s.name for s in symbols]
    if len(set(names)) != len(names) or not all(isinstance(s, sympy.Symbol) and not isinstance(s, sympy.Dummy)
                                                for s in symbols):
        return None, ()
    placeholders = {s: sympy.Symbol(f"_tidy_{i}", **s.assumptions0) for i, s in enumerate(symbols)}
    return _renamed(expr, placeholders), symbols


def _renamed(expr, mapping: dict):
    """``expr`` with the symbols of ``mapping`` replaced, every node rebuilt as it was
    (``evaluate=False``): ``xreplace`` would evaluate again and, say, distribute the 2 of an
    unevaluated ``2*(ψ − u)``, which prints differently."""
    if expr.is_Symbol:
        return mapping.get(expr, expr)
    if not expr.args:
        return expr
    args = tuple(_renamed(a, mapping) for a in expr.args)
    if args == expr.args:
        return expr
    try:
        return expr.func(*args, evaluate=False)
    except TypeError:  # a class without the evaluate option
        return expr.func(*args)


def tidy_matrix(m: sympy.Matrix) -> sympy.Matrix:
    return m.applyfunc(tidy)


def positive_sqrt(expr: sympy.Expr, positive=()) -> sympy.Expr:
    """√expr, pulling out factors that the positivity facts make safe (no ``Abs``).

    Each fact (a radius, ``cos`` of a latitude, an abstract radius function) is swapped
    for a positive Dummy while the root is taken, so sympy may split ``√(r² cos²u)`` into
    ``r cos u``; the run-time domain check guards the facts.
    """
    if sympy.count_ops(expr) > OPS_LIMIT:
        return sympy.sqrt(expr)
    reps = {e: sympy.Dummy(f"pos{i}", positive=True) for i, e in enumerate(positive)}
    back = {d: e for e, d in reps.items()}
    root = sympy.powsimp(sympy.sqrt(sympy.factor(expr.xreplace(reps))))
    return root.xreplace(back)
