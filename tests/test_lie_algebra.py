"""P. Hall bases, their structure constants and the CFS equation (THEORY §4–5).

References: Witt dimensions from the literature (OEIS A001037 for m = 2, A027376 m = 3,
A027377 m = 4); THEORY §5's reference rows; and an independent model of the free nilpotent
Lie algebra inside the truncated free associative algebra (tests/support/free_algebra.py).
"""

import numpy as np
import pytest
import sympy

from gen.lie import HallBasis, cfs_matrix, witt
from support import free_algebra as fa

KNOWN_DIMENSIONS = {
    2: [2, 1, 2, 3, 6, 9],
    3: [3, 3, 8, 18, 48, 116],
    4: [4, 6, 20, 60, 204, 670],
}


@pytest.mark.parametrize("m", [2, 3, 4])
def test_hall_basis_counts_match_witt(m):
    basis = HallBasis(m, 6)
    counts = [len(basis.of_degree(d)) for d in range(1, 7)]
    assert counts == KNOWN_DIMENSIONS[m]
    assert [witt(m, d) for d in range(1, 7)] == KNOWN_DIMENSIONS[m]


def test_labels_and_order_for_two_generators():
    assert HallBasis(2, 3).labels == ("g1", "g2", "[g1,g2]", "[g1,[g1,g2]]", "[g2,[g1,g2]]")
    deg4 = [HallBasis(2, 4).labels[i] for i in HallBasis(2, 4).of_degree(4)]
    assert deg4 == ["[g1,[g1,[g1,g2]]]", "[g2,[g1,[g1,g2]]]", "[g2,[g2,[g1,g2]]]"]


@pytest.mark.parametrize("m,depth", [(2, 5), (3, 4)])
def test_hall_elements_are_independent_and_brackets_expand_correctly(m, depth):
    """In the free associative algebra: each degree's Hall elements are linearly
    independent (so they are a basis, by the Witt count), and every structure constant
    [B_i, B_j] = Σ c_k B_k holds word by word."""
    basis = HallBasis(m, depth)
    expansions = [fa.lie_element(t, depth) for t in basis.elements]
    for d in range(1, depth + 1):
        idx = basis.of_degree(d)
        words = sorted({w for i in idx for w in expansions[i].terms})
        matrix = np.array([[expansions[i].terms.get(w, 0) for i in idx] for w in words], dtype=float)
        assert np.linalg.matrix_rank(matrix) == len(idx)
    for i in range(len(basis)):
        for j in range(len(basis)):
            if basis.degrees[i] + basis.degrees[j] > depth:
                continue
            lhs = expansions[i] * expansions[j] - expansions[j] * expansions[i]
            rhs = fa.combination(basis.bracket(i, j), basis.elements, depth)
            assert lhs.close_to(rhs, 0), (basis.labels[i], basis.labels[j])


def test_cfs_reference_rows_of_theory():
    h = sympy.symbols("h1:6")
    v = sympy.symbols("v1:6")
    rows = list(cfs_matrix(HallBasis(2, 3), h) * sympy.Matrix(v))
    h1, h2, h3, h4, h5 = h
    v1, v2, v3, v4, v5 = v
    expected = [v1, v2, h1 * v2 + v3, h1**2 * v2 / 2 + h1 * v3 + v4, h1 * h2 * v2 + h2 * v3 + v5]
    assert [sympy.expand(a - b) for a, b in zip(rows, expected)] == [0] * 5
    rows2 = list(cfs_matrix(HallBasis(2, 2), h[:3]) * sympy.Matrix(v[:3]))
    assert [sympy.expand(a - b) for a, b in zip(rows2, expected[:3])] == [0] * 3


@pytest.mark.parametrize("m,order", [(2, 3), (2, 4), (3, 3)])
def test_cfs_solves_the_formal_equation(m, order):
    """Independent check: with ḣ = A(h) v, d/dt (e^{h_s B_s} ⋯ e^{h_1 B_1}) = S Σ B_i v_i
    in the truncated free associative algebra, at random h, v."""
    basis = HallBasis(m, order)
    s = len(basis)
    hs = sympy.symbols(f"h1:{s + 1}")
    A = sympy.lambdify(hs, cfs_matrix(basis, hs), "numpy")
    rng = np.random.default_rng(m * 10 + order)
    elements = [fa.lie_element(t, order) for t in basis.elements]
    for _ in range(3):
        h, v = rng.normal(size=s), rng.normal(size=s)
        hdot = np.asarray(A(*h), dtype=float) @ v
        factors = [fa.exp(elements[k].scale(h[k])) for k in range(s)]

        def product(items):
            out = fa.one(order)
            for f in items:
                out = out * f
            return out

        # S = E_s ⋯ E_1: the list reversed; ∂S/∂h_k = E_s ⋯ E_{k+1} B_k E_k ⋯ E_1.
        S = product(factors[::-1])
        dS = fa.Series({}, order)
        for k in range(s):
            left = product(factors[k + 1:][::-1])
            right = product(factors[:k + 1][::-1])
            dS = dS + (left * elements[k] * right).scale(hdot[k])
        rhs = S * fa.combination({i: v[i] for i in range(s)}, basis.elements, order)
        assert dS.close_to(rhs, 1e-9)
