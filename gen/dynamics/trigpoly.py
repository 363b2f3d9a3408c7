"""Exact polynomial arithmetic in the joints' cosines and sines (the fast dynamics path).

A serial arm's kinematics and dynamics are polynomials in ``c_j = cos q_j``, ``s_j = sin q_j``
(revolute joint j), ``q_j`` (prismatic joint j), the parameters and ``q̇``. :class:`TrigRing`
holds them as sparse polynomials (:mod:`sympy.polys.rings`, dicts of exponent tuples) and
keeps every one in the normal form modulo ``s_j² + c_j² − 1``: degree at most 1 in each
``s_j`` (``s_j² → 1 − c_j²``). The leading terms ``s_j²`` are pairwise coprime, so these
relations are a Gröbner basis and the normal form is unique: two expressions are equal as
functions of q exactly when their normal forms are equal, and ``sin² + cos²`` never survives.
That is the only trigonometric simplification the fast path does, applied after every
product, in time linear in the number of terms (no ``expand``/``trigsimp`` on sympy trees).

``d/dq_j = c_j ∂/∂s_j − s_j ∂/∂c_j`` (revolute) or ``∂/∂q_j`` (prismatic), then the normal
form again. :meth:`TrigRing.to_sympy` gives back a sympy expression in ``cos(q_j)``,
``sin(q_j)``, ``q_j`` and the parameter symbols, collected by trigonometric monomial.
"""

from __future__ import annotations

from math import comb

import sympy
from sympy.polys.constructor import construct_domain
from sympy.polys.rings import ring


def coefficient_domain(constants):
    """The smallest sympy domain holding every constant (QQ, an algebraic field, RR …)."""
    constants = [sympy.sympify(c) for c in constants] or [sympy.S.One]
    try:
        domain, _ = construct_domain(constants, extension=True)
    except Exception:  # noqa: BLE001 - constants sympy cannot place: the expression domain
        domain = sympy.EX
    return domain


class TrigRing:
    """Polynomials in ``symbols`` (parameters, velocities …) and the joint variables.

    ``q``: the joint symbols; ``prismatic[j]``: joint j enters as ``q_j`` itself, otherwise
    through ``s_j, c_j``. ``domain``: the coefficients' domain (:func:`coefficient_domain`).
    """

    def __init__(self, q, prismatic, symbols, domain):
        self.q = tuple(q)
        self.prismatic = tuple(bool(p) for p in prismatic)
        self.symbols = tuple(symbols)
        names = [s.name for s in self.symbols]
        self._joint_index = []  # per joint: (index of s, index of c) or (index of q,)
        for qj, is_prismatic in zip(self.q, self.prismatic):
            if is_prismatic:
                self._joint_index.append((len(names),))
                names.append(qj.name)
            else:
                self._joint_index.append((len(names), len(names) + 1))
                names += [f"_s_{qj.name}", f"_c_{qj.name}"]
        self.ring, *gens = ring(",".join(names), domain)
        self.domain = self.ring.domain
        self._symbol_gen = dict(zip(self.symbols, gens[:len(self.symbols)]))
        self._sympy_gens = list(self.symbols)
        for qj, index in zip(self.q, self._joint_index):
            self._sympy_gens += [qj] if len(index) == 1 else [sympy.sin(qj), sympy.cos(qj)]
        self._gens = gens
        self._pairs = [ix for ix in self._joint_index if len(ix) == 2]

    # -- making elements -------------------------------------------------------------------

    def sin(self, j):
        return self._gens[self._joint_index[j][0]]

    def cos(self, j):
        return self._gens[self._joint_index[j][1]]

    def joint(self, j):
        """``q_j`` of a prismatic joint."""
        return self._gens[self._joint_index[j][0]]

    def const(self, value):
        return self.ring(self.domain.from_sympy(sympy.sympify(value)))

    def from_sympy(self, expr):
        """An expression in the ring's symbols and constants (no joint variables) → element."""
        expr = sympy.sympify(expr)
        if not expr.free_symbols:
            return self.const(expr)
        if expr in self._symbol_gen:
            return self._symbol_gen[expr]
        if expr.is_Add:
            out = self.ring.zero
            for a in expr.args:
                out += self.from_sympy(a)
            return out
        if expr.is_Mul:
            out = self.ring.one
            for a in expr.args:
                out *= self.from_sympy(a)
            return out
        if expr.is_Pow and expr.exp.is_Integer and expr.exp >= 0:
            return self.from_sympy(expr.base) ** int(expr.exp)
        raise ValueError(f"not a polynomial in the arm's parameters: {expr}")

    # -- the normal form -------------------------------------------------------------------

    def reduce(self, p):
        """``p`` modulo ``s_j² + c_j² − 1`` for every revolute joint: degree ≤ 1 in each s_j."""
        terms = dict(p)
        for i_s, i_c in self._pairs:
            if not any(m[i_s] >= 2 for m in terms):
                continue
            out: dict = {}
            for m, coeff in terms.items():
                e = m[i_s]
                if e < 2:
                    out[m] = out.get(m, 0) + coeff
                    continue
                k, r = divmod(e, 2)
                base = list(m)
                base[i_s] = r
                for t in range(k + 1):  # s^(2k) = (1 − c²)^k = Σ C(k, t) (−c²)^t
                    mm = list(base)
                    mm[i_c] += 2 * t
                    mm = tuple(mm)
                    out[mm] = out.get(mm, 0) + coeff * (comb(k, t) * (-1) ** t)
            terms = out
        return self.ring.from_dict({m: c for m, c in terms.items() if c}) if terms else self.ring.zero

    def mul(self, a, b):
        return self.reduce(a * b)

    def diff_q(self, p, j):
        """``∂p/∂q_j`` in normal form."""
        index = self._joint_index[j]
        if len(index) == 1:
            return p.diff(self._gens[index[0]])
        s, c = self._gens[index[0]], self._gens[index[1]]
        return self.reduce(c * p.diff(s) - s * p.diff(c))

    # -- back to sympy ---------------------------------------------------------------------

    def to_sympy(self, p) -> sympy.Expr:
        """``Σ_t t · P_t``: trigonometric/joint monomials t times polynomials P_t of the symbols."""
        nsym = len(self.symbols)
        groups: dict = {}
        for m, coeff in p.items():
            groups.setdefault(m[nsym:], []).append((m[:nsym], coeff))
        out = []
        for joint_monom in sorted(groups):
            factor = sympy.Mul(*[g ** e for g, e in zip(self._sympy_gens[nsym:], joint_monom) if e])
            inner = sympy.Add(*[self.domain.to_sympy(c) * sympy.Mul(*[g ** e for g, e in zip(self.symbols, sm) if e])
                                for sm, c in sorted(groups[joint_monom])])
            out.append(factor * inner)
        return sympy.Add(*out)


def matmul(R: TrigRing, A, B):
    """Product of two matrices given as lists of rows of ring elements, in normal form."""
    inner = len(B)
    return [[R.reduce(sum((A[i][k] * B[k][j] for k in range(inner)), R.ring.zero))
             for j in range(len(B[0]))] for i in range(len(A))]


def transpose(A):
    return [list(row) for row in zip(*A)]
