"""The memoised differentiator of gen.regrasp.derivative against sympy's own ``diff``.

The reference is ``expr.diff(s)`` (sympy.Derivative), an independent implementation of the
same rules: the results must be the same expressions (``==``), not only the same values, so
that ∂Ψ/∂λ is the one sympy would form.
"""

from __future__ import annotations

import pytest
import sympy

from gen.dynamics import Link, planar_arm
from gen.regrasp.constraints import inverse_dynamics
from gen.regrasp.derivative import Differentiator

x, y, z = sympy.symbols("x y z", real=True)
n = sympy.Symbol("n", integer=True)

CASES = [
    x ** 3 * sympy.sin(x * y) + sympy.cos(x + z) ** 2 / (1 + y ** 2),
    (x - y) ** 2 * (x + 2 * z) ** -3 + sympy.sqrt(x ** 2 + y ** 2 + sympy.Rational(1, 10 ** 12)),
    x ** y + y ** (2 * x),                                  # exponents that depend on s
    sympy.Abs(x - 1) - sympy.Abs(x) + sympy.Abs(x * z),     # Abs of real arguments
    sympy.atan2(y, x) * sympy.exp(x * z),                   # handed to sympy
    sympy.Float(2.5) * x ** 2 + 2 * x ** 2 + x ** n,        # Float and Integer coefficients apart
    7 * y + z,                                              # free of x
]


@pytest.mark.parametrize("expr", CASES)
@pytest.mark.parametrize("s", [x, y])
def test_same_expression_as_sympy_diff(expr, s):
    assert Differentiator()(expr, s) == expr.diff(s)


def test_one_instance_over_shared_subtrees_of_an_arm_torque():
    links = [Link(0.40, 2.0, 0.20, 0.030, 0.05), Link(0.35, 1.5, 0.17, 0.020, 0.05),
             Link(0.15, 0.5, 0.07, 0.002, 0.02)]
    arm = planar_arm(links, gravity=9.81)
    qdd = sympy.symbols("a1:4", real=True)
    tau = inverse_dynamics(arm, arm.q, arm.qd, qdd, (sympy.Symbol("m", positive=True), sympy.Rational(1, 300), 9.81))
    d = Differentiator()  # one memo over all entries and symbols, as lambda_derivative uses it
    for entry in tau:
        for s in list(arm.q) + list(arm.qd) + list(qdd):
            assert d(entry, s) == entry.diff(s)
