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


# --- square roots of trigonometric radicands, and the Pythagorean reduction ---------------
# An ellipsoid's |c_u|² = Q and the |w|² numerator P (latitude chart, semi-axes a, b, c):
Q = a**2 * sympy.sin(u)**2 * sympy.cos(v)**2 + b**2 * sympy.sin(u)**2 * sympy.sin(v)**2 + c**2 * sympy.cos(u)**2
P = (-a**2 * b**2 * sympy.cos(u)**2 + a**2 * b**2 - a**2 * c**2 * sympy.cos(u)**2 * sympy.cos(v)**2
     + a**2 * c**2 * sympy.cos(u)**2 + b**2 * c**2 * sympy.cos(u)**2 * sympy.cos(v)**2)


def _agree(e1, e2, points=25, seed=0):
    """``e1`` and ``e2`` agree numerically (relative 1e-12) at random points where Q, P > 0."""
    import random
    rng = random.Random(seed)
    symbols = sorted(e1.free_symbols | e2.free_symbols, key=lambda s: s.name)
    f1, f2 = (sympy.lambdify(symbols, e, "math") for e in (e1, e2))
    for _ in range(points):
        values = {s: rng.uniform(0.5, 2.0) if s.is_positive else rng.uniform(-1.4, 1.4) for s in symbols}
        x1, x2 = f1(*values.values()), f2(*values.values())
        assert abs(x1 - x2) <= 1e-12 * (1 + abs(x1)), (e1, e2, values)


def test_pythagorean_cancel_reduces_and_cancels_to_the_hand_derived_forms():
    from gen.geometry.pythagoras import pythagorean_cancel
    w = sympy.Symbol("w", positive=True)
    # a b sin u cos u (sin²v + cos²v) / (w cos u) = a b sin u / w
    e = (a * b * sympy.sin(u) * sympy.sin(v)**2 * sympy.cos(u) + a * b * sympy.sin(u) * sympy.cos(u) * sympy.cos(v)**2) \
        / (w * sympy.cos(u))
    assert sympy.simplify(pythagorean_cancel(e) - a * b * sympy.sin(u) / w) == 0
    assert pythagorean_cancel(e).count_ops() == (a * b * sympy.sin(u) / w).count_ops()
    # sin⁴ − cos⁴ = sin² − cos² (= (sin² − cos²)(sin² + cos²)): two terms, not one of degree 4
    got = pythagorean_cancel(sympy.sin(u)**4 - sympy.cos(u)**4)
    assert sympy.Poly(got, sympy.sin(u), sympy.cos(u)).total_degree() == 2
    _agree(got, sympy.sin(u)**4 - sympy.cos(u)**4)
    # a polynomial that is already shortest (Q) keeps its form
    assert pythagorean_cancel(Q) == Q
    # not a fraction of polynomials in sin/cos of symbols, or no trig at all: None
    for other in (sympy.tan(u), sympy.sin(u + v), sympy.sqrt(a) * sympy.sin(u), a + b, sympy.Float(0.5) * sympy.sin(u)):
        assert pythagorean_cancel(other) is None, other


def test_surds_of_trig_radicands_are_held_whole_and_the_result_is_equal_and_not_longer():
    """The ellipsoid's frame entries: the square roots are kept as they are (no rewritten
    radicands), the Pythagorean factor of the numerator cancels, the value is unchanged."""
    _fresh()
    e = (a * b * sympy.sin(u) * sympy.sin(v)**2 * sympy.cos(u) + a * b * sympy.sin(u) * sympy.cos(u) * sympy.cos(v)**2) \
        / (sympy.sqrt(P) * sympy.cos(u))
    assert tidy(e) == a * b * sympy.sin(u) / sympy.sqrt(P)
    shared = a * b * c / (Q * sympy.sqrt(P))  # trigsimp rewrote Q and P here into longer forms
    assert tidy(shared) == shared
    mixed = (a**2 - b**2) * sympy.sin(u) * sympy.sin(v) * sympy.cos(u) * sympy.cos(v) / (sympy.sqrt(Q) * sympy.sqrt(P))
    got = tidy(-mixed)
    assert sympy.count_ops(got) <= sympy.count_ops(mixed)
    assert {p.base for p in got.atoms(sympy.Pow) if p.exp.is_Rational and p.exp.q == 2} == {Q, P}  # radicands as given
    _agree(got, -mixed)
    for result in (tidy(e), got):
        assert not any(s.name.startswith("_tidy") for s in result.free_symbols)


def test_tidy_fraction_gives_the_ellipsoids_w_squared_exactly_and_shorter():
    """|c_v|² − (x·c_v)² of the ellipsoid, with |c_v|² and x·c_v = c_u·c_v/|c_u| written out
    by hand from c(u, v) = (a sin u cos v, b sin u sin v, c cos u)."""
    from gen.geometry.tidy import tidy_fraction
    cu = sympy.Matrix([a * sympy.cos(u) * sympy.cos(v), b * sympy.cos(u) * sympy.sin(v), -c * sympy.sin(u)])
    cv = sympy.Matrix([-a * sympy.sin(u) * sympy.sin(v), b * sympy.sin(u) * sympy.cos(v), 0])
    w_sq = cv.dot(cv) - cu.dot(cv)**2 / cu.dot(cu)
    _fresh()
    got = tidy_fraction(w_sq)
    _agree(got, w_sq)
    # one fraction with the factor sin²u pulled out, so that positive_sqrt can take its root
    numerator, denominator = sympy.fraction(got)
    assert sympy.sin(u)**2 in sympy.Mul.make_args(numerator)
    assert not denominator.has(sympy.Pow) or all(p.exp > 0 for p in denominator.atoms(sympy.Pow))
    # Lagrange's identity: |w|² = |c_u × c_v|² / |c_u|², a closed form independent of the code
    _agree(got, cu.cross(cv).dot(cu.cross(cv)) / cu.dot(cu))
    assert all(p.exp.is_Integer for p in got.atoms(sympy.Pow))  # no roots brought in


def test_a_surd_next_to_functions_the_reduction_cannot_hold_still_gets_trigsimp():
    """tan u (1 − sin²u) / √(cos u) is not a polynomial fraction in sin/cos: trigsimp still
    runs and gives sin u cos u / √(cos u) (= sin u √(cos u)), not the input."""
    _fresh()
    e = sympy.tan(u) * (1 - sympy.sin(u)**2) / sympy.sqrt(sympy.cos(u))
    got = tidy(e)
    assert got != e and not got.has(sympy.tan)
    _agree(got, sympy.sin(u) * sympy.sqrt(sympy.cos(u)))
