"""Lagrangian dynamics shared by the planar and spatial arms (docs/theory.md §11).

Everything here works on sympy matrices and never calls a global ``simplify``: the
Christoffel symbols are formed from ``∂M/∂q`` directly, and only small entries
(``count_ops <= SMALL_OPS``) are simplified, by :func:`small_trigsimp`.

Conventions (both arms): joint coordinates ``q = (q1, …, qn)``, velocities
``qd = (qd1, …, qdn)``; the equations of motion are

    M(q) q̈ + C(q, q̇) q̇ + G(q) + Γ(q̇) = τ,

``M`` symmetric positive definite (n, n), ``C`` (n, n) from the Christoffel symbols of the
first kind, ``C[k, j] = Σ_i ½ (∂M[k,j]/∂q_i + ∂M[k,i]/∂q_j − ∂M[i,j]/∂q_k) q̇_i``, so that
``Ṁ − 2C`` is skew-symmetric; ``G = ∂V/∂q`` (n,), ``Γ = b q̇ + f_c tanh(q̇/ε)`` (n,).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy
from sympy.simplify.fu import TR10i

from ..symbols import symbol

SMALL_OPS = 60  # entries up to this many operations are simplified; larger ones are left as they are
TRIGSIMP_OPS = 20  # ... and those still this small after the cheap rules go through trigsimp


def _pythagoras(power):
    """``sin(a)**k`` → ``sin(a)**(k mod 2) (1 − cos(a)²)**(k div 2)``: one canonical form, so
    ``sin² + cos²`` cancels on expansion."""
    arg, k = power.base.args[0], int(power.exp)
    return sympy.sin(arg) ** (k % 2) * (1 - sympy.cos(arg) ** 2) ** (k // 2)


def small_trigsimp(expr: sympy.Expr, max_ops: int = SMALL_OPS) -> sympy.Expr:
    """A cheap, deterministic trigonometric simplification of small expressions.

    When ``expand(expr)`` has at most ``max_ops`` operations (``max_ops <= 0``: never):
    rewrite even powers of sines by Pythagoras, expand, contract angle sums with
    ``fu.TR10i`` (``cos a cos b − sin a sin b → cos(a + b)``), and pass results of at most
    ``TRIGSIMP_OPS`` operations through ``trigsimp``. The smallest form found is returned;
    larger expressions come back unchanged.
    """
    if max_ops <= 0:
        return expr
    expanded = sympy.expand(expr)
    if sympy.count_ops(expanded) > max_ops:
        return expr
    best = expanded
    if best.has(sympy.sin, sympy.cos):
        best = sympy.expand(best.replace(
            lambda e: e.is_Pow and isinstance(e.base, sympy.sin) and e.exp.is_Integer and e.exp >= 2,
            _pythagoras))
        best = TR10i(best)
        if sympy.count_ops(best) <= TRIGSIMP_OPS:
            simpler = sympy.trigsimp(best)
            best = simpler if sympy.count_ops(simpler) <= sympy.count_ops(best) else best
    return best if sympy.count_ops(best) <= sympy.count_ops(expanded) else expanded


def simplify_entries(matrix: sympy.Matrix, max_ops: int = SMALL_OPS) -> sympy.Matrix:
    return matrix.applyfunc(lambda e: small_trigsimp(e, max_ops))


def mass_matrix_from_kinetic(T: sympy.Expr, qd) -> sympy.Matrix:
    """``M[i, j] = ∂²T/∂q̇_i∂q̇_j`` for a kinetic energy quadratic in ``qd``; shape (n, n)."""
    n = len(qd)
    M = sympy.zeros(n, n)
    for i in range(n):
        dTi = sympy.diff(T, qd[i])
        for j in range(i, n):
            M[i, j] = M[j, i] = sympy.expand(sympy.diff(dTi, qd[j]))
    return M


def christoffel_matrix(M: sympy.Matrix, q, qd, max_ops: int = SMALL_OPS) -> sympy.Matrix:
    """Coriolis/centrifugal matrix ``C(q, q̇)`` (n, n) from the Christoffel symbols of the first kind.

    ``C[k, j] = Σ_i c_ijk q̇_i`` with ``c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)``;
    with this choice ``Ṁ − 2C`` is skew-symmetric.
    """
    n = len(q)
    dM = [M.diff(qi) for qi in q]  # dM[i][a, b] = ∂M_ab/∂q_i
    C = sympy.zeros(n, n)
    for k in range(n):
        for j in range(n):
            total = 0
            for i in range(n):
                c = (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) / 2
                if c != 0:
                    total += small_trigsimp(c, max_ops) * qd[i]
            C[k, j] = total
    return C


def gravity_from_potential(V: sympy.Expr, q, max_ops: int = SMALL_OPS) -> sympy.Matrix:
    """``G(q) = ∂V/∂q``, a column (n, 1)."""
    return sympy.Matrix([small_trigsimp(sympy.diff(V, qi), max_ops) for qi in q])


def friction_vector(qd, viscous, coulomb=None, eps=None) -> sympy.Matrix:
    """``Γ_i = b_i q̇_i (+ f_c,i tanh(q̇_i / ε))``, a column (n, 1)."""
    entries = []
    for i, v in enumerate(qd):
        e = viscous[i] * v
        if coulomb is not None:
            e += coulomb[i] * sympy.tanh(v / eps)
        entries.append(e)
    return sympy.Matrix(entries)


def computed_torque_law(M, C, G, F, q, qd, q_d, qd_d, qdd_d, kp, kd) -> sympy.Matrix:
    """``τ = M (q̈_d + K_d (q̇_d − q̇) + K_p (q_d − q)) + C q̇ + G + Γ`` with diagonal gains; (n, 1)."""
    n = len(q)
    a = [qdd_d[i] + kd[i] * (qd_d[i] - qd[i]) + kp[i] * (q_d[i] - q[i]) for i in range(n)]
    # One Add per row (the same expression as M a + C q̇ + G + Γ): sympy's matrix product
    # spends seconds on assumption queries about large entries.
    return sympy.Matrix([sympy.Add(*[M[i, j] * a[j] for j in range(n)], *[C[i, j] * qd[j] for j in range(n)],
                                   G[i], F[i]) for i in range(n)])


def joint_symbols(n: int):
    """``(q, qd, q_d, qd_d, qdd_d)``: tuples of n real symbols ``q1…``, ``qd1…``, ``q_d1…``,
    ``qd_d1…`` and ``qdd_d1…`` (joint positions, velocities; desired positions, velocities,
    accelerations)."""
    def names(prefix):
        return tuple(symbol(f"{prefix}{i + 1}") for i in range(n))
    return names("q"), names("qd"), names("q_d"), names("qd_d"), names("qdd_d")


class Parameters:
    """Ordered parameter symbols with defaults, built while an arm is assembled.

    ``value(name, v)``: a Python number becomes a parameter symbol ``name`` with default
    ``float(v)`` (inlined as ``v`` when ``numeric``); a sympy expression without free
    symbols is inlined as given (a fixed constant, not a parameter).
    """

    def __init__(self, numeric: bool = False):
        self.numeric = numeric
        self.defaults: dict[sympy.Symbol, float] = {}

    def value(self, name: str, v):
        if isinstance(v, sympy.Basic):
            if v.free_symbols:
                raise ValueError(f"{name}: a fixed value must be a number, got {v} "
                                 "(give a Python number to make it a parameter)")
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise TypeError(f"{name}: expected a number or a constant sympy expression, got {v!r}")
        if self.numeric:
            return sympy.Integer(v) if isinstance(v, int) else sympy.Float(v, 17)
        s = symbol(name)
        if s in self.defaults:
            raise ValueError(f"parameter {name} defined twice")
        self.defaults[s] = float(v)
        return s


def _as_list(value, n, what):
    if isinstance(value, (int, float, sympy.Basic)) and not isinstance(value, bool):
        return [value] * n
    value = list(value)
    if len(value) != n:
        raise ValueError(f"{what}: expected {n} values, got {len(value)}")
    return value


def gain_parameters(params: Parameters, n: int, kp, kd):
    """Diagonal gains ``kp1…kpn``, ``kd1…kdn`` as parameters (scalars apply to every joint)."""
    kp = [params.value(f"kp{i + 1}", v) for i, v in enumerate(_as_list(kp, n, "kp"))]
    kd = [params.value(f"kd{i + 1}", v) for i, v in enumerate(_as_list(kd, n, "kd"))]
    return tuple(kp), tuple(kd)


@dataclass(frozen=True)
class ArmDynamics:
    """A fully actuated serial arm's symbolic model; what :func:`gen.dynamics.kernels.dynamics_module` emits.

    Symbols: ``q``, ``qd`` (joint positions, velocities), ``q_d``, ``qd_d``, ``qdd_d`` (desired
    ones), each a tuple of n in joint order 1…n; ``params`` maps every parameter symbol the
    expressions use to its default, in the order of the generated ``p`` vector.

    Matrices: ``M`` (n, n), ``C`` (n, n), ``G`` (n, 1), ``friction`` (n, 1), ``potential``
    (scalar V with ``G = ∂V/∂q``), ``kinetic`` (scalar T = ½ q̇ᵀ M q̇), ``fk`` and
    ``jacobian`` (shapes ``fk_shape``/``jacobian_shape``, meanings in ``fk_doc``/
    ``jacobian_doc``), ``torque`` (n, 1): the computed-torque law.
    """

    name: str
    n: int
    q: tuple
    qd: tuple
    q_d: tuple
    qd_d: tuple
    qdd_d: tuple
    params: dict
    M: sympy.Matrix
    C: sympy.Matrix
    G: sympy.Matrix
    friction: sympy.Matrix
    potential: sympy.Expr
    fk: sympy.Matrix
    fk_shape: tuple
    fk_doc: str
    jacobian: sympy.Matrix
    jacobian_shape: tuple
    jacobian_doc: str
    torque: sympy.Matrix
    kp: tuple
    kd: tuple
    description: str = ""

    @property
    def kinetic(self) -> sympy.Expr:
        n, v = self.n, self.qd  # a plain sum: the matrix product queries assumptions of large entries
        return sympy.Add(*[sympy.Add(*[v[i] * self.M[i, j] for i in range(n)]) * v[j] for j in range(n)]) / 2

    def param_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.params)


def assemble(name, n, q, qd, q_d, qd_d, qdd_d, params: Parameters, M, V, friction,
             fk, fk_shape, fk_doc, jacobian, jacobian_shape, jacobian_doc, kp, kd,
             description="", trig_ops: int = SMALL_OPS, C=None, G=None) -> ArmDynamics:
    """Christoffel ``C``, ``G = ∂V/∂q`` (unless given) and the computed-torque law from ``M``,
    ``V``, ``Γ``; terms of at most ``trig_ops`` operations are trigsimp'ed (0: none)."""
    C = christoffel_matrix(M, q, qd, trig_ops) if C is None else C
    G = gravity_from_potential(V, q, trig_ops) if G is None else G
    torque = computed_torque_law(M, C, G, friction, q, qd, q_d, qd_d, qdd_d, kp, kd)
    return ArmDynamics(name, n, q, qd, q_d, qd_d, qdd_d, dict(params.defaults), M, C, G, friction,
                       V, fk, fk_shape, fk_doc, jacobian, jacobian_shape, jacobian_doc, torque,
                       kp, kd, description)
