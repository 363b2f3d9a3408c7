"""A cheap numeric proof that a chart cannot give the strictly triangular form.

The symbolic check of :mod:`gen.triangular.form` simplifies every entry of ``G̃ = G L``
before it compares them; on a body that is not of revolution in its chart (an ellipsoid
with three different semi-axes) that costs seconds and fails anyway. The necessary
conditions below are tested first on the *unsimplified* entries, at a few fixed points of
the chart, evaluated to 30 digits:

* ``ψ̇`` has no ``w_2`` part:       ``G̃[ψ, 2] = 0``;
* ``σ = G̃[ψ, 1]`` does not depend on ``u``;
* the ``x`` and ``y`` rows do not depend on ``u``.

A condition fails only when the entries differ by far more than the evaluation's rounding
(``TOLERANCE``, against errors near 1e-28), which no simplification can undo, so a reported
obstruction is a proof for the spec's parameter values — and an identity in the parameters
would hold at those values too. Passing these tests proves nothing: the symbolic check
decides then.
"""

from __future__ import annotations

import sympy

DIGITS = 30
TOLERANCE = 1e-12  # relative; rounding at 30 digits is ~1e-28
FRACTIONS = ((0.31, 0.57, 0.23), (0.68, 0.41, 0.79))  # sample points: where in the (u, v, ψ) boxes
U_SHIFT = 0.29  # the second value of u, as a fraction of its box


def chart_obstruction(system, fields, z):
    """Why the rows ``fields`` (5×2, unsimplified ``G L`` in z order ``z = (u, v, ψ, x, y)``)
    cannot be strictly triangular, or None if the necessary conditions hold at the sample points.

    ``system`` gives the concrete values of the abstract form functions, the parameter
    defaults and the chart boxes (states in ``system.states`` order).
    """
    u, v, psi = z[0], z[1], z[2]
    boxes = dict(zip(system.states, system.state_boxes()))
    fixed = {p: sympy.Float(value, DIGITS) for p, value in system.params.items()}
    rest = [s for s in system.states if s not in (u, v, psi)]

    def at(fraction, sym):
        lo, hi = boxes[sym]
        return sympy.Float(lo + fraction * (hi - lo), DIGITS)

    abstract = dict(system.abstract)  # f(a, b) → value (may use further abstract functions)

    def number(expr, point, memo):
        """``expr`` at ``point``, its abstract functions (and their derivatives) evaluated
        first, one at a time: substituting them all makes trees too large for evalf."""
        reps = {}
        for d in expr.atoms(sympy.Derivative):
            if d.expr in abstract:
                if d not in memo:
                    memo[d] = number(abstract[d.expr].diff(*d.variable_count), point, memo)
                reps[d] = memo[d]
        for f in expr.atoms(sympy.Function):
            if f in abstract:
                if f not in memo:
                    memo[f] = number(abstract[f], point, memo)
                reps[f] = memo[f]
        return expr.xreplace(reps).evalf(DIGITS, subs=point)

    def value(i, j, point, memo):
        out = number(fields[i, j], point, memo)
        try:
            c = complex(out)
        except TypeError:  # a symbol left, zoo, nan: this point proves nothing
            return None
        # off the real domain (a root of a negative number) identities that rely on the
        # positivity facts may fail: such a point proves nothing either
        return c if abs(c.imag) <= TOLERANCE * (1 + abs(c.real)) else None

    checks = [((2, 1), f"ψ̇ has a w_2 term in the chart ({u}, {v})", False)]
    checks.append(((2, 0), f"σ = ψ̇/w_1 depends on {u} in the chart ({u}, {v})", True))
    for row in (3, 4):
        for col in (0, 1):
            checks.append(((row, col), f"the {z[row]} row depends on {u} in the chart ({u}, {v})", True))
    for fu, fv, fpsi in FRACTIONS:
        base = {**fixed, v: at(fv, v), psi: at(fpsi, psi), **{s: at(0.5, s) for s in rest}}
        first = {**base, u: at(fu, u)}
        second = {**base, u: at((fu + U_SHIFT) % 1.0, u)}
        memo_first, memo_second = {}, {}
        for (i, j), reason, compare in checks:
            a = value(i, j, first, memo_first)
            if a is None or not _finite(a):
                continue
            if not compare:
                if abs(a) > TOLERANCE:
                    return reason
                continue
            b = value(i, j, second, memo_second)
            if b is not None and _finite(b) and abs(a - b) > TOLERANCE * (1 + abs(a) + abs(b)):
                return reason
    return None


def _finite(c: complex) -> bool:
    return c == c and abs(c) != float("inf")
