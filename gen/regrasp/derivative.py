"""``∂e/∂s`` with every subtree's derivative memoised: the same expression as ``e.diff(s)``.

    from gen.regrasp.derivative import Differentiator
    d = Differentiator()
    d(expr, s)        # == expr.diff(s) (sympy's own result, structurally equal)

Why: ``sympy.Derivative`` re-walks the whole subtree at every node it descends into (its
free symbols, a ``replace`` that canonicalises nested Derivatives, an ``is_zero`` query on
each partial result), so one ``diff`` of a torque (several hundred operations) costs
quadratically in its depth, and :func:`gen.regrasp.constraints.lambda_derivative` takes
one per (definition, λ-dependent symbol). Here the node rules are sympy's own for the node
types that torques, polynomials and distances are made of — ``Add`` (sum of the arguments'
derivatives), ``Mul`` (the Leibniz rule as ``Mul._eval_derivative_n_times`` writes it for
n = 1), ``Pow`` (``Pow._eval_derivative``), ``Function`` subclasses that use
``Function._eval_derivative`` (``sin``, ``cos``, … : ``fdiff(i) · ∂a_i/∂s``), ``Abs`` of a
real argument (``∂a/∂s · sign(a)``) — applied to memoised derivatives of the arguments;
every other node is handed to ``expr.diff(s)`` itself. A subtree whose arguments all have
derivative 0 gets 0, which is what ``Derivative`` returns for an expression free of ``s``.
The one departure: a Leibniz term whose factor derivative is 0 is dropped, where sympy's Mul
would turn it into NaN if another factor were provably infinite (no kernel expression has
such a factor). The memo is keyed by the
subtree's identity (``id``), not by equality: with sympy < 1.13 ``Float(2.0) == 2``, so an
equality-keyed memo could hand ``2*x``'s result to ``2.0*x``.
"""

from __future__ import annotations

import sympy
from sympy.core.function import ArgumentIndexError, Function


class Differentiator:
    """Memoised ``∂/∂s`` over many expressions that share subtrees (one instance per
    derivation; it keeps every subtree it has seen alive, so ids stay unique)."""

    def __init__(self):
        self._memo: dict = {}

    def __call__(self, expr, s):
        expr = sympy.sympify(expr)
        key = (id(expr), s)
        hit = self._memo.get(key)
        if hit is not None:
            return hit[1]
        out = self._derive(expr, s)
        self._memo[key] = (expr, out)
        return out

    def _derive(self, expr, s):
        if expr == s:
            return sympy.S.One
        if not expr.args:  # another symbol or a number
            return sympy.S.Zero
        if isinstance(expr, sympy.Add):
            parts = [self(a, s) for a in expr.args]
            if all(p is sympy.S.Zero for p in parts):
                return sympy.S.Zero
            return expr.func(*parts)  # Add._eval_derivative
        if isinstance(expr, sympy.Mul):
            args = list(expr.args)
            parts = [self(a, s) for a in args]
            if all(p is sympy.S.Zero for p in parts):
                return sympy.S.Zero
            # Mul._eval_derivative_n_times(s, 1): Σ_i Mul(a_1, …, ∂a_i, …, a_m). The terms with
            # ∂a_i = 0 are left out: Mul makes them 0 after asking every other factor whether
            # it is infinite (NaN then), a query on large subtrees that finite kernels never need
            return sympy.Add(*[sympy.Mul(*(args[:i] + [d] + args[i + 1:]))
                               for i, d in enumerate(parts) if d is not sympy.S.Zero])
        if isinstance(expr, sympy.Pow):
            dbase, dexp = self(expr.base, s), self(expr.exp, s)
            if dbase is sympy.S.Zero and dexp is sympy.S.Zero:
                return sympy.S.Zero
            if dexp is sympy.S.Zero:  # Pow._eval_derivative with 0·log(base) = 0 left out
                return expr * (dbase * expr.exp / expr.base)
            return expr._eval_derivative(s)
        if isinstance(expr, Function) and type(expr)._eval_derivative is Function._eval_derivative:
            parts = [self(a, s) for a in expr.args]
            if all(p is sympy.S.Zero for p in parts):
                return sympy.S.Zero
            terms = []
            try:
                for i, da in enumerate(parts, start=1):  # Function._eval_derivative
                    if da.is_zero:
                        continue
                    terms.append(expr.fdiff(i) * da)
            except ArgumentIndexError:  # no closed-form partial: sympy's own (a Subs)
                return expr.diff(s)
            return sympy.Add(*terms)
        if isinstance(expr, sympy.Abs) and expr.args[0].is_extended_real:
            # Abs._eval_derivative of a real argument: ∂a/∂s · sign(conjugate(a))
            arg = expr.args[0]
            darg = self(arg, s)
            return sympy.S.Zero if darg is sympy.S.Zero else darg * sympy.sign(sympy.conjugate(arg))
        return expr.diff(s)
