"""gen.dynamics.newton_euler against the arms' Lagrangian models: the recursion's torques equal
``M q̈ + C q̇ + G + Γ`` of :func:`gen.dynamics.dh_arm` (M, C, G from the body Jacobians and
the Christoffel symbols, a derivation that shares nothing with the recursion) at random states
and parameters; a payload held by the last link equals the same arm with that link's mass
properties augmented by the parallel-axis theorem (worked out here in numpy)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from gen.dynamics import DH, SpatialLink, dh_arm
from gen.dynamics.newton_euler import Body, dh_newton_euler_arm, inverse_dynamics
from gen.dynamics.presets import puma560, puma560_rows
from gen.symbols import symbol


def _lagrange(arm):
    """numpy function (q, qd, qdd, p) → M q̈ + C q̇ + G + Γ of the arm's symbolic model."""
    qdd = sympy.symbols("qdd1:%d" % (arm.n + 1), real=True)
    tau = arm.M * sympy.Matrix(qdd) + arm.C * sympy.Matrix(arm.qd) + arm.G + arm.friction
    f = sympy.lambdify([arm.q, arm.qd, qdd, list(arm.params)], list(tau), "numpy")
    return lambda q, qd, qdd_, p: np.array(f(q, qd, qdd_, p), dtype=float)


def _rne(arm, rows, payload=(), define=None):
    ne = dh_newton_euler_arm(rows, arm)
    n = arm.n
    q = [symbol(f"x{i}") for i in range(n)]
    qd = [symbol(f"xd{i}") for i in range(n)]
    qdd = [symbol(f"xdd{i}") for i in range(n)]
    defs = []

    def record(name, expr):
        s = symbol(name)
        defs.append((s, expr))
        return s

    tau = inverse_dynamics(ne, q, qd, qdd, payload=payload, define=record if define else None)
    known = set(q) | set(qd) | set(qdd) | set(arm.params) | {s for s, _ in defs}
    extra = sorted({s for t in tau for s in t.free_symbols} - known, key=lambda s: s.name)
    assert not extra, extra
    # the definitions evaluated in order (each a function of the arguments and the earlier ones)
    args = [*q, *qd, *qdd, *arm.params, *[s for s, _ in defs]]
    steps = [sympy.lambdify(args, e, "numpy") for _, e in defs]
    out = sympy.lambdify(args, tau, "numpy")

    def evaluate(q_, qd_, qdd_, p):
        values = [*q_, *qd_, *qdd_, *p] + [0.0] * len(defs)
        base = 3 * n + len(p)
        for k, f in enumerate(steps):
            values[base + k] = f(*values)
        return np.array(out(*values), dtype=float)

    return evaluate, defs


@pytest.fixture(scope="module")
def puma():
    return puma560(), puma560_rows()[0]


def _states(rng, n, count):
    return [(rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n), rng.uniform(-10, 10, n)) for _ in range(count)]


def test_puma_torques_equal_the_lagrangian_model(puma):
    arm, rows = puma
    lag = _lagrange(arm)
    rne, _ = _rne(arm, rows, define=True)
    rng = np.random.default_rng(1)
    p0 = np.array(list(arm.params.values()))
    for k, (q, qd, qdd) in enumerate(_states(rng, 6, 20)):
        # default parameters, then every parameter perturbed (friction b_i and link 1's mass too)
        p = p0 if k % 2 == 0 else p0 * rng.uniform(0.5, 1.5, p0.size) + rng.uniform(0, 0.1, p0.size)
        want, got = lag(q, qd, qdd, p), rne(q, qd, qdd, p)
        assert np.max(np.abs(got - want)) <= 1e-12 * (1 + np.max(np.abs(want))), (k, got, want)


def test_definition_form_is_small(puma):
    arm, rows = puma
    _, defs = _rne(arm, rows, define=True)
    assert defs and len({s for s, _ in defs}) == len(defs)
    # a few dozen operations per definition, a few thousand in all (the expanded C alone has ~36 000)
    ops = [sympy.count_ops(e) for _, e in defs]
    assert max(ops) < 60 and sum(ops) < 3000, (max(ops), sum(ops))


def test_general_dh_arm_with_offsets_products_of_inertia_and_coulomb_friction():
    rows = [DH(a=0.1, alpha=sympy.pi / 2, d=0.3, offset=sympy.pi / 2, com=(0.01, -0.02, 0.03)),
            DH(a=0.4, alpha=0, d=0.05, offset=0, com=(-0.2, 0.01, 0.02)),
            DH(a=0.05, alpha=-sympy.pi / 2, d=0.1, offset=-sympy.pi / 2, com=(0.02, 0.03, -0.01)),
            DH(a=0.0, alpha=sympy.pi / 2, d=0.25, offset=0, com=(0.0, 0.01, 0.04))]
    links = [SpatialLink(1.5, (0.02, 0.03, 0.04, 0.001, -0.002, 0.003), viscous=0.1, coulomb=0.2),
             SpatialLink(3.0, (0.05, 0.2, 0.21, -0.01, 0.004, 0.002), viscous=0.2, coulomb=0.1),
             SpatialLink(1.0, (0.01, 0.02, 0.015), viscous=0.05, coulomb=0.3),
             SpatialLink(0.5, (0.003, 0.004, 0.002, 0.0005, 0.0, -0.0004), viscous=0.0, coulomb=0.05)]
    arm = dh_arm(rows, links, coulomb=True)
    lag = _lagrange(arm)
    rne, _ = _rne(arm, rows, define=True)
    rng = np.random.default_rng(3)
    p = np.array(list(arm.params.values()))
    for q, qd, qdd in _states(rng, 4, 10):
        want = lag(q, qd, qdd, p)
        assert np.max(np.abs(rne(q, qd, qdd, p) - want)) <= 1e-12 * (1 + np.max(np.abs(want)))


def test_payload_equals_the_augmented_last_link():
    # a 3-joint arm whose last link carries a bar (mass m_b, inertia diag(I_t, I_t, I_a) about its
    # centre at (0, 0, h) in the last frame): the same as the arm whose last link has the combined
    # mass, COM and inertia (parallel-axis theorem, computed here)
    rows = [DH(a=0.0, alpha=sympy.pi / 2, d=0.5, com=(0.0, 0.02, -0.1)),
            DH(a=0.4, alpha=0, d=0.0, com=(-0.2, 0.0, 0.03)),
            DH(a=0.3, alpha=-sympy.pi / 2, d=0.1, com=(-0.1, 0.01, 0.02))]
    m3, c3, I3 = 2.0, np.array([-0.1, 0.01, 0.02]), np.diag([0.01, 0.03, 0.025])
    mb, h, It, Ia = 0.4, 0.15, 0.002, 0.0003
    links = [SpatialLink(5.0, (0.1, 0.1, 0.05)), SpatialLink(4.0, (0.02, 0.2, 0.2)),
             SpatialLink(m3, tuple(np.diag(I3)))]
    arm = dh_arm(rows, links)
    bar = Body(sympy.Float(mb), (0, 0, sympy.Float(h)), sympy.diag(It, It, Ia))
    rne, _ = _rne(arm, rows, payload=(bar,), define=True)

    cb = np.array([0.0, 0.0, h])
    m = m3 + mb
    c = (m3 * c3 + mb * cb) / m

    def shifted(I, mass, r):  # inertia about a point displaced by r from the COM
        return I + mass * (r @ r * np.eye(3) - np.outer(r, r))

    I = shifted(I3, m3, c3 - c) + shifted(np.diag([It, It, Ia]), mb, cb - c)
    rows_aug = rows[:2] + [DH(a=0.3, alpha=-sympy.pi / 2, d=0.1, com=tuple(float(x) for x in c))]
    links_aug = links[:2] + [SpatialLink(m, (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))]
    aug = dh_arm(rows_aug, links_aug)
    lag = _lagrange(aug)
    rng = np.random.default_rng(4)
    p, p_aug = np.array(list(arm.params.values())), np.array(list(aug.params.values()))
    for q, qd, qdd in _states(rng, 3, 10):
        want = lag(q, qd, qdd, p_aug)
        assert np.max(np.abs(rne(q, qd, qdd, p) - want)) <= 1e-12 * (1 + np.max(np.abs(want)))


def test_refused_arms():
    arm = dh_arm([DH(a=0.3, d=0.1), DH(a=0.2)], [SpatialLink(1.0), SpatialLink(1.0)], numeric=True)
    with pytest.raises(ValueError, match="the arm has no parameter"):
        dh_newton_euler_arm([DH(a=0.3, d=0.1), DH(a=0.2)], arm)
    arm = dh_arm([DH(a=0.3), DH(a=0.2)], [SpatialLink(1.0), SpatialLink(1.0)])
    with pytest.raises(ValueError, match="3 DH rows for a 2-joint arm"):
        dh_newton_euler_arm([DH(a=0.3), DH(a=0.2), DH(a=0.1)], arm)
    with pytest.raises(ValueError, match="revolute joints only"):
        dh_newton_euler_arm([DH(a=0.3), DH(a=0.2, prismatic=True)], arm)
