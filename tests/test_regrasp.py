"""Dynamic regrasping (THEORY §11, seed 004 §3, §5): motion, constraints Ψ, and the SKIP planner.

Independent references written here, never taken from gen.regrasp: the regrasp plan
rebuilt in numpy from σ (the release configuration from the geometry of the toss, the joint
polynomials by numeric solves in physical time) with the arm's torques from the generated
*dynamics* kernels (M, C, G, Γ, Jacobian; the held bar's load with J̇ q̇ by finite
differences), a closed-loop simulation (computed-torque control, the held bar in the plant,
free flight after the release) whose catch is measured with seed eqs. (2)–(3) written out
again, and finite differences / CasADi's AD for ∂Ψ/∂λ.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import sympy
from scipy.integrate import solve_ivp

from gen.dynamics import Link, dynamics_module, planar_arm
from gen.emit import render_module, write_tree_atomic
from gen.planners.skip import (SkipOptions, adaptive_check, dense_max, sample_count, skip, slope_bound)
from gen.regrasp import KERNEL_NAMES, RegraspTask, boundary_polynomial, regrasp_module, regrasp_motion
from gen.runtime import load_kernels

LINKS = [Link(0.40, 2.0, 0.20, 0.030, 0.05), Link(0.35, 1.5, 0.17, 0.020, 0.05),
         Link(0.15, 0.5, 0.07, 0.002, 0.02)]
TASK = RegraspTask()  # bar regrasped 5 cm along its axis, clear of the links, then stopped
# Σ: q1_r, q2_r, q1_g, q2_g, q3_g, w (6), t_r, t_f, t_s (the box of examples/planar3r_regrasp.yaml)
LOWER = np.array([-1.0, 0.3, -1.2, 0.3, -2.0, -3.0, -3.0, -3.0, -3.0, -3.0, -3.0, 0.4, 0.25, 0.2])
UPPER = np.array([0.5, 2.2, 0.5, 2.2, 2.0, 3.0, 1.0, 3.0, 3.0, 3.0, 3.0, 1.0, 0.5, 0.5])
P_FEASIBLE = 0.01  # stated lower bound on the feasible fraction of Σ (measured: about 0.03)
SEED = 3
DENSE = 10_000


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    root = tmp_path_factory.mktemp("regrasp")
    arm = planar_arm(LINKS)
    motion = regrasp_motion(arm, TASK)
    module = regrasp_module("regrasp3", motion)
    files = {"numpy_kernels.py": render_module(module, "numpy"),
             "casadi_kernels.py": render_module(module, "casadi")}
    write_tree_atomic(root / "regrasp3", files)
    dyn_files = {f"{b}_kernels.py": render_module(dynamics_module("arm3", arm), b) for b in ("numpy",)}
    write_tree_atomic(root / "arm3", dyn_files)
    return {"arm": arm, "motion": motion, "module": module, "files": files,
            "k": load_kernels(root / "regrasp3"), "kc": load_kernels(root / "regrasp3", "casadi"),
            "dyn": load_kernels(root / "arm3")}


@pytest.fixture(scope="module")
def planned(setup):
    return skip(setup["k"], LOWER, UPPER, seed=SEED, p_feasible=P_FEASIBLE)


def params(k):
    return dict(k.PARAMS)


def random_sigma(n, seed):
    return np.random.default_rng(seed).uniform(LOWER, UPPER, (n, LOWER.size))


# ---------------------------------------------------------------- independent references

def rot(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def independent_plan(sigma, P, dyn):
    """The plan rebuilt from σ in numpy: polynomial coefficients in physical time
    (release: t from 0; interception: s = t − t_r), highest power last."""
    pd = np.array([P[name] for name in dyn.PARAMS])
    q1r, q2r, q1g, q2g, q3g = sigma[:5]
    w = sigma[5:11].reshape(3, 2)
    t_r, t_f, t_s = sigma[11], sigma[12], sigma[13]
    g, l1, l2 = P["g"], P["l1"], P["l2"]
    qg = np.array([q1g, q2g, q3g])
    pose_g = dyn.forward_kinematics(qg, pd)
    offset = rot(pose_g[2]) @ np.array([P["zeta_x"], P["zeta_y"]])
    bar_g = pose_g[:2] + offset
    th_g = pose_g[2] + P["zeta_th"]
    wrist = np.array([l1 * np.cos(q1r) + l2 * np.cos(q1r + q2r), l1 * np.sin(q1r) + l2 * np.sin(q1r + q2r)])
    d = bar_g + np.array([0.0, g * t_f ** 2 / 2]) - wrist   # the last link must point along d
    q3r = (math.atan2(d[1], d[0]) - q1r - q2r + math.pi) % (2 * math.pi) - math.pi
    qr = np.array([q1r, q2r, q3r])
    pose_r = dyn.forward_kinematics(qr, pd)
    v_r = (bar_g - pose_r[:2] + np.array([0.0, g * t_f ** 2 / 2])) / t_f
    om = (th_g - pose_r[2]) / t_f
    qdr = np.linalg.solve(dyn.jacobian(qr, pd), np.array([v_r[0], v_r[1], om]))
    # at the catch the hand moves with the bar's material point at the jaw centre:
    # v_c + ω × (p − c), p − c = −offset
    v_g = np.array([v_r[0], v_r[1] - g * t_f]) + om * np.array([offset[1], -offset[0]])
    qdg = np.linalg.solve(dyn.jacobian(qg, pd), np.array([v_g[0], v_g[1], om]))
    rel = np.zeros((3, 6))
    inter = np.zeros((3, 5))
    stop = np.zeros((3, 5))
    for j in range(3):
        c4, c5 = w[j, 0] / t_r ** 4, w[j, 1] / t_r ** 5
        A = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, t_r, t_r ** 2, t_r ** 3], [0, 1, 2 * t_r, 3 * t_r ** 2]])
        b = np.array([P[f"q0_{j + 1}"], 0.0, qr[j] - c4 * t_r ** 4 - c5 * t_r ** 5,
                      qdr[j] - 4 * c4 * t_r ** 3 - 5 * c5 * t_r ** 4])
        rel[j] = np.concatenate([np.linalg.solve(A, b), [c4, c5]])
        qdd = np.polynomial.polynomial.polyval(t_r, np.polynomial.polynomial.polyder(rel[j], 2))
        T = t_f
        A = np.array([[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 2, 0, 0], [1, T, T ** 2, T ** 3, T ** 4],
                      [0, 1, 2 * T, 3 * T ** 2, 4 * T ** 3]])
        inter[j] = np.linalg.solve(A, np.array([qr[j], qdr[j], qdd, qg[j], qdg[j]]))
        # stop: C² from the catch, at rest with zero acceleration after t_s (quartic)
        qdd_g = np.polynomial.polynomial.polyval(T, np.polynomial.polynomial.polyder(inter[j], 2))
        T = t_s
        A = np.array([[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 2, 0, 0], [0, 1, 2 * T, 3 * T ** 2, 4 * T ** 3],
                      [0, 0, 2, 6 * T, 12 * T ** 2]])
        stop[j] = np.linalg.solve(A, np.array([qg[j], qdg[j], qdd_g, 0.0, 0.0]))
    return {"rel": rel, "inter": inter, "stop": stop, "qr": qr, "qdr": qdr, "qg": qg, "qdg": qdg, "t_r": t_r,
            "t_f": t_f, "t_s": t_s, "pd": pd}


def joint_motion(coeffs, t):
    """(q, q̇, q̈) (T, 3) of per-joint polynomials (3, K) at times t (T,)."""
    pp = np.polynomial.polynomial
    return [np.stack([pp.polyval(t, pp.polyder(c, order)) for c in coeffs], axis=-1) for order in range(3)]


def jdot_qd(dyn, q, qd, pd, h=1e-6):
    """J̇ q̇ by a central difference of the Jacobian along q̇: (T, 3)."""
    dJ = (dyn.jacobian(q + h * qd, pd) - dyn.jacobian(q - h * qd, pd)) / (2 * h)
    return np.einsum("...ij,...j->...i", dJ, qd)


def held_centre(dyn, q, pd, offset):
    """(x, y, θ) of a body held at ``offset`` (x, y) in the end-effector frame: (T, 3)."""
    pose = dyn.forward_kinematics(q, pd)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    return np.stack([pose[..., 0] + c * offset[0] - s * offset[1], pose[..., 1] + s * offset[0] + c * offset[1],
                     pose[..., 2]], axis=-1)


def independent_torque(dyn, q, qd, qdd, P, pd, held, offset=(0.0, 0.0), h=1e-6):
    """M q̈ + C q̇ + G + Γ from the dynamics kernels (+ a held bar: J_cᵀ (m c̈, m (c̈_y + g), I θ̈)
    with the bar's centre c at ``offset`` in the hand; its acceleration by central differences
    of c(q(t)) along the motion: J_c q̈ + J̇_c q̇ = d²c/dt²)."""
    tau = (np.einsum("...ij,...j->...i", dyn.mass_matrix(q, pd), qdd)
           + np.einsum("...ij,...j->...i", dyn.coriolis_matrix(q, qd, pd), qd)
           + dyn.gravity(q, pd) + dyn.friction(qd, pd))
    if held:
        m, inertia = P["m_o"], P["I_o"]
        Jc = np.stack([(held_centre(dyn, q + h * e, pd, offset) - held_centre(dyn, q - h * e, pd, offset)) / (2 * h)
                       for e in np.eye(3)], axis=-1)                       # (T, 3, 3)
        dt = 1e-4  # q(t ± dt) to second order: the second difference is exact for it
        qp, qm = q + qd * dt + qdd * dt ** 2 / 2, q - qd * dt + qdd * dt ** 2 / 2
        acc = (held_centre(dyn, qp, pd, offset) - 2 * held_centre(dyn, q, pd, offset)
               + held_centre(dyn, qm, pd, offset)) / dt ** 2
        wrench = np.stack([m * acc[..., 0], m * (acc[..., 1] + P["g"]), inertia * acc[..., 2]], axis=-1)
        tau = tau + np.einsum("...ji,...j->...i", Jc, wrench)
    return tau


def time_grid_psi(k, sigma, n=DENSE):
    """Ψ on n uniform time points of [0, t_g + t_s]: each phase's components in its own time
    span, events everywhere. Returns (t, phase index (n,), values (n, n_c) with NaN for the
    components of the other phases)."""
    t_r, t_f, t_s = sigma[11], sigma[12], sigma[13]
    t = np.linspace(0.0, t_r + t_f + t_s, n)
    phase = np.where(t < t_r, 0, np.where(t < t_r + t_f, 1, 2))
    lam = np.choose(phase, [t / t_r, (t - t_r) / t_f, (t - t_r - t_f) / t_s])[:, None]
    values = k.psi(lam, sigma).copy()
    names = np.array(k.CONSTRAINTS)
    for i, prefix in enumerate(("release.", "intercept.", "stop.")):
        values[np.ix_(phase != i, np.char.startswith(names, prefix))] = np.nan
    return t, phase, values


# ---------------------------------------------------------------- tests

def test_sample_count_is_the_seed_bound():
    assert sample_count(0.99, 0.01) == 459
    assert sample_count(0.99, 0.02) == 228
    assert sample_count(0.9, 0.5) == 4  # 1 − 0.5⁴ ≥ 0.9 > 1 − 0.5³
    for p_max, p_f in ((0.99, 0.01), (0.999, 0.05), (0.5, 0.3)):
        n = sample_count(p_max, p_f)
        assert 1 - (1 - p_f) ** n >= p_max > 1 - (1 - p_f) ** (n - 1)
    with pytest.raises(ValueError):
        sample_count(1.0, 0.1)


def test_boundary_polynomial_meets_its_conditions():
    tau = sympy.Symbol("tau")
    s0, s1, e0, e1, e2, w4, w5 = sympy.symbols("s0 s1 e0 e1 e2 w4 w5")
    c = boundary_polynomial(6, [s0, s1], [e0, e1, e2], [w4, w5])
    assert c[-2:] == [w4, w5] and len(c) == 7
    Q = sum(ci * tau ** i for i, ci in enumerate(c))
    for i, v in enumerate([s0, s1]):
        assert sympy.expand(Q.diff(tau, i).subs(tau, 0) - v) == 0
    for i, v in enumerate([e0, e1, e2]):
        assert sympy.expand(Q.diff(tau, i).subs(tau, 1) - v) == 0
    with pytest.raises(ValueError):
        boundary_polynomial(4, [s0, s1], [e0, e1], [w4, w5])


def test_kernels_arguments_and_batching(setup):
    k, module = setup["k"], setup["module"]
    assert tuple(kern.name for kern in module.kernels) == KERNEL_NAMES == k.KERNELS
    for kern in module.kernels:
        assert "x" not in [a.name for a in kern.args], kern.name
    assert k.SIGMA == setup["motion"].sigma_names() and len(k.SIGMA) == LOWER.size
    n_c = len(k.CONSTRAINTS)
    sigma = random_sigma(5, 0)
    lam = np.linspace(0, 1, 7)
    batched = k.psi(lam[None, :, None], sigma[:, None, :])
    assert batched.shape == (5, 7, n_c)
    assert k.dpsi_dlam(lam[None, :, None], sigma[:, None, :]).shape == (5, 7, n_c)
    for i in (0, 4):
        for j in (0, 3, 6):
            np.testing.assert_allclose(batched[i, j], k.psi(lam[j:j + 1], sigma[i]), rtol=1e-13, atol=1e-13)
    assert k.torques(lam[:, None], sigma[0]).shape == (7, 3, 3)      # release, intercept, stop
    assert k.reference(lam[:, None], sigma[0]).shape == (7, 3, 9)
    assert k.clearance(lam[:, None], sigma[0]).shape == (7, 3)
    assert k.release_state(sigma).shape == (5, 12)


def test_release_and_catch_conditions_hold_by_construction(setup):
    k = setup["k"]
    P = params(k)
    sigma = random_sigma(200, 1)
    names = list(k.CONSTRAINTS)
    values = k.psi(np.full((200, 1), 0.37), sigma)
    ok = np.all(np.isfinite(values), axis=-1)
    assert ok.mean() > 0.95
    for event in ("event.release_parallel", "event.catch"):
        np.testing.assert_allclose(values[ok, names.index(event)], -1.0, atol=1e-9)
    # the relative state reaches ζ at λ = 1, and is the grasp (0) relative velocity there
    xi = k.relative_state(np.ones((200, 1)), sigma)[ok]
    goal = np.array([P["zeta_x"], P["zeta_y"], P["zeta_th"], 0, 0, 0])
    np.testing.assert_allclose(xi, np.broadcast_to(goal, xi.shape), atol=1e-9)
    # the bar leaves with the hand's state, and the motion is C² at the release
    ref0, ref1 = k.reference(np.zeros((200, 1)), sigma)[ok], k.reference(np.ones((200, 1)), sigma)[ok]
    np.testing.assert_allclose(ref1[:, 0], ref0[:, 1], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ref1[:, 1], ref0[:, 2], rtol=1e-9, atol=1e-9)   # C² into the stop
    np.testing.assert_allclose(ref1[:, 2, 3:], 0.0, atol=1e-9)                  # at rest, q̈ = 0
    rs, cs = k.release_state(sigma)[ok], k.catch_state(sigma)[ok]
    np.testing.assert_allclose(ref1[:, 0, :6], rs[:, :6], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ref1[:, 1, :6], cs[:, :6], rtol=1e-9, atol=1e-9)
    bar0 = k.flight(np.zeros((200, 1)), sigma)[ok]
    np.testing.assert_allclose(bar0, rs[:, 6:], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ref0[:, 0, :3], np.broadcast_to([P["q0_1"], P["q0_2"], P["q0_3"]], (ok.sum(), 3)))
    np.testing.assert_allclose(ref0[:, 0, 3:6], 0.0, atol=1e-12)
    # seed eq. (6): the last link is parallel to the release velocity
    phi, v = rs[:, 8], rs[:, 9:11]
    cross = np.cos(phi) * v[:, 1] - np.sin(phi) * v[:, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-9)


def test_dpsi_dlam_matches_finite_differences(setup):
    k = setup["k"]
    sigma = random_sigma(60, 2)
    lam = np.random.default_rng(3).uniform(0.01, 0.99, (60, 1))
    h = 1e-6
    fd = (k.psi(lam + h, sigma) - k.psi(lam - h, sigma)) / (2 * h)
    d = k.dpsi_dlam(lam, sigma)
    ok = np.all(np.isfinite(d), axis=-1)
    err = np.max(np.abs(fd[ok] - d[ok]) / np.maximum(1.0, np.abs(d[ok])))
    assert err < 1e-6, err


def test_numpy_and_casadi_agree(setup):
    k, kc = setup["k"], setup["kc"]
    p = np.array(list(k.PARAMS.values()))
    rng = np.random.default_rng(4)
    sigma = random_sigma(12, 5)
    lam = rng.uniform(0, 1, 12)
    lam_sx, sigma_sx, p_sx = ca.SX.sym("lam"), ca.SX.sym("sigma", LOWER.size), ca.SX.sym("p", p.size)
    jac = ca.Function("dpsi_ad", [lam_sx, sigma_sx, p_sx], [ca.jacobian(kc.psi(lam_sx, sigma_sx, p_sx), lam_sx)])
    worst = 0.0
    for i in range(12):
        for name in KERNEL_NAMES:
            f_np, f_ca = getattr(k, name), getattr(kc, name)
            if f_ca.n_in() == 3:
                a, b = f_np(lam[i:i + 1], sigma[i], p), f_ca(lam[i], sigma[i], p)
            else:
                a, b = f_np(sigma[i], p), f_ca(sigma[i], p)
            b = np.array(b).reshape(a.shape)
            worst = max(worst, np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a))))
        ad = np.array(jac(lam[i], sigma[i], p)).ravel()
        worst = max(worst, np.max(np.abs(ad - k.dpsi_dlam(lam[i:i + 1], sigma[i], p)) / np.maximum(1.0, np.abs(ad))))
    assert worst < 1e-10, worst


def test_slope_bound_covers_the_dense_derivative(setup):
    k = setup["k"]
    sigma = random_sigma(40, 6)
    bound = slope_bound(k, sigma)
    dense = np.abs(k.dpsi_dlam(np.linspace(0, 1, DENSE)[None, :, None], sigma[:, None, :])).max(axis=(1, 2))
    finite = np.isfinite(dense)
    assert np.all(bound[finite] >= dense[finite])


def test_skip_finds_a_feasible_plan_checked_on_a_dense_time_grid(setup, planned):
    k, dyn = setup["k"], setup["dyn"]
    result = planned
    assert result.success, result.message
    assert result.n_samples == sample_count(0.99, P_FEASIBLE)
    assert result.n_feasible / result.n_samples > P_FEASIBLE  # the stated bound holds here
    assert result.cost <= result.start_cost
    sigma = result.sigma
    assert np.all(sigma >= LOWER) and np.all(sigma <= UPPER)
    np.testing.assert_allclose(result.cost, sigma[11] + sigma[12] + sigma[13])

    # every accepted sample (and σ*) is feasible on 10⁴ uniform λ per phase
    assert np.all(dense_max(k, result.feasible) <= 0.0)
    # σ* on 10⁴ uniform time points of [0, t_g], with the psi kernel …
    t, phase, values = time_grid_psi(k, sigma)
    assert np.nanmax(values) <= 0.0, np.array(k.CONSTRAINTS)[np.nanargmax(np.nanmax(values, axis=0))]

    # … and independently: the plan rebuilt in numpy, torques from the dynamics kernels
    P = params(k)
    plan = independent_plan(sigma, P, dyn)
    np.testing.assert_allclose(k.release_state(sigma)[:6], np.concatenate([plan["qr"], plan["qdr"]]), atol=1e-10)
    q = np.empty((t.size, 3))
    qd, qdd, tau = np.empty_like(q), np.empty_like(q), np.empty_like(q)
    zeta_xy = (P["zeta_x"], P["zeta_y"])
    t_g = plan["t_r"] + plan["t_f"]
    for i, coeffs, shift, held, offset in ((0, plan["rel"], 0.0, True, (0.0, 0.0)),
                                           (1, plan["inter"], plan["t_r"], False, (0.0, 0.0)),
                                           (2, plan["stop"], t_g, True, zeta_xy)):
        mask = phase == i
        q[mask], qd[mask], qdd[mask] = joint_motion(coeffs, t[mask] - shift)
        tau[mask] = independent_torque(dyn, q[mask], qd[mask], qdd[mask], P, plan["pd"], held, offset)
    tau_max = np.array([P[f"tau_max{j}"] for j in (1, 2, 3)])
    qd_max = np.array([P[f"qd_max{j}"] for j in (1, 2, 3)])
    q_min = np.array([P[f"q_min{j}"] for j in (1, 2, 3)])
    q_max = np.array([P[f"q_max{j}"] for j in (1, 2, 3)])
    assert np.all(np.abs(tau) <= tau_max), np.abs(tau).max(axis=0)
    assert np.all(np.abs(qd) <= qd_max) and np.all(q >= q_min) and np.all(q <= q_max)
    # the plan ends at rest: q̇ = q̈ = 0 at t_g + t_s, the independent polynomials say so too
    end = joint_motion(plan["stop"], np.array([plan["t_s"]]))
    assert np.max(np.abs(end[1])) < 1e-6 and np.max(np.abs(end[2])) < 1e-6
    # the generated torque kernel agrees with the independent torques
    lam = np.choose(phase, [t / plan["t_r"], (t - plan["t_r"]) / plan["t_f"], (t - t_g) / plan["t_s"]])[:, None]
    kernel_tau = k.torques(lam, sigma)[np.arange(t.size), phase]
    np.testing.assert_allclose(kernel_tau, tau, rtol=1e-5, atol=1e-5 * tau_max.max())
    # the torque constraint itself, recomputed: max_i |τ_i|/τ_max,i − 1 on the grid
    names = list(k.CONSTRAINTS)
    cols = np.array([[names.index(f"{ph}.tau{j}_max") for j in (1, 2, 3)] for ph in ("release", "intercept", "stop")])
    psi_tau = values[np.arange(t.size)[:, None], cols[phase]]
    np.testing.assert_allclose(psi_tau, tau / tau_max - 1, atol=1e-5)


def simulate_catch(k, dyn, sigma, dq0):
    """Arm + computed-torque controller (payload feed-forward while the bar is held) + free
    flight; returns the relative state ξ(t_g) (seed eqs. (2)–(3)) and the joint error at t_r."""
    P = params(k)
    pd = np.array([P[name] for name in dyn.PARAMS])
    t_r, t_f = sigma[11], sigma[12]
    kp = np.array([P[f"kp{j}"] for j in (1, 2, 3)])
    kd = np.array([P[f"kd{j}"] for j in (1, 2, 3)])
    m, g = P["m_o"], P["g"]
    Mo = np.diag([m, m, P["I_o"]])
    grav = np.array([0.0, m * g, 0.0])

    def rhs(t, y, held):
        q, qd = y[:3], y[3:]
        lam, row = ((t / t_r, 0) if held else ((t - t_r) / t_f, 1))
        ref = k.reference(np.array([lam]), sigma)[row]
        q_d, qd_d, qdd_d = ref[:3], ref[3:6], ref[6:]
        a = qdd_d + kd * (qd_d - qd) + kp * (q_d - q)
        tau = dyn.computed_torque(q, qd, qdd_d, qd_d, q_d, pd)
        M = dyn.mass_matrix(q, pd)
        bias = dyn.coriolis_matrix(q, qd, pd) @ qd + dyn.gravity(q, pd) + dyn.friction(qd, pd)
        if held:
            J = dyn.jacobian(q, pd)
            jq = jdot_qd(dyn, q, qd, pd)
            tau = tau + J.T @ (Mo @ (J @ a + jq) + grav)         # controller: the bar's load
            M = M + J.T @ Mo @ J                                  # plant: the bar in the hand
            bias = bias + J.T @ (Mo @ jq + grav)
        return np.concatenate([qd, np.linalg.solve(M, tau - bias)])

    ref0 = k.reference(np.zeros(1), sigma)[0]
    y0 = np.concatenate([ref0[:3] + dq0, ref0[3:6]])
    opts = dict(method="DOP853", rtol=1e-10, atol=1e-12)
    s1 = solve_ivp(rhs, (0.0, t_r), y0, args=(True,), **opts)
    yr = s1.y[:, -1]
    err_r = yr[:3] - k.reference(np.ones(1), sigma)[0, :3]
    s2 = solve_ivp(rhs, (t_r, t_r + t_f), yr, args=(False,), **opts)
    yg = s2.y[:, -1]
    # the bar leaves with the hand's actual state and flies under gravity
    pose_r = dyn.forward_kinematics(yr[:3], pd)
    vel_r = dyn.jacobian(yr[:3], pd) @ yr[3:]
    c = pose_r[:2] + vel_r[:2] * t_f + np.array([0.0, -g * t_f ** 2 / 2])
    theta = pose_r[2] + vel_r[2] * t_f
    v_obj = np.array([vel_r[0], vel_r[1] - g * t_f, vel_r[2]])
    pose_g = dyn.forward_kinematics(yg[:3], pd)
    vel_g = dyn.jacobian(yg[:3], pd) @ yg[3:]
    # ξ's velocity part at the jaw centre p: the bar's material point there, v_c + ω (−r_y, r_x), r = p − c
    r = pose_g[:2] - c
    v_obj[:2] += v_obj[2] * np.array([-r[1], r[0]])
    xi = np.concatenate([rot(pose_g[2]).T @ (c - pose_g[:2]), [theta - pose_g[2]], vel_g - v_obj])
    return xi, err_r


def test_closed_loop_simulation_catches_the_bar(setup, planned):
    k, dyn = setup["k"], setup["dyn"]
    P = params(k)
    sigma = planned.sigma
    zeta = np.array([P["zeta_x"], P["zeta_y"], P["zeta_th"], 0.0, 0.0, 0.0])

    def miss(xi):
        e = xi - zeta
        e[2] = 2 * math.sin(e[2] / 2)  # angle difference, wrap-free
        return np.linalg.norm(e)

    xi, err = simulate_catch(k, dyn, sigma, np.zeros(3))
    assert np.max(np.abs(err)) < 1e-7
    assert miss(xi) < 1e-8 < P["tol_catch"], (xi, zeta)
    # started 3 mrad off, the controller pulls the arm back onto the plan before the release
    # (ë + K_d ė + K_p e = 0, ω = 10/s: a factor (1 + ω t_r) e^(−ω t_r) ≈ 0.08 at t_r ≈ 0.41 s)
    xi, err = simulate_catch(k, dyn, sigma, np.array([3e-3, -3e-3, 3e-3]))
    assert 1e-5 < np.max(np.abs(err)) < 5e-4
    assert abs(xi[0] - zeta[0]) < 1e-3 and abs(xi[1] - zeta[1]) < 1e-3   # 1 mm
    assert abs(2 * math.sin((xi[2] - zeta[2]) / 2)) < 2e-3               # 0.1°
    assert np.linalg.norm(xi[3:]) < 1e-2                                 # 1 cm/s, 0.01 rad/s


def test_infeasible_box_gives_a_clean_result(setup):
    k = setup["k"]
    lower, upper = LOWER.copy(), UPPER.copy()
    lower[11:13], upper[11:13] = [0.05, 0.05], [0.06, 0.06]  # a toss and catch in 0.1 s: far beyond the motors
    result = skip(k, lower, upper, seed=0, n_samples=64)
    assert not result.success and result.sigma is None and result.cost is None
    assert result.message == "no feasible point among 64 samples"
    assert result.n_samples == 64 and result.n_feasible == 0 and result.feasible.shape == (0, LOWER.size)


def test_adaptive_check_rejects_what_the_dense_grid_rejects(setup):
    k = setup["k"]
    sigma = random_sigma(150, 7)
    check = adaptive_check(k, sigma, eps_p=1e-3)
    dense = dense_max(k, sigma)
    assert np.all(dense[check.feasible] <= 0.0)
    assert not np.any(check.feasible & (dense > 0))
    # margin: only samples whose dense maximum is within about ε_p of the boundary may differ
    differ = check.feasible != (dense <= 0)
    assert np.all(dense[differ] > -5e-3)


def test_determinism_under_a_seed(setup, planned):
    k = setup["k"]
    again = skip(k, LOWER, UPPER, seed=SEED, p_feasible=P_FEASIBLE)
    assert np.array_equal(again.sigma, planned.sigma) and again.cost == planned.cost
    assert np.array_equal(again.feasible, planned.feasible) and again.iterations == planned.iterations
    other = skip(k, LOWER, UPPER, seed=SEED + 1, options=SkipOptions(p_feasible=P_FEASIBLE, max_iterations=0))
    assert not np.array_equal(other.feasible[:1], planned.feasible[:1])
    # generation is deterministic too
    module = regrasp_module("regrasp3", setup["motion"])
    assert render_module(module, "numpy") == setup["files"]["numpy_kernels.py"]


def test_effort_cost_descends(setup):
    k = setup["k"]
    result = skip(k, LOWER, UPPER, seed=SEED, p_feasible=0.05, cost="effort", max_iterations=5)
    assert result.success
    assert result.cost <= result.start_cost
    assert dense_max(k, result.sigma)[0] <= 0.0


def test_motion_rejects_other_arms():
    with pytest.raises(ValueError, match="n >= 3"):   # the hand pose (x, y, φ) needs three joints
        regrasp_motion(planar_arm(2))


@pytest.fixture(scope="module")
def variants(setup, tmp_path_factory):
    """numpy kernels of two option sets: higher degrees, release against the velocity and one
    extra turn of spin; and the seed's sampled release orientation."""
    root = tmp_path_factory.mktemp("regrasp_variants")
    out = {}
    for name, kwargs in (("degrees", dict(release_degree=6, intercept_degree=5, direction=-1, turns=1)),
                         ("sampled", dict(release_orientation="sample"))):
        module = regrasp_module(f"regrasp_{name}", regrasp_motion(setup["arm"], TASK, **kwargs))
        write_tree_atomic(root / name, {"numpy_kernels.py": render_module(module, "numpy")})
        out[name] = load_kernels(root / name)
    return out


def variant_sigma(k, n, seed):
    rng = np.random.default_rng(seed)
    box = {"q1_r": (-1.5, 0.5), "q2_r": (0.3, 2.2), "q3_r": (-2.0, 2.0), "q1_g": (-1.5, 0.5), "q2_g": (0.3, 2.2),
           "q3_g": (-2.0, 2.0), "t_r": (0.4, 1.0), "t_f": (0.25, 0.6), "t_s": (0.2, 0.5)}
    lo, hi = zip(*[box.get(s, (-1.0, 1.0)) for s in k.SIGMA])
    return rng.uniform(lo, hi, (n, len(k.SIGMA)))


def test_options_degrees_direction_and_turns(variants):
    k = variants["degrees"]
    P = params(k)
    assert len(k.SIGMA) == 2 + 3 + 3 * 3 + 3 * 1 + 3 and "w1_6" in k.SIGMA and "v3_5" in k.SIGMA
    sigma = variant_sigma(k, 100, 8)
    values = k.psi(np.full((100, 1), 0.5), sigma)
    ok = np.all(np.isfinite(values), axis=-1)
    names = list(k.CONSTRAINTS)
    for event in ("event.release_parallel", "event.catch"):
        np.testing.assert_allclose(values[ok, names.index(event)], -1.0, atol=1e-9)
    xi = k.relative_state(np.ones((100, 1)), sigma)[ok]
    goal = np.array([P["zeta_x"], P["zeta_y"], P["zeta_th"] + 2 * np.pi, 0, 0, 0])
    np.testing.assert_allclose(xi, np.broadcast_to(goal, xi.shape), atol=1e-9)
    ref0, ref1 = k.reference(np.zeros((100, 1)), sigma)[ok], k.reference(np.ones((100, 1)), sigma)[ok]
    np.testing.assert_allclose(ref1[:, 0], ref0[:, 1], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ref1[:, 1, :6], k.catch_state(sigma)[ok, :6], rtol=1e-9, atol=1e-9)
    rs = k.release_state(sigma)[ok]
    along = np.cos(rs[:, 8]) * rs[:, 9] + np.sin(rs[:, 8]) * rs[:, 10]
    assert np.all(along < 0)  # direction = −1: the last link points against the release velocity


def test_sampled_release_orientation_makes_eq6_a_binding_constraint(variants):
    k = variants["sampled"]
    P = params(k)
    assert k.SIGMA[:3] == ("q1_r", "q2_r", "q3_r")
    sigma = variant_sigma(k, 400, 9)
    names = list(k.CONSTRAINTS)
    values = k.psi(np.full((400, 1), 0.5), sigma)
    rs = k.release_state(sigma)
    np.testing.assert_array_equal(rs[:, 2], sigma[:, 2])
    phi, v = rs[:, 8], rs[:, 9:11]
    sin_alpha = (np.cos(phi) * v[:, 1] - np.sin(phi) * v[:, 0]) / np.linalg.norm(v, axis=1)
    np.testing.assert_allclose(values[:, names.index("event.release_parallel")],
                               sin_alpha ** 2 / P["tol_release"] ** 2 - 1, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(values[:, names.index("event.catch")], -1.0, atol=1e-9)
    assert np.mean(np.abs(sin_alpha) <= P["tol_release"]) < 0.05  # rarely met by sampling
    check = adaptive_check(k, sigma)
    assert np.all(np.abs(sin_alpha[check.feasible]) < P["tol_release"])


def test_skip_planner_does_not_import_sympy():
    import subprocess
    import sys
    code = "import sys; import gen.planners.skip; assert 'sympy' not in sys.modules, 'sympy imported'"
    subprocess.run([sys.executable, "-c", code], cwd=str(__import__("conftest").ROOT), check=True)


def test_a_four_link_arm_meets_the_release_and_catch_by_construction(tmp_path):
    """A planar 4-R arm: σ's layout gains the free rates of joint 1 (release and catch); the
    hand's release velocity, recomputed from q̇ with a closed-form planar Jacobian, is
    parallel to the last link (eq. (6)), and the catch holds."""
    links = LINKS[:2] + [Link(0.2, 1.0, 0.1, 0.01, 0.03), Link(0.12, 0.5, 0.06, 0.002, 0.02)]
    task = RegraspTask(q0=(-1.2, 1.2, 0.6, 0.4), tau_max=(40, 30, 15, 8), q_min=(-2.6, 0.1, -2.6, -2.6),
                       q_max=(2.6,) * 4, qd_max=(8, 10, 12, 15))
    motion = regrasp_motion(planar_arm(links), task)
    from gen.spec.regrasp import sigma_layout

    assert motion.sigma_names() == sigma_layout(4) and "qd1_r" in motion.sigma_names()
    write_tree_atomic(tmp_path / "rg4", {"numpy_kernels.py": render_module(regrasp_module("rg4", motion), "numpy")})
    k = load_kernels(tmp_path / "rg4")
    rng = np.random.default_rng(21)
    box = {"q1_r": (-1, 0.5), "q2_r": (0.3, 2.2), "q3_r": (-1, 1), "q1_g": (-1.2, 0.5), "q2_g": (0.3, 2.2),
           "q3_g": (-1.5, 1.5), "q4_g": (-1.5, 1.5), "qd1_r": (-1, 1), "qd1_g": (-1, 1), "t_r": (0.4, 1.0),
           "t_f": (0.25, 0.5), "t_s": (0.2, 0.5)}
    lo, hi = zip(*[box.get(name, (-3.0, 3.0)) for name in k.SIGMA])
    sigma = rng.uniform(lo, hi, (100, len(lo)))
    names = list(k.CONSTRAINTS)
    values = k.psi(np.full((100, 1), 0.5), sigma)
    ok = np.all(np.isfinite(values), axis=-1)
    assert ok.mean() > 0.9
    for event in ("event.release_parallel", "event.catch", "event.catch_slip1"):
        np.testing.assert_allclose(values[ok, names.index(event)], -1.0, atol=1e-8)
    P = dict(k.PARAMS)
    lengths = np.array([P[f"l{j}"] for j in (1, 2, 3, 4)])
    rs = k.release_state(sigma)[ok]                       # q (4), q̇ (4), pose (3), velocity (3)
    np.testing.assert_array_equal(rs[:, 4], sigma[ok, list(k.SIGMA).index("qd1_r")])
    th, thd = np.cumsum(rs[:, :4], axis=1), np.cumsum(rs[:, 4:8], axis=1)
    v = np.stack([-(lengths * np.sin(th) * thd).sum(1), (lengths * np.cos(th) * thd).sum(1)], 1)
    np.testing.assert_allclose(v, rs[:, 11:13], rtol=1e-9, atol=1e-9)
    cross = np.cos(th[:, 3]) * v[:, 1] - np.sin(th[:, 3]) * v[:, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-9)
    assert k.torques(np.full((3, 1), 0.5), sigma[0]).shape == (3, 3, 4)
