"""gen.geometry.tidy and gen.geometry.trigsimp: the shortcuts that make generation fast give
the results of the slow path.

* ``trigsimp`` (memoised steps) returns what ``sympy.trigsimp`` returns, cold and warm;
* ``tidy``'s memo, hit by a renamed expression, returns what a fresh ``tidy`` of that
  expression returns (printed text compared, so the generated files cannot change);
* an expression that ``cancel`` blows up is returned unchanged; a small one is simplified.
"""

from __future__ import annotations

import sympy

from gen.geometry import tidy as tidy_module
from gen.geometry import trigsimp as trigsimp_module
from gen.geometry.tidy import GROWTH_LIMIT, OPS_LIMIT, tidy
from gen.geometry.trigsimp import trigsimp

u, v, psi = sympy.symbols("u v psi", real=True)
r_f, r_o = sympy.symbols("r_f r_o", positive=True)
a, b, c = sympy.symbols("a b c", positive=True)


def _fresh():
    tidy_module._memo.clear()
    trigsimp_module.clear_memo()


# Expressions of the kinds the derivation tidies: Gram sums, frame entries, Montana's
# rotated curvature, a ratio with tan, an ellipsoid metric entry.
SAMPLES = [
    r_f**2 * sympy.sin(u)**2 * sympy.sin(v)**2 + r_f**2 * sympy.sin(u)**2 * sympy.cos(v)**2 + r_f**2 * sympy.cos(u)**2,
    (sympy.sin(psi)**2 / r_o + sympy.cos(psi)**2 / r_o) * (1 + sympy.tan(u)**2) - 1 / (r_o * sympy.cos(u)**2),
    (sympy.cos(psi) * sympy.sin(u) - sympy.sin(psi) * sympy.cos(u))**2 + sympy.sin(2 * psi) * sympy.sin(2 * u) / 2,
    r_f**2 * (sympy.tan(u)**2 + 1) * sympy.sin(psi)**2 / (r_f + r_o)**2
    + r_f**2 * (sympy.tan(u)**2 + 1) * sympy.cos(psi)**2 / (r_f + r_o)**2,
    (a**2 * sympy.sin(u) * sympy.sin(v) * sympy.cos(u) * sympy.cos(v) - b**2 * sympy.sin(u) * sympy.sin(v) * sympy.cos(u)
     * sympy.cos(v)) / sympy.sqrt(a**2 * sympy.sin(u)**2 * sympy.cos(v)**2 + b**2 * sympy.sin(u)**2 * sympy.sin(v)**2
                                  + c**2 * sympy.cos(u)**2),
    sympy.sinh(u) / sympy.tanh(u) + sympy.cosh(v)**2 - sympy.sinh(v)**2,
]


def test_memoised_trigsimp_is_sympys_trigsimp_cold_and_warm():
    expected = [sympy.trigsimp(e) for e in SAMPLES]
    _fresh()
    cold = [trigsimp(e) for e in SAMPLES]
    warm = [trigsimp(e) for e in SAMPLES]
    for e, want, got_cold, got_warm in zip(SAMPLES, expected, cold, warm):
        assert got_cold == want and sympy.srepr(got_cold) == sympy.srepr(want), e
        assert got_warm == want, e
    assert sympy.trigsimp(SAMPLES[0]) == r_f**2  # the reference does simplify
    assert trigsimp(sympy.Float(2.0) * sympy.sin(u)**2 + 2.0 * sympy.cos(u)**2) == sympy.trigsimp(
        sympy.Float(2.0) * sympy.sin(u)**2 + 2.0 * sympy.cos(u)**2)


def test_memo_hit_by_a_renamed_expression_gives_the_fresh_result():
    """Finger a's expression first, then finger b's: the second is a memo hit, renamed."""
    u_a, v_a, psi_a, u_b, v_b, psi_b = sympy.symbols("u_a v_a psi_a u_b v_b psi_b", real=True)
    for template in SAMPLES[:5]:
        e_a = template.xreplace({u: u_a, v: v_a, psi: psi_a})
        e_b = template.xreplace({u: u_b, v: v_b, psi: psi_b})
        _fresh()
        tidy(e_a)
        entries = len(tidy_module._memo)
        hit = tidy(e_b)
        assert len(tidy_module._memo) == entries  # b was answered from a's entry
        _fresh()
        fresh = tidy(e_b)
        assert hit == fresh and str(hit) == str(fresh), template
        assert hit.free_symbols <= e_b.free_symbols


def test_a_renaming_that_changes_the_name_order_is_not_a_hit():
    """y(sin²x + cos²x) + x, then x(sin²y + cos²y) + y: the same tree with x and y swapped,
    which reverses their name order, so the second is tidied on its own."""
    x, y = sympy.symbols("x y", real=True)
    _fresh()
    assert tidy(sympy.sin(x)**2 * y + sympy.cos(x)**2 * y + x) == x + y
    entries = len(tidy_module._memo)
    assert tidy(sympy.sin(y)**2 * x + sympy.cos(y)**2 * x + 2 * y) == x + 2 * y
    assert len(tidy_module._memo) == entries + 1


def test_expression_that_cancel_blows_up_is_returned_unchanged_and_small_ones_are_tidied():
    xs = sympy.symbols("x0:6", real=True)
    blown = sum(sympy.sin(xi) / (xi + sympy.cos(xs[(i + 1) % 6])) for i, xi in enumerate(xs))
    ops = sympy.count_ops(blown)
    assert ops <= OPS_LIMIT < sympy.count_ops(sympy.cancel(blown))
    assert sympy.count_ops(sympy.cancel(blown)) > GROWTH_LIMIT * ops
    _fresh()
    assert tidy(blown) == blown
    small = (sympy.sin(u)**2 + sympy.cos(u)**2) * r_o / (r_o * sympy.cos(v))
    assert tidy(small) == 1 / sympy.cos(v)
