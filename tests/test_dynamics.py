"""Arm dynamics (THEORY §11, seed 004 §3, §5): generated kernels against independent references.

References are written here by hand, never taken from gen.dynamics: Spong's closed form of
the two-link planar arm; hand-written planar and DH chains (numpy, SE(2)/SE(3) products)
for forward kinematics, finite-difference Jacobians and energies; Lagrange's equations
by finite differences of the generated mass matrix; the linear error dynamics
``ë + K_d ė + K_p e = 0`` (matrix exponential) for the computed-torque law.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import sympy
from scipy.integrate import solve_ivp

from gen.dynamics import DH, KERNEL_NAMES, Link, SpatialLink, dh_arm, dynamics_module, planar_arm, poe_arm
from gen.emit import render_module, write_tree_atomic
from gen.runtime import load_kernels

RTOL = 1e-12

# Planar 3-R arm with Coulomb friction (defaults deliberately not uniform).
PLANAR3_LINKS = [Link(1.0, 2.0, 0.45, 0.20, 0.3, 0.2), Link(0.8, 1.5, 0.35, 0.10, 0.2, 0.1),
                 Link(0.6, 1.0, 0.30, 0.05, 0.1, 0.05)]
# Anthropomorphic (elbow) arm: base yaw, shoulder and elbow pitch; COMs in the distal DH frames.
ELBOW_ROWS = [DH(a=sympy.S(0), alpha=sympy.pi / 2, d=0.5, com=(sympy.S(0), -0.2, sympy.S(0))),
              DH(a=0.7, com=(-0.35, sympy.S(0), sympy.S(0))),
              DH(a=0.5, com=(-0.25, sympy.S(0), sympy.S(0)))]
ELBOW_LINKS = [SpatialLink(3.0, (0.05, 0.04, 0.03), 0.1), SpatialLink(2.0, (0.01, 0.08, 0.08), 0.1),
               SpatialLink(1.0, (0.005, 0.03, 0.03), 0.1)]
# SCARA (R R P): parallel vertical axes, then a prismatic joint along −z.
SCARA_ROWS = [DH(a=0.5, d=0.4, com=(-0.25, sympy.S(0), sympy.S(0))),
              DH(a=0.4, alpha=sympy.pi, com=(-0.2, sympy.S(0), sympy.S(0))),
              DH(a=sympy.S(0), d=0.1, prismatic=True, com=(sympy.S(0), sympy.S(0), -0.15))]
SCARA_LINKS = [SpatialLink(4.0, (0.02, 0.1, 0.1)), SpatialLink(2.0, (0.01, 0.05, 0.05)),
               SpatialLink(0.5, (0.004, 0.004, 0.001))]
# The planar 3-R geometry as a spatial POE arm (gravity along −y).
POE_L, POE_C = (1.0, 0.8, 0.6), (0.45, 0.35, 0.30)


def _translation(p):
    g = sympy.eye(4)
    g[:3, 3] = sympy.Matrix(p)
    return g


def _poe_planar():
    twists, frames, x = [], [], 0.0
    for length, com in zip(POE_L, POE_C):
        twists.append([0, -x, 0, 0, 0, 1])  # ω = z through (x, 0, 0): v = −ω × r
        frames.append(_translation([x + com, 0, 0]))
        x += length
    links = [SpatialLink(lk.mass, (0.01, 0.02, lk.inertia)) for lk in PLANAR3_LINKS]
    return poe_arm(twists, frames, links, tool=_translation([x, 0, 0]), up=(0, 1, 0))


ARMS = {
    "planar2": lambda: planar_arm([Link(1.1, 2.0, 0.5, 0.15), Link(0.9, 1.2, 0.4, 0.08)], kp=(49.0, 100.0),
                                  kd=(7.0, 20.0)),
    "planar3": lambda: planar_arm(PLANAR3_LINKS, coulomb=True, kp=(100.0, 64.0, 36.0), kd=(20.0, 10.0, 12.0)),
    "elbow": lambda: dh_arm(ELBOW_ROWS, ELBOW_LINKS),
    "scara": lambda: dh_arm(SCARA_ROWS, SCARA_LINKS),
    "poe_planar3": _poe_planar,
}


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """{name: (arm, numpy module, casadi module)} for every arm of ARMS, rendered and imported."""
    root = tmp_path_factory.mktemp("dynamics")
    out = {}
    for name, build in ARMS.items():
        arm = build()
        module = dynamics_module(f"arm_{name}", arm)
        files = {"numpy_kernels.py": render_module(module, "numpy"),
                 "casadi_kernels.py": render_module(module, "casadi")}
        write_tree_atomic(root / name, files)
        out[name] = (arm, load_kernels(root / name), load_kernels(root / name, "casadi"))
    return out


def kernels(generated, name):
    return generated[name][1]


def random_params(k, rng):
    """Defaults scaled by U(0.7, 1.3); zero defaults become U(0, 0.3)."""
    d = np.array(list(k.PARAMS.values()))
    return np.where(d == 0, rng.uniform(0, 0.3, d.shape), d * rng.uniform(0.7, 1.3, d.shape))


def named(k, p):
    return dict(zip(k.PARAMS, p))


def close(a, b, tol, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, f"{what}: shape {a.shape} vs {b.shape}"
    err = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b)))
    assert err <= tol, f"{what}: max relative error {err:.3g} > {tol:g}"
    return err


# ---------------------------------------------------------------- hand-written references

def planar_chain(q, lengths):
    """End-effector (x, y, φ) of a planar chain by SE(2) products Rot(q_i) Trans(l_i, 0)."""
    T = np.eye(3)
    for qi, li in zip(q, lengths):
        c, s = np.cos(qi), np.sin(qi)
        T = T @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([[1, 0, li], [0, 1, 0], [0, 0, 1]])
    return np.array([T[0, 2], T[1, 2], np.sum(q)])


def planar_energy(q, qd, P, n):
    """(T, V) of a planar n-R arm from COM velocities written out link by link (gravity −y)."""
    T = V = 0.0
    px = py = vx = vy = 0.0
    th = w = 0.0
    for i in range(1, n + 1):
        th += q[i - 1]
        w += qd[i - 1]
        l, m, c, inertia = P[f"l{i}"], P[f"m{i}"], P[f"c{i}"], P[f"I{i}"]
        cy = py + c * np.sin(th)
        cvx, cvy = vx - c * w * np.sin(th), vy + c * w * np.cos(th)
        T += 0.5 * m * (cvx ** 2 + cvy ** 2) + 0.5 * inertia * w ** 2
        V += m * P["g"] * cy
        px, py = px + l * np.cos(th), py + l * np.sin(th)
        vx, vy = vx - l * w * np.sin(th), vy + l * w * np.cos(th)
    return T, V


def spong_two_link(q, qd, P):
    """Spong, Hutchinson & Vidyasagar, two-link planar arm: M, C, G (lc_i = c_i)."""
    m1, m2, l1, lc1, lc2, I1, I2, g = (P[k] for k in ("m1", "m2", "l1", "c1", "c2", "I1", "I2", "g"))
    c2 = np.cos(q[1])
    M = np.array([[m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * c2) + I1 + I2,
                   m2 * (lc2 ** 2 + l1 * lc2 * c2) + I2],
                  [m2 * (lc2 ** 2 + l1 * lc2 * c2) + I2, m2 * lc2 ** 2 + I2]])
    h = -m2 * l1 * lc2 * np.sin(q[1])
    C = np.array([[h * qd[1], h * qd[1] + h * qd[0]], [-h * qd[0], 0.0]])
    G = np.array([(m1 * lc1 + m2 * l1) * g * np.cos(q[0]) + m2 * lc2 * g * np.cos(q[0] + q[1]),
                  m2 * lc2 * g * np.cos(q[0] + q[1])])
    return M, C, G


def dh_matrix(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1.0]])


def dh_frames(q, rows, P):
    """Frames 1…n of a standard-DH chain, numerically; rows as in the test constants."""
    T, frames = np.eye(4), []
    for i, (row, qi) in enumerate(zip(rows, q), start=1):
        a = P.get(f"a{i}", float(row.a))
        d = P.get(f"d{i}", float(row.d))
        theta = float(row.offset) + (0.0 if row.prismatic else qi)
        d = d + (qi if row.prismatic else 0.0)
        T = T @ dh_matrix(theta, d, a, float(row.alpha))
        frames.append(T)
    return frames


def dh_coms(q, rows, P):
    """(positions (n, 3), rotations (n, 3, 3)) of the link COM frames."""
    pos, rot = [], []
    for i, (T, row) in enumerate(zip(dh_frames(q, rows, P), rows), start=1):
        r = np.array([P.get(f"rc{ax}{i}", float(v)) for ax, v in zip("xyz", row.com)])
        pos.append(T[:3, :3] @ r + T[:3, 3])
        rot.append(T[:3, :3])
    return np.array(pos), np.array(rot)


def vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def dh_reference_dynamics(q, rows, links, P, up=(0, 0, 1), h=1e-6):
    """M and G of a DH arm from finite-difference link Jacobians (Jv = ∂p_c/∂q, Jω from Ṙ Rᵀ)."""
    n = len(q)
    _, R = dh_coms(q, rows, P)
    Jv, Jw = np.zeros((n, 3, n)), np.zeros((n, 3, n))
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = h
        pp, Rp = dh_coms(q + dq, rows, P)
        pm, Rm = dh_coms(q - dq, rows, P)
        Jv[:, :, j] = (pp - pm) / (2 * h)
        for i in range(n):
            Jw[i, :, j] = vee((Rp[i] - Rm[i]) / (2 * h) @ R[i].T)
    M = np.zeros((n, n))
    for i in range(n):
        m = P[f"m{i + 1}"]
        inertia = np.diag([P[f"Ixx{i + 1}"], P[f"Iyy{i + 1}"], P[f"Izz{i + 1}"]])
        M += m * Jv[i].T @ Jv[i] + Jw[i].T @ R[i] @ inertia @ R[i].T @ Jw[i]

    def V(qq):
        pos, _ = dh_coms(qq, rows, P)
        return sum(P[f"m{i + 1}"] * P["g"] * np.dot(up, pos[i]) for i in range(n))

    G = np.array([(V(q + h * e) - V(q - h * e)) / (2 * h) for e in np.eye(n)])
    return M, G


# ---------------------------------------------------------------- tests

def test_kernels_and_argument_names(generated):
    arm, k, kc = generated["planar3"]
    assert tuple(k.KERNELS) == KERNEL_NAMES == tuple(kc.KERNELS)
    assert k.STATE == ("q1", "q2", "q3", "qd1", "qd2", "qd3") and k.INPUTS == ("tau1", "tau2", "tau3")
    assert list(k.PARAMS)[:6] == ["l1", "m1", "c1", "I1", "b1", "fc1"]
    assert list(k.PARAMS)[-8:] == ["g", "eps_c", "kp1", "kp2", "kp3", "kd1", "kd2", "kd3"]
    q = np.zeros((4, 5, 3))
    shapes = {"mass_matrix": (q,), "coriolis_matrix": (q, q), "gravity": (q,), "friction": (q,),
              "forward_kinematics": (q,), "jacobian": (q,), "computed_torque": (q,) * 5, "energy": (q, q)}
    expected = {"mass_matrix": (3, 3), "coriolis_matrix": (3, 3), "gravity": (3,), "friction": (3,),
                "forward_kinematics": (3,), "jacobian": (3, 3), "computed_torque": (3,), "energy": (2,)}
    for name, args in shapes.items():
        assert getattr(k, name)(*args).shape == (4, 5) + expected[name], name
    _, ke, _ = generated["elbow"]
    assert ke.forward_kinematics(q).shape == (4, 5, 4, 4) and ke.jacobian(q).shape == (4, 5, 6, 3)


@pytest.mark.parametrize("name", ["planar2", "planar3", "elbow", "scara", "poe_planar3"])
def test_mass_matrix_symmetric_positive_definite(generated, name):
    _, k, _ = generated[name]
    rng = np.random.default_rng(1)
    n = len(k.INPUTS)
    q = rng.uniform(-np.pi, np.pi, (200, n))
    p = random_params(k, rng)
    M = k.mass_matrix(q, p)
    assert np.max(np.abs(M - np.swapaxes(M, -1, -2))) <= 1e-14 * np.max(np.abs(M))
    assert np.min(np.linalg.eigvalsh(M)) > 0


@pytest.mark.parametrize("name", ["planar3", "elbow", "scara", "poe_planar3"])
def test_mdot_minus_2c_is_skew_and_c_is_lagranges_velocity_term(generated, name):
    """Ṁ (central differences of mass_matrix along q̇) − 2C is skew; and C q̇ equals
    Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, the velocity terms of Lagrange's equations for T = ½ q̇ᵀ M q̇."""
    _, k, _ = generated[name]
    rng = np.random.default_rng(2)
    n = len(k.INPUTS)
    p = random_params(k, rng)
    h = 1e-6
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n)
        Mdot = (k.mass_matrix(q + h * qd, p) - k.mass_matrix(q - h * qd, p)) / (2 * h)
        C = k.coriolis_matrix(q, qd, p)
        N = Mdot - 2 * C
        scale = max(1.0, np.max(np.abs(Mdot)))
        assert np.max(np.abs(N + N.T)) <= 1e-7 * scale
        dT = np.array([(qd @ k.mass_matrix(q + h * e, p) @ qd - qd @ k.mass_matrix(q - h * e, p) @ qd) / (2 * h)
                       for e in np.eye(n)])
        assert np.max(np.abs(C @ qd - (Mdot @ qd - 0.5 * dT))) <= 1e-7 * scale


def test_two_link_matches_spong_closed_form(generated):
    _, k, _ = generated["planar2"]
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = random_params(k, rng)
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.normal(size=2) * 3
        M, C, G = spong_two_link(q, qd, named(k, p))
        close(k.mass_matrix(q, p), M, 1e-13, "M")
        close(k.coriolis_matrix(q, qd, p), C, 1e-13, "C")
        close(k.gravity(q, p), G, 1e-13, "G")


def test_planar_forward_kinematics_and_jacobian_match_a_hand_chain(generated):
    _, k, _ = generated["planar3"]
    rng = np.random.default_rng(4)
    p = random_params(k, rng)
    lengths = [named(k, p)[f"l{i}"] for i in (1, 2, 3)]
    q = rng.uniform(-np.pi, np.pi, (30, 3))
    close(k.forward_kinematics(q, p), np.array([planar_chain(qi, lengths) for qi in q]), 1e-13, "fk")
    h = 1e-6
    J = k.jacobian(q, p)
    for qi, Ji in zip(q, J):
        fd = np.array([(planar_chain(qi + h * e, lengths) - planar_chain(qi - h * e, lengths)) / (2 * h)
                       for e in np.eye(3)]).T
        assert np.max(np.abs(Ji - fd)) <= 1e-8


def test_planar_friction_and_energy_kernels(generated):
    _, k, _ = generated["planar3"]
    rng = np.random.default_rng(5)
    p = random_params(k, rng)
    P = named(k, p)
    qd = rng.normal(size=(10, 3))
    expected = np.stack([P[f"b{i}"] * qd[:, i - 1] + P[f"fc{i}"] * np.tanh(qd[:, i - 1] / P["eps_c"])
                         for i in (1, 2, 3)], axis=-1)
    close(k.friction(qd, p), expected, 1e-14, "friction")
    q = rng.uniform(-np.pi, np.pi, (10, 3))
    close(k.energy(q, qd, p), np.array([planar_energy(a, b, P, 3) for a, b in zip(q, qd)]), 1e-13, "energy")


def _energy_drift(k, p, energy, y0, t_end):
    """Integrate q̈ = M⁻¹(−C q̇ − G) (DOP853, tolerances 1e-12) from ``y0 = (q, q̇)``; return
    max |E(t) − E(0)| / max T and max T, with ``energy(q, q̇) → (T, V)``."""
    n = len(y0) // 2

    def rhs(t, y):
        q, qd = y[:n], y[n:]
        acc = np.linalg.solve(k.mass_matrix(q, p), -k.coriolis_matrix(q, qd, p) @ qd - k.gravity(q, p))
        return np.concatenate([qd, acc])

    sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=np.linspace(0, t_end, 301))
    assert sol.success, sol.message
    E = np.array([energy(y[:n], y[n:]) for y in sol.y.T])
    total = E.sum(axis=1)
    return np.max(np.abs(total - total[0])) / np.max(E[:, 0]), np.max(E[:, 0])


def test_energy_is_conserved_without_friction_planar3(generated):
    """q̈ = M⁻¹(−C q̇ − G) for 3 s from rest; energy from the hand-written COM velocities."""
    _, k, _ = generated["planar3"]
    rng = np.random.default_rng(6)
    p = np.array([0.0 if name.startswith(("b", "fc")) else v
                  for name, v in zip(k.PARAMS, random_params(k, rng))])
    P = named(k, p)
    drift, kinetic = _energy_drift(k, p, lambda q, qd: planar_energy(q, qd, P, 3),
                                   np.array([0.3, -0.8, 1.2, 0.0, 0.0, 0.0]), 3.0)
    assert kinetic > 1.0  # the arm really moves
    assert drift < 1e-8, f"relative energy drift {drift:.3g}"


def test_energy_is_conserved_without_friction_elbow(generated):
    """The same for the spatial elbow arm (starting with a spin about the base, so that every
    Coriolis term is exercised), V from the hand-written DH chain."""
    _, k, _ = generated["elbow"]
    p = np.array([0.0 if name.startswith("b") else v for name, v in k.PARAMS.items()])
    P = named(k, p)

    def energy(q, qd):
        pos, _ = dh_coms(q, ELBOW_ROWS, P)
        return 0.5 * qd @ k.mass_matrix(q, p) @ qd, sum(P[f"m{i + 1}"] * P["g"] * pos[i, 2] for i in range(3))

    drift, kinetic = _energy_drift(k, p, energy, np.array([0.0, 0.4, -0.9, 2.0, 0.0, 0.0]), 2.0)
    assert kinetic > 1.0
    assert drift < 1e-8, f"relative energy drift {drift:.3g}"


@pytest.mark.parametrize("name", ["planar2", "planar3", "elbow", "scara", "poe_planar3"])
def test_numpy_and_casadi_agree(generated, name):
    _, k, kc = generated[name]
    rng = np.random.default_rng(7)
    n = len(k.INPUTS)
    for trial in range(5):
        p = random_params(k, rng) if trial else np.array(list(k.PARAMS.values()))
        q, qd, a, b, c = (rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n),
                          rng.normal(size=n), rng.normal(size=n))
        args = {"mass_matrix": (q,), "coriolis_matrix": (q, qd), "gravity": (q,), "friction": (qd,),
                "forward_kinematics": (q,), "jacobian": (q,), "computed_torque": (q, qd, a, b, c),
                "energy": (q, qd)}
        for kernel, xs in args.items():
            ref = getattr(k, kernel)(*xs, p)
            got = np.array(getattr(kc, kernel)(*xs, p), dtype=float).reshape(ref.shape)
            close(got, ref, RTOL, f"{name}.{kernel}")
        # numpy with p=None uses the defaults, and the CasADi default_params() agrees
        if trial == 0:
            close(np.array(kc.mass_matrix(q, kc.default_params())), k.mass_matrix(q), RTOL, "defaults")


def _track(k, p, q_ref, e0, ed0, t_end=2.0):
    """Simulate the plant M q̈ + C q̇ + G + Γ = τ under computed_torque; return (t, e, ė)."""
    n = len(e0)

    def rhs(t, y):
        q, qd = y[:n], y[n:]
        qr, qdr, qddr = q_ref(t)
        tau = k.computed_torque(q, qd, qddr, qdr, qr, p)
        acc = np.linalg.solve(k.mass_matrix(q, p),
                              tau - k.coriolis_matrix(q, qd, p) @ qd - k.gravity(q, p) - k.friction(qd, p))
        return np.concatenate([qd, acc])

    qr0, qdr0, _ = q_ref(0.0)
    t = np.linspace(0, t_end, 81)
    sol = solve_ivp(rhs, (0, t_end), np.concatenate([qr0 + e0, qdr0 + ed0]), method="DOP853",
                    rtol=1e-10, atol=1e-10, t_eval=t)
    assert sol.success
    refs = np.array([np.concatenate(q_ref(ti)[:2]) for ti in t])
    err = sol.y.T - refs
    return t, err[:, :n], err[:, n:]


@pytest.mark.parametrize("name", ["planar3", "elbow"])
def test_computed_torque_tracks_a_reference(generated, name):
    """With the exact model, e = q − q_d obeys ë + K_d ė + K_p e = 0 joint by joint (diagonal
    gains, here different per joint); so the error follows the matrix exponential and decays."""
    _, k, _ = generated[name]
    n = len(k.INPUTS)
    P = dict(k.PARAMS)
    if name == "elbow":  # other gains than the defaults, one joint under-damped
        P.update(kp1=49.0, kd1=7.0, kp2=100.0, kd2=20.0, kp3=36.0, kd3=12.0)
    p = np.array(list(P.values()))
    amp, w, phase = np.array([0.6, 0.5, 0.4]), np.array([1.0, 1.7, 2.3]), np.array([0.0, 0.7, 1.5])

    def q_ref(t):
        s = w * t + phase
        return amp * np.sin(s) + 0.3, amp * w * np.cos(s), -amp * w ** 2 * np.sin(s)

    e0, ed0 = np.array([0.2, -0.15, 0.1]), np.array([0.0, 0.5, -0.3])
    t, e, ed = _track(k, p, q_ref, e0, ed0)
    for i in range(n):
        A = np.array([[0.0, 1.0], [-P[f"kp{i + 1}"], -P[f"kd{i + 1}"]]])
        expected = np.array([scipy.linalg.expm(A * ti) @ [e0[i], ed0[i]] for ti in t])
        assert np.max(np.abs(e[:, i] - expected[:, 0])) < 1e-6, f"joint {i + 1}"
        assert np.max(np.abs(ed[:, i] - expected[:, 1])) < 1e-5, f"joint {i + 1}"
    assert np.max(np.abs(e[-1])) < 1e-3 * np.max(np.abs(e0))


def test_elbow_kinematics_match_the_closed_form_and_a_dh_chain(generated):
    _, k, _ = generated["elbow"]
    rng = np.random.default_rng(8)
    q = rng.uniform(-np.pi, np.pi, (20, 3))
    P = dict(k.PARAMS)
    a2, a3, d1 = P["a2"], P["a3"], P["d1"]
    c1, s1, c2, s2 = np.cos(q[:, 0]), np.sin(q[:, 0]), np.cos(q[:, 1]), np.sin(q[:, 1])
    c23, s23 = np.cos(q[:, 1] + q[:, 2]), np.sin(q[:, 1] + q[:, 2])
    reach = a2 * c2 + a3 * c23
    closed = np.stack([c1 * reach, s1 * reach, d1 + a2 * s2 + a3 * s23], axis=-1)  # Siciliano §2.9.6
    g = k.forward_kinematics(q)
    close(g[:, :3, 3], closed, 1e-13, "tool position")
    p = random_params(k, rng)
    Pn = named(k, p)
    g = k.forward_kinematics(q, p)
    close(g, np.array([dh_frames(qi, ELBOW_ROWS, Pn)[-1] for qi in q]), 1e-13, "tool pose")
    _check_geometric_jacobian(k, p, q, ELBOW_ROWS, Pn)


def _check_geometric_jacobian(k, p, q, rows, Pn, h=1e-6):
    J = k.jacobian(q, p)
    for qi, Ji in zip(q, J):
        T = dh_frames(qi, rows, Pn)[-1]
        for j, e in enumerate(np.eye(len(qi))):
            Tp, Tm = dh_frames(qi + h * e, rows, Pn)[-1], dh_frames(qi - h * e, rows, Pn)[-1]
            assert np.max(np.abs(Ji[:3, j] - (Tp[:3, 3] - Tm[:3, 3]) / (2 * h))) <= 1e-8
            assert np.max(np.abs(Ji[3:, j] - vee((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T))) <= 1e-8


@pytest.mark.parametrize("name,rows,links", [("elbow", ELBOW_ROWS, ELBOW_LINKS), ("scara", SCARA_ROWS, SCARA_LINKS)])
def test_spatial_dynamics_match_finite_difference_link_jacobians(generated, name, rows, links):
    """M = Σ m Jvᵀ Jv + Jωᵀ R 𝓘 Rᵀ Jω and G = ∂V/∂q from the hand DH chain by central differences."""
    _, k, _ = generated[name]
    rng = np.random.default_rng(9)
    for _ in range(5):
        p = random_params(k, rng)
        Pn = named(k, p)
        q = rng.uniform(-np.pi, np.pi, 3)
        M_ref, G_ref = dh_reference_dynamics(q, rows, links, Pn)
        close(k.mass_matrix(q, p), M_ref, 1e-7, f"{name} M")
        close(k.gravity(q, p), G_ref, 1e-7, f"{name} G")
    if name == "scara":
        _check_geometric_jacobian(k, p, rng.uniform(-np.pi, np.pi, (5, 3)), rows, Pn)


def test_poe_arm_with_planar_geometry_equals_the_planar_arm(generated):
    """Two derivations (planar Lagrangian, spatial body Jacobians) of the same 3-R arm."""
    _, kp_, _ = generated["planar3"]
    _, ks, _ = generated["poe_planar3"]
    pp = None  # the planar defaults: the same lengths, COMs, masses and inertias about z
    rng = np.random.default_rng(10)
    q, qd = rng.uniform(-np.pi, np.pi, (20, 3)), rng.normal(size=(20, 3))
    close(ks.mass_matrix(q), kp_.mass_matrix(q, pp), 1e-13, "M")
    close(ks.coriolis_matrix(q, qd), kp_.coriolis_matrix(q, qd, pp), 1e-13, "C")
    close(ks.gravity(q), kp_.gravity(q, pp), 1e-13, "G")
    fk = kp_.forward_kinematics(q, pp)
    g = ks.forward_kinematics(q)
    close(g[:, :2, 3], fk[:, :2], 1e-13, "tool position")
    close(np.arctan2(g[:, 1, 0], g[:, 0, 0]), np.angle(np.exp(1j * fk[:, 2])), 1e-12, "tool angle")
    J = ks.jacobian(q)
    close(J[:, [0, 1, 5], :], kp_.jacobian(q, pp), 1e-13, "jacobian")
