"""Loop-invariant hoisting, unit tier: which arguments a kernel is swept along
(``Kernel.inner`` / ``inner_arguments``), the split of a CSE'd body into per-group and
per-point statements (gen/emit/nest.py), and the C printer's integer powers. Hand-built
kernels, no compiler; the compiled nested entries are checked against numpy in
tests/test_c_backend.py."""

from __future__ import annotations

import math

import pytest
import sympy

from gen.backends.printers import MAX_PRODUCT_POWER, CExprPrinter
from gen.emit.nest import split_body
from gen.emit.statements import ConstantPool, kernel_body
from gen.ir import AUXILIARY, INPUT, STATE, Argument, IRError, Kernel, column, parameter_argument

lam, s0, s1, a, x1, u1 = sympy.symbols("lmbda s0 s1 a x1 u1", real=True)
LAM = Argument("lam", (lam,), "phase", AUXILIARY)
SIGMA = Argument("sigma", (s0, s1), "sample", AUXILIARY)
P = parameter_argument((a,))
X = Argument("x", (x1,), "state", STATE)
U = Argument("u", (u1,), "input", INPUT)

# entries: 0 and 2 depend on λ, 1 does not; sin(s0)*a and s1**2 are shared by λ-dependent ones
ENTRIES = [sympy.sin(s0) * a + lam * sympy.sin(s0) * a, s1 ** 2 * sympy.cos(s0), sympy.cos(lam * s1 ** 2) + s1 ** 2]


def _psi(**kw):
    return Kernel("psi", (LAM, SIGMA, P), column(ENTRIES), (3,), "psi", "test", **kw)


def test_inner_arguments_are_inferred_for_a_scalar_and_a_vector_auxiliary_argument():
    assert _psi().inner_arguments == (LAM,)
    assert _psi(inner=()).inner_arguments == ()
    assert _psi(inner=("sigma",)).inner_arguments == (SIGMA,)
    # states and inputs are never inferred (rhs(x, u) of a one-input system stays flat)
    assert Kernel("rhs", (X, U, P), column([x1 * u1]), (1,), "f", "rhs").inner_arguments == ()
    # two scalars, or one auxiliary argument alone: nothing to infer
    other = Argument("mu", (s1,), "another scalar", AUXILIARY)
    assert Kernel("two", (LAM, other), column([lam * s1]), (1,), "f", "f").inner_arguments == ()
    assert Kernel("one", (SIGMA, P), column([s0]), (1,), "f", "f").inner_arguments == ()


@pytest.mark.parametrize("inner, message", [
    (("p",), "must be distinct names of its arguments other than the parameters"),
    (("nope",), "must be distinct names"),
    (("lam", "lam"), "must be distinct names"),
])
def test_bad_inner_arguments_are_refused(inner, message):
    with pytest.raises(IRError, match=message):
        _psi(inner=inner)


def test_inner_arguments_must_leave_an_argument_to_group_by():
    with pytest.raises(IRError, match="leave no argument to group the points by"):
        Kernel("k", (LAM, SIGMA), column([lam * s0]), (1,), "k", "k", inner=("lam", "sigma"))


def _split(kernel):
    body = kernel_body(kernel, ConstantPool())
    inner = [s for arg in kernel.inner_arguments for s in arg.symbols]
    return body, split_body(body, inner, [s for arg in kernel.args for s in arg.symbols])


def test_the_split_puts_exactly_the_lambda_free_statements_in_the_group_part():
    body, split = _split(_psi())
    assert sorted(split.group + split.point) == list(range(len(body.temporaries)))
    assert split.group_outputs == (1,) and split.point_outputs == (0, 2)
    point_names = {body.temporaries[i][0] for i in split.point}
    for i in split.group:  # no group statement reads λ or a per-point temporary
        assert not body.temporaries[i][1].free_symbols & ({lam} | point_names)
    # every per-point statement depends on λ (directly or through another per-point one)
    for i in split.point:
        assert body.temporaries[i][1].free_symbols & ({lam} | point_names)
    assert lam not in split.hoisted and not set(split.hoisted) & point_names
    assert split.group == tuple(sorted(split.group)) and split.point == tuple(sorted(split.point))


def test_group_then_point_evaluation_reproduces_every_entry():
    """Evaluating the group statements (and keeping only the hoisted values), then the
    per-point statements from those and λ, gives the entries evaluated directly."""
    kernel = _psi()
    body, split = _split(kernel)
    values = {s0: 0.7, s1: -1.3, a: 2.5}
    group = dict(values)
    for i in split.group:
        name, expr = body.temporaries[i]
        group[name] = float(expr.subs(group))
    kept = {s: group[s] for s in split.hoisted}
    for i in split.group_outputs:
        kept[("out", i)] = float(body.outputs[i].subs(group))
    for lam_value in (0.0, 0.3, 1.0):
        point = {sym: v for sym, v in kept.items() if not isinstance(sym, tuple)}
        point[lam] = lam_value
        for i in split.point:
            name, expr = body.temporaries[i]
            point[name] = float(expr.subs(point))
        got = [kept[("out", i)] if i in split.group_outputs else float(body.outputs[i].subs(point))
               for i in range(len(ENTRIES))]
        expected = [float(e.subs({**values, lam: lam_value})) for e in ENTRIES]
        assert got == pytest.approx(expected, rel=1e-14, abs=1e-14)


@pytest.mark.parametrize("n", [5, 6, 7, 13, -5, MAX_PRODUCT_POWER])
def test_integer_powers_above_four_print_as_products(n):
    text = CExprPrinter().doprint(x1 ** n)
    assert "pow(" not in text
    value = eval(text, {"x1": 1.0 + 2.0 ** -20})  # products and a division are Python too
    assert value == pytest.approx(math.pow(1.0 + 2.0 ** -20, n), rel=abs(n) * 2.0 ** -52)


def test_other_powers_still_use_pow():
    assert CExprPrinter().doprint(x1 ** (MAX_PRODUCT_POWER + 1)).startswith("pow(")
    assert CExprPrinter().doprint(x1 ** sympy.Rational(1, 3)).startswith("pow(")
