"""The input transformation that puts a body of revolution rolling on a plane into strictly
triangular form, and the exact flows of its two input directions (docs/theory.md §7).

With the object's chart coordinates as inputs, ``u̇ = w_1``, ``v̇ = w_2`` (``ω = L(x) w``,
``L = G_o⁻¹`` where ``G_o`` are the object rows of G), the state ``z = (u, v, ψ, x, y)``
obeys ``ż = G̃(z) w`` with ``G̃ = G L``, and each component depends only on the ones
before it — checked symbolically here, not assumed:

* ``ψ̇ = σ(v) w_1`` (no ``w_2`` term, σ depends on v only);
* ``(ẋ, ẏ)`` depend on (v, ψ) only, the ``w_1`` part being a first harmonic in ψ.

Flow of ``w = (λ, 0)`` for time t (closed form, δ = σ(v) λ t)::

    u + λt,  v,  ψ + δ,  (x, y) + λt · a(v, ψ + δ/2) · sinc(δ/2)

(exact because ∫_{ψ}^{ψ+δ} (α cos s + β sin s) ds = 2 sin(δ/2)·(α cos + β sin)(ψ + δ/2)).
Flow of ``w = (0, λ)``: u and ψ stay, v moves linearly, and (x, y) gain
``∫_{v}^{v+λt} b(s, ψ) ds`` — a quadrature of the emitted ``w2_rates`` kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..geometry.tidy import tidy
from ..geometry.trigsimp import trigsimp
from ..symbols import symbol
from .obstruction import chart_obstruction


class NotTriangular(ValueError):
    """The system is not a single body of revolution rolling on a plane."""


@dataclass(frozen=True)
class TriangularForm:
    """``z_states``: (u, v, ψ, x, y) as state symbols of the system; ``fields``: G̃ (5×2,
    rows in z order); ``input_map``: L (2×2, ω = L w); ``sigma``: σ(v); ``flow_w1``:
    z after the w1 flow (5×1, in z, λ, t); ``w2_rates``: (ẋ, ẏ) per unit w_2 (2×1, in v, ψ)."""

    z_states: tuple
    fields: sympy.Matrix
    input_map: sympy.Matrix
    sigma: sympy.Expr
    flow_w1: sympy.Matrix
    w2_rates: sympy.Matrix
    lam: sympy.Symbol
    time: sympy.Symbol


def _depends_only_on(expr, allowed, system) -> bool:
    concrete = system.concrete(sympy.sympify(expr))
    return concrete.free_symbols <= set(allowed) | set(system.params)


def triangular_form(system) -> TriangularForm:
    """Derive and verify the strictly triangular form of ``system``; NotTriangular if the
    system has another structure (several fingers, a curved finger, a body that is not of
    revolution, a twist input)."""
    if len(system.contacts) != 1 or system.m != 2:
        raise NotTriangular("needs exactly one finger with two inputs (a soft_finger contact)")
    forms = list(system.forms.values())
    finger, obj = forms[0], forms[1]
    if finger.surface.kind != "plane":
        raise NotTriangular(f"needs a plane finger (got a {finger.surface.kind})")
    if obj.surface.kind not in ("sphere", "surface_of_revolution", "radial_harmonics", "ellipsoid", "torus"):
        raise NotTriangular(f"needs a body with an axis of symmetry (got {obj.surface.kind})")
    problems = []
    for swap in (False, True):
        try:
            return _triangular(system, swap)
        except NotTriangular as err:
            problems.append(str(err))
    raise NotTriangular("; ".join(dict.fromkeys(problems)))


def _triangular(system, swap: bool) -> TriangularForm:
    """Try z = (a, b, ψ, x, y) with (a, b) the object's chart coordinates, or swapped (the
    sphere's latitude chart has its symmetry axis along the second coordinate).

    The entries of G̃ are simplified one at a time, in the order the checks read them, so a
    failing check does not pay for the rows after it; a chart that the numeric test of
    :func:`chart_obstruction` rules out is not simplified at all."""
    x_f, y_f, a_o, b_o, psi = system.states
    u, v = (b_o, a_o) if swap else (a_o, b_o)
    G = system.fields
    rows = [3, 2] if swap else [2, 3]
    order = rows + [4, 0, 1]  # z = (u, v, ψ, x, y) from (x_f, y_f, a_o, b_o, psi)
    z = (u, v, psi, x_f, y_f)
    G_o = G.extract(rows, [0, 1])
    adjugate = sympy.Matrix([[G_o[1, 1], -G_o[0, 1]], [-G_o[1, 0], G_o[0, 0]]])
    obstruction = chart_obstruction(system, (G * adjugate / G_o.det()).extract(order, [0, 1]), z)
    if obstruction is not None:
        raise NotTriangular(obstruction)
    L = adjugate / tidy(G_o.det())
    L = L.applyfunc(tidy)
    P = (G * L).extract(order, [0, 1])
    tidied = {}

    def gt(i, j):
        if (i, j) not in tidied:
            tidied[i, j] = tidy(trigsimp(sympy.cancel(P[i, j])))
        return tidied[i, j]

    if [gt(0, 0), gt(0, 1)] != [1, 0] or [gt(1, 0), gt(1, 1)] != [0, 1]:
        raise NotTriangular("the object coordinates are not the transformed inputs")
    sigma = gt(2, 0)
    if gt(2, 1) != 0 or not _depends_only_on(sigma, (v,), system):
        raise NotTriangular(f"ψ̇ is not σ(v) w_1 (got {gt(2, 0)}, {gt(2, 1)})")
    for row in (3, 4):
        for col in (0, 1):
            if not _depends_only_on(gt(row, col), (v, psi), system):
                raise NotTriangular(f"the {z[row]} row depends on more than (v, ψ): {gt(row, col)}")
    Gt = sympy.Matrix(5, 2, [gt(i, j) for i in range(5) for j in range(2)])
    lam, t = symbol("lam"), symbol("t")
    a = Gt[3:5, 0]
    for entry in a:
        harmonic = entry.subs(psi, 0) * sympy.cos(psi) + entry.subs(psi, sympy.pi / 2) * sympy.sin(psi)
        if sympy.expand(sympy.expand_trig(entry - harmonic)) != 0:
            raise NotTriangular(f"the w_1 part of (ẋ, ẏ) is not a first harmonic in ψ: {entry}")
    delta = sigma * lam * t
    mid = a.subs(psi, psi + delta / 2)
    flow = sympy.Matrix([u + lam * t, v, psi + delta,
                         x_f + lam * t * mid[0] * sympy.sinc(delta / 2),
                         y_f + lam * t * mid[1] * sympy.sinc(delta / 2)])
    return TriangularForm(z, Gt, L, sigma, flow, Gt[3:5, 1], lam, t)
