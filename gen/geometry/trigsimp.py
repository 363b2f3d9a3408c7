"""``sympy.trigsimp`` (its default ``matching`` method, sympy's ``futrig``) with memoised steps.

``futrig`` walks an expression bottom-up and runs, at every node, a greedy tree of Fu's
rules (TR1 … TR22), ``factor`` and ``expand`` variants, each of which walks the node's
subtree again. The same subexpressions come back over and over — at every level of one
walk, in every branch of the greedy tree, in every form entry of a surface, and in every
component of a Lie bracket — and each rule is a pure function of its argument, so
remembering the results changes nothing but the time: :func:`trigsimp` returns exactly
what ``sympy.trigsimp`` returns (tests/test_tidy.py compares them).

The rule tree below is sympy 1.14's ``_futrig``, written out so that its steps can be
memoised; only the memo tables are new. Expressions with Floats are handed to
``sympy.trigsimp`` itself: sympy < 1.13 has ``Float(2.0) == 2``, which would mix up keys.
"""

from __future__ import annotations

import importlib

import sympy
from sympy.core.function import _mexpand, expand_mul
from sympy.core.sorting import _nodes
from sympy.core.traversal import bottom_up
from sympy.functions.elementary.hyperbolic import HyperbolicFunction
from sympy.functions.elementary.trigonometric import TrigonometricFunction
from sympy.strategies.core import identity
from sympy.strategies.tree import greedy

fu = importlib.import_module("sympy.simplify.fu")  # the module; ``sympy.simplify.fu`` is also a function

MEMO_SIZE = 20000  # entries per memoised step before its table is cleared

_tables: list[dict] = []


def _memoised(func):
    """``func(e)`` remembered by ``e`` (calls with further arguments are passed through)."""
    table: dict = {}
    _tables.append(table)

    def call(e, *args, **kwargs):
        if args or kwargs:
            return func(e, *args, **kwargs)
        try:
            return table[e]
        except KeyError:
            pass
        except TypeError:  # unhashable (not a sympy expression)
            return func(e)
        if len(table) >= MEMO_SIZE:
            table.clear()
        out = table[e] = func(e)
        return out

    return call


def clear_memo() -> None:
    """Forget every remembered step (tests use it to compare against fresh runs)."""
    for table in _tables:
        table.clear()


TR1, TR2, TR3, TR2i, TR5, TR6, TR8 = map(_memoised, (fu.TR1, fu.TR2, fu.TR3, fu.TR2i, fu.TR5, fu.TR6, fu.TR8))
TR10, TR10i, TR11, _TR11, TR12, TR14 = map(_memoised, (fu.TR10, fu.TR10i, fu.TR11, fu._TR11, fu.TR12, fu.TR14))
TR15, TR16, TR22, TR111, TRmorrie, L = map(_memoised, (fu.TR15, fu.TR16, fu.TR22, fu.TR111, fu.TRmorrie, fu.L))
factor = _memoised(sympy.factor)
mexpand = _memoised(_mexpand)
expand_mul_ = _memoised(expand_mul)
factor_terms = _memoised(sympy.factor_terms)
factor_normal = _memoised(lambda i: sympy.factor(i.normal()))


def trigsimp(expr: sympy.Expr) -> sympy.Expr:
    """``sympy.trigsimp(expr)`` (method ``matching``), with memoised steps."""
    expr = sympy.sympify(expr)
    if not isinstance(expr, sympy.Expr) or expr.has(sympy.Float):
        return sympy.trigsimp(expr)
    if not expr.args:
        return expr
    old = expr
    e = bottom_up(expr, _node)
    if e.has(HyperbolicFunction):
        e, f = fu.hyper_as_trig(e)
        e = f(bottom_up(e, _node))
    if e != old and e.is_Mul and e.args[0].is_Rational:
        # redistribute leading coeff on 2-arg Add
        e = sympy.Mul(*e.as_coeff_Mul())
    return e


def _trigs(x) -> bool:
    return x.has(TrigonometricFunction)


@_memoised
def _objective(x):
    """The greedy tree's measure (sympy's ``Lops``): the candidates of one step are mostly
    the same few expressions, so their counts are remembered too."""
    return (L(x), x.count_ops(), _nodes(x), len(x.args), x.is_Add)


def _is_expr(e) -> bool:
    if isinstance(e, sympy.Derivative):
        return _is_expr(e.expr)
    if not isinstance(e, sympy.Expr):
        return False
    return all(_is_expr(i) for i in e.args)


def _eapply(func, e, cond=None):
    """``func(e)`` if ``e`` and its arguments are Exprs, else ``func`` on the arguments that are."""
    if not isinstance(e, sympy.Expr):
        return e
    if _is_expr(e) or not e.args:
        return func(e)
    return e.func(*[_eapply(func, ei) if (cond is None or cond(ei)) else ei for ei in e.args])


_TREE = [identity, (
    TR3,  # canonical angles
    TR1,  # sec-csc -> cos-sin
    TR12,  # expand tan of sum
    lambda x: _eapply(factor, x, _trigs),
    TR2,  # tan-cot -> sin-cos
    [identity, lambda x: _eapply(mexpand, x, _trigs)],
    TR2i,  # sin-cos ratio -> tan
    lambda x: _eapply(factor_normal, x, _trigs),
    TR14,  # factored identities
    TR5,  # sin-pow -> cos_pow
    TR10,  # sin-cos of sums -> sin-cos prod
    TR11, _TR11, TR6,  # reduce double angles and rewrite cos pows
    lambda x: _eapply(factor, x, _trigs),
    TR14,  # factored powers of identities
    [identity, lambda x: _eapply(mexpand, x, _trigs)],
    TR10i,  # sin-cos products > sin-cos of sums
    TRmorrie,
    [identity, TR8],  # sin-cos products -> sin-cos of sums
    [identity, lambda x: TR2i(TR2(x))],  # tan -> sin-cos -> tan
    [
        lambda x: _eapply(expand_mul_, TR5(x), _trigs),
        lambda x: _eapply(expand_mul_, TR15(x), _trigs)],  # pos/neg powers of sin
    [
        lambda x: _eapply(expand_mul_, TR6(x), _trigs),
        lambda x: _eapply(expand_mul_, TR16(x), _trigs)],  # pos/neg powers of cos
    TR111,  # tan, sin, cos to neg power -> cot, csc, sec
    [identity, TR2i],  # sin-cos ratio to tan
    [identity, lambda x: _eapply(expand_mul_, TR22(x), _trigs)],  # tan-cot to sec-csc
    TR1, TR2, TR2i,
    [identity, lambda x: _eapply(factor_terms, TR12(x), _trigs)],  # expand tan of sum
)]
_GREEDY = greedy(_TREE, objective=_objective)


@_memoised
def _node(e):
    """sympy's ``_futrig`` on one node (its arguments already simplified)."""
    if not e.has(TrigonometricFunction):
        return e
    if e.is_Mul:
        coeff, e = e.as_independent(TrigonometricFunction)
    else:
        coeff = None
    e = _GREEDY(e)
    if coeff is not None:
        e = coeff * e
    return e
