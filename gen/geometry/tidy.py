"""Targeted, bounded simplification for small geometric expressions.

``sympy.simplify`` on large expressions is slow and unpredictable, so nothing here calls it.
Expressions above ``OPS_LIMIT`` operations are returned unchanged: the emitter's CSE deals
with their size.
"""

from __future__ import annotations

import sympy

OPS_LIMIT = 150


def tidy(expr: sympy.Expr) -> sympy.Expr:
    """trigsimp + cancel ``expr`` when it is small; return it unchanged otherwise."""
    expr = sympy.sympify(expr)
    if expr.is_Number or sympy.count_ops(expr) > OPS_LIMIT:
        return expr
    return sympy.factor_terms(sympy.trigsimp(sympy.cancel(expr)))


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
