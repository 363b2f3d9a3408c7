"""The fast spatial dynamics path (gen.dynamics.bodyjac, trigpoly) and the PUMA 560 preset.

References, none taken from the code under test:

- the earlier derivation (``method="expand"``: sympy trees, Christoffel symbols by sympy's
  ``diff``) on three 3-axis arms, to 1e-12;
- a recursive Newton–Euler written here in numpy from the PUMA's standard DH table (the
  Luh–Walker–Paul recursion in link coordinates): M column by column (q̇ = 0, g = 0, q̈ = e_j),
  G (q̇ = q̈ = 0), and the Christoffel C by polarisation of its velocity terms
  h(q̇) = C(q, q̇) q̇ (q̈ = 0, g = 0): c_ijk = ½ (h_k(e_i + e_j) − h_k(e_i) − h_k(e_j));
- finite differences for Ṁ (skew-symmetry of Ṁ − 2C) and for the ring's derivative.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from gen.dynamics import DH, SpatialLink, dh_arm, dynamics_module, poe_arm
from gen.dynamics.bodyjac import STAGES
from gen.dynamics.presets import PUMA560_POSES, puma560
from gen.dynamics.trigpoly import TrigRing
from gen.emit import render_module, write_tree_atomic
from gen.runtime import load_kernels

PUMA_ALPHA = (np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0)


def _evaluator(arm):
    """``f(name, q, qd, p)`` → the arm's sympy matrix ``name`` at numbers (lambdify, numpy)."""
    args = (list(arm.q), list(arm.qd), list(arm.params))
    fns = {name: sympy.lambdify(args, getattr(arm, name), "numpy", cse=True)
           for name in ("M", "C", "G", "fk", "jacobian")}
    return lambda name, q, qd, p: np.array(fns[name](list(q), list(qd), list(p)), dtype=float)


def _random_params(defaults, rng):
    d = np.array(list(defaults.values()), dtype=float)
    return np.where(d == 0, rng.uniform(0, 0.3, d.shape), d * rng.uniform(0.7, 1.3, d.shape))


# ---------------------------------------------------------------- the ring (fast, unit)

def test_trig_ring_normal_form_and_derivative():
    q1, q2 = sympy.symbols("q1 q2", real=True)
    a = sympy.Symbol("a", real=True)
    R = TrigRing((q1, q2), (False, True), (a,), sympy.QQ)
    s, c, x, A = R.sin(0), R.cos(0), R.joint(1), R.from_sympy(a)
    # sin² + cos² − 1 is zero in the normal form; sin³ → sin (1 − cos²)
    assert R.reduce(s ** 2 + c ** 2 - 1) == R.ring.zero
    assert R.reduce(s ** 3) == s - s * c ** 2
    p = R.reduce(A * s ** 3 * c + x ** 2 * s ** 2 - 2 * A * c * x)
    assert all(m[1] <= 1 for m in p.keys())  # degree ≤ 1 in sin q1 (generator 1)
    expr = a * sympy.sin(q1) ** 3 * sympy.cos(q1) + q2 ** 2 * sympy.sin(q1) ** 2 - 2 * a * sympy.cos(q1) * q2
    conv = sympy.lambdify((q1, q2, a), R.to_sympy(p))
    ref = sympy.lambdify((q1, q2, a), expr)
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(10):
        v = rng.uniform(-3, 3, 3)
        assert abs(conv(*v) - ref(*v)) <= 1e-12 * max(1.0, abs(ref(*v)))
        for j, dp in ((0, R.diff_q(p, 0)), (1, R.diff_q(p, 1))):
            e = np.eye(3)[j] * h
            fd = (ref(*(v + e)) - ref(*(v - e))) / (2 * h)
            assert abs(sympy.lambdify((q1, q2, a), R.to_sympy(dp))(*v) - fd) <= 1e-7 * max(1.0, abs(fd))


def test_unknown_method_is_refused_and_the_default_is_the_fast_path():
    with pytest.raises(ValueError, match="method must be one of"):
        dh_arm([DH(a=1.0)], [SpatialLink()], method="simplify")
    times = {}
    dh_arm([DH(a=1.0), DH(a=0.5)], [SpatialLink(), SpatialLink()], times=times)
    assert set(times) == set(STAGES)  # only the fast path reports its stages


# ---------------------------------------------------------------- fast vs expand, 3 axes

def _elbow(method):
    rows = [DH(a=sympy.S(0), alpha=sympy.pi / 2, d=0.5, com=(sympy.S(0), -0.2, 0.05)),
            DH(a=0.7, com=(-0.35, 0.01, sympy.S(0))), DH(a=0.5, offset=0.3, com=(-0.25, sympy.S(0), 0.02))]
    links = [SpatialLink(3.0, (0.05, 0.04, 0.03)), SpatialLink(2.0, (0.01, 0.08, 0.08, 0.001, -0.002, 0.003)),
             SpatialLink(1.0, (0.005, 0.03, 0.03))]
    return dh_arm(rows, links, method=method)


def _scara(method):
    rows = [DH(a=0.5, d=0.4, com=(-0.25, sympy.S(0), sympy.S(0))),
            DH(a=0.4, alpha=sympy.pi, com=(-0.2, sympy.S(0), sympy.S(0))),
            DH(a=sympy.S(0), d=0.1, prismatic=True, com=(sympy.S(0), sympy.S(0), -0.15))]
    links = [SpatialLink(4.0, (0.02, 0.1, 0.1)), SpatialLink(2.0, (0.01, 0.05, 0.05)),
             SpatialLink(0.5, (0.004, 0.004, 0.001))]
    return dh_arm(rows, links, method=method)


def _tilted_poe(method):
    """A POE arm whose last axis is tilted 45° (√2/2 entries: an algebraic coefficient field)."""
    r = sympy.sqrt(2) / 2
    d = sympy.Rational(3, 10)
    # ω = x through (0, 0, −0.8), v = −ω × point; last: ω = (r, 0, r) through (0, 0.3, 0)
    twists = [[0, 0, 0, 0, 0, 1], [0, -0.8, 0, 1, 0, 0], [d * r, 0, -d * r, r, 0, r]]
    frames = []
    for x in (0.1, 0.5, 0.9):
        g = sympy.eye(4)
        g[:3, 3] = sympy.Matrix([0, 0, x])
        frames.append(g)
    links = [SpatialLink(1.5, (0.02, 0.03, 0.04)), SpatialLink(1.0, (0.01, 0.02, 0.02)),
             SpatialLink(0.5, (0.003, 0.004, 0.005))]
    return poe_arm(twists, frames, links, method=method)


@pytest.mark.slow
@pytest.mark.parametrize("build", [_elbow, _scara, _tilted_poe], ids=["elbow", "scara", "tilted_poe"])
def test_fast_path_agrees_with_the_expand_path(build):
    fast, old = build("fast"), build("expand")
    assert list(fast.params) == list(old.params)
    f, g = _evaluator(fast), _evaluator(old)
    rng = np.random.default_rng(11)
    for _ in range(10):
        p = _random_params(fast.params, rng)
        q, qd = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3) * 2
        for name in ("M", "C", "G", "fk", "jacobian"):
            a, b = f(name, q, qd, p), g(name, q, qd, p)
            err = np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))
            assert err <= 1e-12, f"{build.__name__} {name}: {err:.3g}"
    # the same energy and computed-torque law, symbol for symbol in the arguments
    assert fast.torque.free_symbols == old.torque.free_symbols


# ---------------------------------------------------------------- PUMA 560 against a hand RNE

def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def puma_table(P):
    """Numeric DH table and inertial data from named parameters (absent ones are exact zeros)."""
    get = lambda k: P.get(k, 0.0)  # noqa: E731
    rows = []
    for i in range(1, 7):
        rows.append(dict(a=get(f"a{i}"), d=get(f"d{i}"), alpha=PUMA_ALPHA[i - 1],
                         r=np.array([get(f"rcx{i}"), get(f"rcy{i}"), get(f"rcz{i}")]), m=get(f"m{i}"),
                         I=np.diag([get(f"Ixx{i}"), get(f"Iyy{i}"), get(f"Izz{i}")])))
    return rows


def rne(table, q, qd, qdd, g):
    """Joint torques of a revolute standard-DH chain, Newton–Euler in link coordinates.

    Frame i's rotation in frame i−1 is ``Rz(q_i) Rx(α_i)``; its origin is at
    ``p*_i = (a_i, d_i sin α_i, d_i cos α_i)`` from origin i−1 (in frame i). The base
    accelerates upward at ``g`` (so gravity is −g z0). Returns τ (6,).
    """
    n = len(table)
    Rs = [_rot_z(q[i]) @ _rot_x(table[i]["alpha"]) for i in range(n)]
    ps = [np.array([t["a"], t["d"] * np.sin(t["alpha"]), t["d"] * np.cos(t["alpha"])]) for t in table]
    z = np.array([0.0, 0.0, 1.0])
    w, wd, vd = np.zeros(3), np.zeros(3), np.array([0.0, 0.0, g])
    F, N = [], []
    for i, t in enumerate(table):
        RT = Rs[i].T
        wd = RT @ (wd + z * qdd[i] + np.cross(w, z * qd[i]))
        w = RT @ (w + z * qd[i])
        vd = np.cross(wd, ps[i]) + np.cross(w, np.cross(w, ps[i])) + RT @ vd
        ac = np.cross(wd, t["r"]) + np.cross(w, np.cross(w, t["r"])) + vd
        F.append(t["m"] * ac)
        N.append(t["I"] @ wd + np.cross(w, t["I"] @ w))
    f, nm = np.zeros(3), np.zeros(3)
    tau = np.zeros(n)
    for i in range(n - 1, -1, -1):
        Rn = Rs[i + 1] if i + 1 < n else np.eye(3)
        f_next, n_next = Rn @ f, Rn @ nm  # the force/moment link i+1 takes, in frame i
        nm = n_next + np.cross(ps[i], f_next) + np.cross(ps[i] + table[i]["r"], F[i]) + N[i]
        f = f_next + F[i]
        tau[i] = nm @ (Rs[i].T @ z)  # joint axis z_{i−1} in frame i
    return tau


def rne_dynamics(table, q, qd, g):
    """(M, C, G) from :func:`rne` alone: columns, gravity, and C by polarisation."""
    n = len(q)
    zero = np.zeros(n)
    G = rne(table, q, zero, zero, g)
    M = np.column_stack([rne(table, q, zero, e, 0.0) for e in np.eye(n)])
    h = lambda v: rne(table, q, v, zero, 0.0)  # noqa: E731  (C(q, v) v, quadratic in v)
    hi = [h(e) for e in np.eye(n)]
    c = np.zeros((n, n, n))  # c[i, j, k]
    for i in range(n):
        for j in range(n):
            c[i, j] = 0.5 * (h(np.eye(n)[i] + np.eye(n)[j]) - hi[i] - hi[j]) if i != j else hi[i]
    C = np.einsum("ijk,i->kj", c, qd)
    return M, C, G


@pytest.fixture(scope="module")
def puma(tmp_path_factory):
    """(arm, numpy kernels, casadi kernels) of the PUMA 560 preset, fast path."""
    arm = puma560()
    module = dynamics_module("puma560", arm)
    root = tmp_path_factory.mktemp("puma")
    write_tree_atomic(root, {"numpy_kernels.py": render_module(module, "numpy"),
                             "casadi_kernels.py": render_module(module, "casadi")})
    return arm, load_kernels(root), load_kernels(root, "casadi")


def _close(a, b, tol, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    err = np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))
    assert err <= tol, f"{what}: relative error {err:.3g} > {tol:g}"


@pytest.mark.slow
def test_puma_matches_a_hand_written_newton_euler(puma):
    _, k, _ = puma
    rng = np.random.default_rng(12)
    states = [np.array(v) for v in PUMA560_POSES.values()] + [rng.uniform(-np.pi, np.pi, 6) for _ in range(8)]
    for trial, q in enumerate(states):
        p = np.array(list(k.PARAMS.values())) if trial < len(PUMA560_POSES) else _random_params(k.PARAMS, rng)
        P = dict(zip(k.PARAMS, p))
        qd = rng.normal(size=6) * 2
        M, C, G = rne_dynamics(puma_table(P), q, qd, P["g"])
        _close(k.mass_matrix(q, p), M, 1e-10, "M")
        _close(k.coriolis_matrix(q, qd, p), C, 1e-10, "C")
        _close(k.gravity(q, p), G, 1e-10, "G")
        T, _ = k.energy(q, qd, p)
        _close(T, 0.5 * qd @ M @ qd, 1e-10, "T")


@pytest.mark.slow
def test_puma_mass_matrix_spd_and_mdot_minus_2c_skew(puma):
    _, k, _ = puma
    rng = np.random.default_rng(13)
    h = 1e-6
    for _ in range(20):
        p = _random_params(k.PARAMS, rng)
        q, qd = rng.uniform(-np.pi, np.pi, 6), rng.normal(size=6)
        M = k.mass_matrix(q, p)
        assert np.array_equal(M, M.T)
        assert np.min(np.linalg.eigvalsh(M)) > 0
        Mdot = (k.mass_matrix(q + h * qd, p) - k.mass_matrix(q - h * qd, p)) / (2 * h)
        N = Mdot - 2 * k.coriolis_matrix(q, qd, p)
        assert np.max(np.abs(N + N.T)) <= 1e-7 * max(1.0, np.max(np.abs(Mdot)))


@pytest.mark.slow
def test_puma_numpy_and_casadi_kernels_agree(puma):
    _, k, kc = puma
    rng = np.random.default_rng(14)
    for _ in range(5):
        p = _random_params(k.PARAMS, rng)
        q, qd, a, b, c = (rng.uniform(-np.pi, np.pi, 6), *(rng.normal(size=6) for _ in range(4)))
        args = {"mass_matrix": (q,), "coriolis_matrix": (q, qd), "gravity": (q,), "friction": (qd,),
                "forward_kinematics": (q,), "jacobian": (q,), "computed_torque": (q, qd, a, b, c),
                "energy": (q, qd)}
        for name, xs in args.items():
            ref = getattr(k, name)(*xs, p)
            got = np.array(getattr(kc, name)(*xs, p), dtype=float).reshape(ref.shape)
            _close(got, ref, 1e-12, name)


@pytest.mark.slow
def test_puma_tool_pose_matches_the_dh_product(puma):
    """g_st(q) = Π Rz(q_i) Tz(d_i) Tx(a_i) Rx(α_i), by hand."""
    _, k, _ = puma
    rng = np.random.default_rng(15)
    p = _random_params(k.PARAMS, rng)
    table = puma_table(dict(zip(k.PARAMS, p)))
    for q in rng.uniform(-np.pi, np.pi, (5, 6)):
        T = np.eye(4)
        for qi, t in zip(q, table):
            A = np.eye(4)
            A[:3, :3] = _rot_z(qi) @ _rot_x(t["alpha"])
            A[:3, 3] = [t["a"] * np.cos(qi), t["a"] * np.sin(qi), t["d"]]
            T = T @ A
        _close(k.forward_kinematics(q, p), T, 1e-12, "tool pose")


@pytest.mark.slow
def test_puma_with_every_length_a_parameter_matches_newton_euler(tmp_path):
    """``symbolic_zeros=True``: the zero DH lengths and COM coordinates become parameters;
    with non-zero values for them the hand RNE (same table code) must still agree."""
    arm = puma560(symbolic_zeros=True)
    write_tree_atomic(tmp_path, {"numpy_kernels.py": render_module(dynamics_module("puma_all", arm), "numpy")})
    k = load_kernels(tmp_path)
    assert {"a1", "d2", "rcx1", "a6", "d6"} <= set(k.PARAMS)
    rng = np.random.default_rng(16)
    for _ in range(5):
        p = _random_params(k.PARAMS, rng)  # the zero lengths and offsets drawn from U(0, 0.3)
        P = dict(zip(k.PARAMS, p))
        q, qd = rng.uniform(-np.pi, np.pi, 6), rng.normal(size=6) * 2
        M, C, G = rne_dynamics(puma_table(P), q, qd, P["g"])
        _close(k.mass_matrix(q, p), M, 1e-10, "M")
        _close(k.coriolis_matrix(q, qd, p), C, 1e-10, "C")
        _close(k.gravity(q, p), G, 1e-10, "G")
