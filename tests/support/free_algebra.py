"""Truncated free associative algebra: an independent model of the free nilpotent Lie algebra.

Elements are dicts word (tuple of generator indices) → coefficient, truncated above a word
length. A Lie element is embedded by ``[a, b] = ab − ba``; the exponential is the power
series. Nothing here uses nhgen's structure constants.
"""

from __future__ import annotations



class Series:
    def __init__(self, terms=None, order=3):
        self.order = order
        self.terms = {w: c for w, c in (terms or {}).items() if c != 0 and len(w) <= order}

    def __add__(self, other):
        out = dict(self.terms)
        for w, c in other.terms.items():
            out[w] = out.get(w, 0) + c
        return Series(out, self.order)

    def __sub__(self, other):
        return self + other.scale(-1)

    def scale(self, k):
        return Series({w: c * k for w, c in self.terms.items()}, self.order)

    def __mul__(self, other):
        out = {}
        for w1, c1 in self.terms.items():
            for w2, c2 in other.terms.items():
                if len(w1) + len(w2) <= self.order:
                    out[w1 + w2] = out.get(w1 + w2, 0) + c1 * c2
        return Series(out, self.order)

    def close_to(self, other, tol):
        keys = set(self.terms) | set(other.terms)
        return all(abs(self.terms.get(w, 0) - other.terms.get(w, 0)) <= tol for w in keys)


def one(order):
    return Series({(): 1}, order)


def lie_element(tree, order):
    """The associative expansion of a P. Hall tree (int generator or (left, right))."""
    if isinstance(tree, int):
        return Series({(tree,): 1}, order)
    a, b = lie_element(tree[0], order), lie_element(tree[1], order)
    return a * b - b * a


def exp(x: Series) -> Series:
    total, term = one(x.order), one(x.order)
    for n in range(1, x.order + 1):
        term = (term * x).scale(1 / n)
        total = total + term
    return total


def combination(coefficients: dict, elements, order) -> Series:
    total = Series({}, order)
    for index, c in coefficients.items():
        total = total + lie_element(elements[index], order).scale(c)
    return total


__all__ = ["Series", "one", "lie_element", "exp", "combination"]
