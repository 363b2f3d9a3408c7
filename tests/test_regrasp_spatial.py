"""The spatial regrasp (gen.regrasp.spatial, examples/puma560_regrasp.yaml) against numerics
written here: a numpy DH product of the PUMA 560 (the published table, Corke &
Armstrong-Hélouvry 1994), velocities by central differences along the joint path, a
Newton–Euler recursion of the arm with the bar added to link 6, and a dense sampled
bar–link distance in 3-D. The kernels are the committed generated folder (tests/test_golden.py
keeps it equal to the generator's output)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from gen.runtime import load_kernels

FOLDER = ROOT / "generated" / "puma560_regrasp"
SPEC = ROOT / "examples" / "puma560_regrasp.yaml"
G = 9.81

# standard DH (a, alpha, d) and inertial data of the PUMA 560 (Corke & Armstrong-Hélouvry 1994)
DH = [(0.0, np.pi / 2, 0.672), (0.4318, 0.0, 0.0), (0.0203, -np.pi / 2, 0.15005),
      (0.0, np.pi / 2, 0.4318), (0.0, -np.pi / 2, 0.0), (0.0, 0.0, 0.0)]
MASS = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]
COM = [(0, 0, 0), (-0.3638, 0.006, 0.2275), (-0.0203, -0.0141, 0.070), (0, 0.019, 0), (0, 0, 0), (0, 0, 0.032)]
INERTIA = [(0, 0.35, 0), (0.13, 0.524, 0.539), (0.066, 0.086, 0.0125), (1.8e-3, 1.3e-3, 1.8e-3),
           (0.3e-3, 0.4e-3, 0.3e-3), (0.15e-3, 0.15e-3, 0.04e-3)]


def dh_matrix(theta, a, alpha, d):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def frames(q):
    """T_0 … T_6 (4 × 4) of the PUMA at q."""
    T = [np.eye(4)]
    for (a, alpha, d), qi in zip(DH, q):
        T.append(T[-1] @ dh_matrix(qi, a, alpha, d))
    return T


def tool(q):
    return frames(q)[-1]


def skeleton(q):
    """Segments of the arm: base column, upper arm, shoulder offset d3, a3, forearm (frame origins
    and the point after d3 along z2)."""
    T = frames(q)
    o = [t[:3, 3] for t in T]
    mid3 = o[2] + DH[2][2] * T[2][:3, 2]
    pts = [o[0], o[1], o[2], mid3, o[3], o[4]]
    return [(pts[i], pts[i + 1]) for i in range(len(pts) - 1)]


def twist(q, qd, eps=1e-6):
    """(v of the tool origin, ω) by central differences along q + s q̇."""
    Tp, Tm = tool(q + eps * qd), tool(q - eps * qd)
    v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
    Rdot = (Tp[:3, :3] - Tm[:3, :3]) / (2 * eps)
    W = Rdot @ tool(q)[:3, :3].T
    return v, np.array([W[2, 1], W[0, 2], W[1, 0]])


@pytest.fixture(scope="module")
def k():
    return load_kernels(FOLDER)


@pytest.fixture(scope="module")
def spec():
    from gen.spec import load_spec
    return load_spec(SPEC).regrasp


@pytest.fixture(scope="module")
def p(k):
    return np.array(list(k.PARAMS.values()))


def draws(spec, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(spec.lower), np.array(spec.upper)
    return lo + (hi - lo) * rng.random((n, len(lo)))


@pytest.fixture(scope="module")
def feasible(k, spec, p):
    """σ of the example's box that the kernels accept on 65 λ (every phase), and all draws."""
    S = draws(spec, 200, 7)
    lam = np.linspace(0, 1, 65)[None, :, None]
    psi = k.psi(lam, S[:, None, :], p)
    ok = np.all(np.nan_to_num(psi, nan=1.0) <= 0, axis=(1, 2))
    assert ok.sum() >= 5, f"only {ok.sum()} of 200 draws feasible"
    return S[ok], S


def test_the_construction_meets_release_and_catch_conditions(k, spec, p):
    """At release: the wrist (tool origin) moves along the approach axis a with ω = 0 (J q̇ = (v, 0));
    at the catch: R(q_g) = R(q_r), J q̇_g = (v_r − g t_f e_z, 0), and the bar's projectile from
    c_r = w_r + hold·a lands at w_g + (hold + shift)·a after t_f."""
    S = draws(spec, 40, 3)
    names = list(k.SIGMA)
    hold, shift = k.PARAMS["hold"], k.PARAMS["shift"]
    rel, cat = k.release_state(S, p), k.catch_state(S, p)
    for s, r, c in zip(S, rel, cat):
        qr, qdr, wr, vr = r[:6], r[6:12], r[12:15], r[15:18]
        qg, qdg, wg, vg = c[:6], c[6:12], c[12:15], c[15:18]
        t_f = s[names.index("t_f")]
        Tr, Tg = tool(qr), tool(qg)
        assert np.allclose(Tr[:3, 3], wr, atol=1e-12) and np.allclose(Tg[:3, 3], wg, atol=1e-12)
        a = Tr[:3, 2]
        assert np.linalg.norm(np.cross(a, vr)) < 1e-12 * max(1.0, np.linalg.norm(vr))
        assert a @ vr > 0  # the bar leaves forward, out of the jaws
        assert np.allclose(Tg[:3, :3], Tr[:3, :3], atol=1e-12)
        for q, qd, v in ((qr, qdr, vr), (qg, qdg, vg)):
            v_fd, w_fd = twist(q, qd)
            assert np.allclose(v_fd, v, atol=1e-7) and np.allclose(w_fd, 0, atol=1e-7)
        assert np.allclose(vg, vr - G * t_f * np.array([0, 0, 1]), atol=1e-12)
        landing = wr + hold * a + vr * t_f - 0.5 * G * t_f ** 2 * np.array([0, 0, 1])
        assert np.allclose(landing, wg + (hold + shift) * a, atol=1e-12)


def test_the_release_polynomial_ends_in_the_construction(k, spec, p):
    """The planned joint motion (reference) starts at q0 at rest and meets the release and catch
    states, and the stop phase ends at rest (|q̇|, |q̈| < 1e-9)."""
    S = draws(spec, 10, 4)
    q0 = np.array([k.PARAMS[f"q0_{j}"] for j in range(1, 7)])
    ends = k.reference(np.array([[0.0], [1.0]])[None], S[:, None, :], p)  # (N, 2, 3, 18)
    rel, cat = k.release_state(S, p), k.catch_state(S, p)
    assert np.allclose(ends[:, 0, 0, :6], q0, atol=1e-12) and np.allclose(ends[:, 0, 0, 6:12], 0, atol=1e-12)
    assert np.allclose(ends[:, 1, 0, :12], rel[:, :12], atol=1e-9)
    assert np.allclose(ends[:, 1, 1, :12], cat[:, :12], atol=1e-9)
    assert np.allclose(ends[:, 1, 2, 6:18], 0, atol=1e-9)


def rnea(q, qd, qdd, load=None):
    """Joint torques of the PUMA (standard DH, COM and inertia in frame i) by the Newton–Euler
    recursion in base coordinates, gravity −g e_z; ``load = (m, c6, I6)`` is added to link 6 (mass,
    COM and inertia about that COM in frame 6) by the parallel-axis theorem."""
    mass, com, inertia = list(MASS), [np.array(c, float) for c in COM], [np.diag(i) for i in INERTIA]
    if load is not None:
        m_b, c_b, I_b = load
        m6, c6 = mass[5], com[5]
        m = m6 + m_b
        c = (m6 * c6 + m_b * c_b) / m
        shift = lambda mm, r: mm * (r @ r * np.eye(3) - np.outer(r, r))  # noqa: E731
        inertia[5] = inertia[5] + shift(m6, c6 - c) + I_b + shift(m_b, c_b - c)
        mass[5], com[5] = m, c
    T = frames(q)
    w, dw, acc_o = np.zeros(3), np.zeros(3), np.array([0, 0, G])  # gravity as a base acceleration
    forces, moments, cs = [], [], []
    for i in range(6):
        z, o_prev, o = T[i][:3, 2], T[i][:3, 3], T[i + 1][:3, 3]
        w_new = w + qd[i] * z
        dw_new = dw + qdd[i] * z + qd[i] * np.cross(w, z)
        acc_o = acc_o + np.cross(dw_new, o - o_prev) + np.cross(w_new, np.cross(w_new, o - o_prev))
        w, dw = w_new, dw_new
        R = T[i + 1][:3, :3]
        rc = R @ com[i]
        a_c = acc_o + np.cross(dw, rc) + np.cross(w, np.cross(w, rc))
        I = R @ inertia[i] @ R.T
        forces.append(mass[i] * a_c)
        moments.append(I @ dw + np.cross(w, I @ w))
        cs.append(o + rc)
    tau = np.zeros(6)
    f_next, n_next = np.zeros(3), np.zeros(3)
    for i in range(5, -1, -1):
        o_prev = T[i][:3, 3]
        f = forces[i] + f_next
        n = moments[i] + n_next + np.cross(cs[i] - o_prev, forces[i]) + np.cross(T[i + 1][:3, 3] - o_prev, f_next)
        tau[i] = n @ T[i][:3, 2]
        f_next, n_next = f, n
    return tau


def test_newton_euler_reference_is_the_arm_model(k, spec, p):
    """The recursion here agrees with the generated torques of the interception (no bar): checks
    the reference itself before it is used for the payload."""
    S = draws(spec, 4, 5)
    lam = np.linspace(0, 1, 5)
    ref = k.reference(lam[None, :, None], S[:, None, :], p)
    tau = k.torques(lam[None, :, None], S[:, None, :], p)
    for i in range(len(S)):
        for t in range(len(lam)):
            r = ref[i, t, 1]
            assert np.allclose(rnea(r[:6], r[6:12], r[12:18]), tau[i, t, 1], rtol=1e-9, atol=1e-9)


def test_payload_torque_against_newton_euler_of_the_loaded_arm(k, spec, p):
    """Release (bar at hold along the approach axis) and stop (at hold + shift) phases: the
    generated torques equal the recursion with the bar (a uniform rod, I_t = m L²/12 across,
    I_a = m r²/2 along its axis) merged into link 6."""
    S = draws(spec, 4, 6)
    lam = np.linspace(0, 1, 5)
    ref = k.reference(lam[None, :, None], S[:, None, :], p)
    tau = k.torques(lam[None, :, None], S[:, None, :], p)
    m, L, r = 0.1, 0.2, 0.01
    I_b = np.diag([m * L ** 2 / 12, m * L ** 2 / 12, m * r ** 2 / 2])
    hold, shift = k.PARAMS["hold"], k.PARAMS["shift"]
    for row, offset in ((0, hold), (2, hold + shift)):
        load = (m, np.array([0, 0, offset]), I_b)
        for i in range(len(S)):
            for t in range(len(lam)):
                x = ref[i, t, row]
                expect = rnea(x[:6], x[6:12], x[12:18], load)
                assert np.allclose(expect, tau[i, t, row], rtol=1e-9, atol=1e-9)
                # and the bar's share is not negligible (the check sees it)
                assert np.abs(expect - rnea(x[:6], x[6:12], x[12:18])).max() > 1e-3


def _segment_dense(a, b, n):
    s = np.linspace(0, 1, n)[:, None]
    return a + s * (b - a)


def released_bar(k, s, p):
    """``(c0, v0, a, t_f)``: the bar's centre, velocity and axis as it leaves the hand at the end
    of the planned release phase (the test's FK; velocity by central differences along q̇)."""
    hold = k.PARAMS["hold"]
    t_f = s[list(k.SIGMA).index("t_f")]
    rel_end = k.reference(np.array([[1.0]]), s[None, :], p)[0, 0]
    q, qd = rel_end[:6], rel_end[6:12]
    T = tool(q)
    eps = 1e-6
    c_of = lambda qq: tool(qq)[:3, 3] + hold * tool(qq)[:3, 2]  # noqa: E731
    v0 = (c_of(q + eps * qd) - c_of(q - eps * qd)) / (2 * eps)
    return T[:3, 3] + hold * T[:3, 2], v0, T[:3, 2], t_f


def dense_gap(k, s, p, lam):
    """Independent least distance [m] between the flying bar and every link segment (dense
    samples on both; minus the sampling bound) at t_r + λ t_f, from the test's FK: the bar leaves
    the hand's state at the end of the release phase (reference) and translates under gravity."""
    palm = k.PARAMS["palm"]
    c0, v0, a, t_f = released_bar(k, s, p)
    ref = k.reference(lam[:, None], s[None, :], p)[:, 1, :6]
    L, n = k.PARAMS["L_o"], 201
    gaps = []
    for x, qi in zip(lam, ref):
        dt = x * t_f
        c = c0 + v0 * dt - 0.5 * G * dt ** 2 * np.array([0, 0, 1])
        bar = _segment_dense(c - L / 2 * a, c + L / 2 * a, n)
        Ti = tool(qi)
        segs = skeleton(qi) + [(Ti[:3, 3], Ti[:3, 3] + palm * Ti[:3, 2])]
        best = np.inf
        for sa, sb in segs:
            pts = _segment_dense(sa, sb, n)
            d = np.sqrt(((bar[:, None, :] - pts[None, :, :]) ** 2).sum(-1)).min()
            spacing = max(np.linalg.norm(sb - sa), L) / (n - 1)
            best = min(best, d - spacing)  # the true distance is at least this
        gaps.append(best)
    return np.array(gaps)


@pytest.mark.slow
def test_feasible_tosses_keep_the_bar_off_the_arm(k, p, feasible):
    """Every σ the kernels accept: the dense distance (written here) stays above the two radii
    (no penetration) along the whole flight."""
    ok, _ = feasible
    r_sum = k.PARAMS["r_o"] + k.PARAMS["link_radius"]
    lam = np.linspace(0, 1, 101)
    for s in ok[:8]:
        assert dense_gap(k, s, p, lam).min() > r_sum


@pytest.mark.slow
def test_a_toss_through_the_arm_is_rejected(k, p, feasible):
    """Draws whose bar the dense check finds penetrating a link are rejected by the clearance
    components of Ψ (the kernels' sampled form is conservative), and such draws exist."""
    _, S = feasible
    lam = np.linspace(0, 1, 41)
    r_sum = k.PARAMS["r_o"] + k.PARAMS["link_radius"]
    clear = [i for i, nm in enumerate(k.CONSTRAINTS) if nm.startswith("intercept.clear_")]
    hits = 0
    for s in S[:60]:
        gap = dense_gap(k, s, p, lam) + 2 * k.PARAMS["L_o"] / 200  # the upper side of the dense bound
        if gap.min() < r_sum:
            hits += 1
            psi = k.psi(lam[:, None], s[None, :], p)[:, clear]
            assert np.nanmax(psi) > 0
    assert hits >= 3


def test_feasible_plans_stay_within_the_limits(k, p, feasible):
    """On a dense λ grid (1001 per phase) the accepted σ keep the joints in their limits, the
    speeds and the torques (recomputed by the recursion here, with the bar in the hand) within
    their bounds, and end at rest."""
    ok, _ = feasible
    for s in ok[:4]:
        check_limits_and_rest(k, p, s)


def check_limits_and_rest(k, p, s):
    lo = np.array([k.PARAMS[f"q_min{j}"] for j in range(1, 7)])
    hi = np.array([k.PARAMS[f"q_max{j}"] for j in range(1, 7)])
    qd_max = np.array([k.PARAMS[f"qd_max{j}"] for j in range(1, 7)])
    tau_max = np.array([k.PARAMS[f"tau_max{j}"] for j in range(1, 7)])
    m, L, r = 0.1, 0.2, 0.01
    I_b = np.diag([m * L ** 2 / 12, m * L ** 2 / 12, m * r ** 2 / 2])
    hold, shift = k.PARAMS["hold"], k.PARAMS["shift"]
    lam = np.linspace(0, 1, 1001)
    ref = k.reference(lam[:, None], s[None, :], p)
    q, qd = ref[..., :6], ref[..., 6:12]
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    assert np.all(np.abs(qd) <= qd_max + 1e-9)
    for row, load in ((0, (m, np.array([0, 0, hold]), I_b)), (1, None), (2, (m, np.array([0, 0, hold + shift]), I_b))):
        for x in ref[::50, row]:
            assert np.all(np.abs(rnea(x[:6], x[6:12], x[12:18], load)) <= tau_max + 1e-6)
    assert np.abs(ref[-1, 2, 6:18]).max() < 1e-6


def test_release_separation_and_catch_slip_closed_forms(k, p, feasible):
    """At the release the bar (free: −g e_z) accelerates away from the hand point at its centre
    along a by at least sep_margin (hand acceleration by second differences of the test's FK along
    the planned path); at the catch the jaws' contact points move with the bar (slip below
    slip_max) — the flight from the release state, the hand from the interception's end."""
    ok, _ = feasible
    names = list(k.SIGMA)
    hold, shift, w_o = k.PARAMS["hold"], k.PARAMS["shift"], k.PARAMS["w_o"]
    for s in ok[:6]:
        t_r, t_f = s[names.index("t_r")], s[names.index("t_f")]
        h = 1e-4
        lam = np.array([1 - 2 * h, 1 - h, 1.0])
        ref = k.reference(lam[:, None], s[None, :], p)[:, 0, :6]
        c = np.array([tool(qq)[:3, 3] + hold * tool(qq)[:3, 2] for qq in ref])
        acc_hand = (c[2] - 2 * c[1] + c[0]) / (h * t_r) ** 2  # one-sided: O(h) error
        a = tool(ref[2])[:3, 2]
        rel = a @ (np.array([0, 0, -G]) - acc_hand)
        assert rel > k.PARAMS["sep_margin"] - 1e-2 * G
        # catch: bar from the release end state, hand from the interception's end
        lam2 = np.array([1 - h, 1.0])
        ri = k.reference(lam2[:, None], s[None, :], p)[:, 1, :6]
        Tg = tool(ri[1])
        _, v0, _, _ = released_bar(k, s, p)
        v_bar = v0 - G * t_f * np.array([0, 0, 1])
        for sign in (1, -1):
            contact = Tg[:3, 3] + (hold + shift) * Tg[:3, 2] + sign * w_o / 2 * Tg[:3, 0]
            local = np.linalg.solve(Tg[:3, :3], contact - Tg[:3, 3])
            T1 = tool(ri[0])
            v_hand = (contact - (T1[:3, 3] + T1[:3, :3] @ local)) / (h * t_f)
            assert np.linalg.norm(v_hand - v_bar) < k.PARAMS["slip_max"] + 1e-3


def test_spec_errors_are_located(tmp_path):
    from gen.spec import load_spec
    from gen.spec.base import SpecError

    text = SPEC.read_text()
    cases = [("preset: puma560", "preset: puma600", "preset"),
             ("    hold: 0.2 ", "    hold: -0.2 ", "hold"),
             ("    bar_points: 5 ", "    bar_points: 1 ", "bar_points"),
             ("    wrist_margin: 0.1 ", "    wrist_margin: 1.5 ", "wrist_margin"),
             ("shape: bar", "shape: sphere", "shape"),
             ("    q6_r: [-0.5, 0.5]\n", "", "box"),
             ("    palm: 0.05 ", "    palms: 0.05 ", "palms"),
             ("    q0: [0.0, -0.4, -0.6, 0.0, 1.0, 0.0]", "    q0: [0.0, -0.4, -0.6]", "q0")]
    for old, new, key in cases:
        assert old in text, old
        path = tmp_path / "bad.yaml"
        path.write_text(text.replace(old, new, 1))
        with pytest.raises(SpecError) as err:
            load_spec(path)
        message = str(err.value)
        assert "bad.yaml:" in message and key in message, message


@pytest.mark.slow
def test_an_arm_without_a_spherical_wrist_is_refused():
    from gen.dynamics import DH as Row
    from gen.dynamics import SpatialLink, dh_arm
    from gen.regrasp.wrist import spherical_wrist

    import sympy

    half = sympy.pi / 2  # a PUMA-like arm whose tool sits 0.1 m beyond the wrist centre
    rows = [Row(a=0.0, alpha=half, d=0.5), Row(a=0.4), Row(a=0.0, alpha=-half, d=0.1),
            Row(a=0.0, alpha=half, d=0.4), Row(a=0.0, alpha=-half), Row(a=0.0, d=0.1)]
    arm = dh_arm(rows, [SpatialLink(1.0) for _ in rows])
    with pytest.raises(ValueError, match="spherical wrist"):
        spherical_wrist(arm)


@pytest.mark.slow
def test_skip_plans_seed_0_and_its_plan_is_physical(k, spec, p):
    """SKIP (certified S_max) on the example's box, seed 0: a plan, whose σ* keeps every Ψ ≤ 0 on
    10 000 λ per phase, the bar off the arm by the dense distance here, the limits (Newton–Euler
    torques here) and ends at rest. (Seeds 0–5 from the CLI: README.)"""
    from gen.planners.skip import dense_max, skip

    result = skip(k, spec.lower, spec.upper, p, seed=0)
    assert result.success, result.message
    s = np.asarray(result.sigma, float)
    assert dense_max(k, s, p, points=10_000).max() <= 0
    assert dense_gap(k, s, p, np.linspace(0, 1, 201)).min() > k.PARAMS["r_o"] + k.PARAMS["link_radius"]
    check_limits_and_rest(k, p, s)


def test_skeleton_kernel_is_the_dh_chain(k, spec, p):
    """The capsules' skeleton (dh_chain_points, emitted as ``skeleton``) is the test's DH chain:
    base, o1, o2, o2 + d3 z2, o3, wrist centre; then the hand's tip and the bar's ends."""
    S = draws(spec, 3, 8)
    lam = np.linspace(0, 1, 3)
    sk = k.skeleton(lam[None, :, None], S[:, None, :], p)
    ref = k.reference(lam[None, :, None], S[:, None, :], p)
    hold, shift, palm, L = (k.PARAMS[n] for n in ("hold", "shift", "palm", "L_o"))
    for i in range(len(S)):
        for t in range(len(lam)):
            for row, off in ((0, hold), (2, hold + shift)):
                q = ref[i, t, row, :6]
                pts = sk[i, t, row].reshape(-1, 3)
                chain = [a for a, _ in skeleton(q)] + [skeleton(q)[-1][1]]
                T = tool(q)
                expect = chain + [T[:3, 3] + palm * T[:3, 2]] + [
                    T[:3, 3] + (off + sign * L / 2) * T[:3, 2] for sign in (-1, 1)]
                assert np.allclose(pts, np.array(expect), atol=1e-12)


@pytest.mark.slow
def test_the_spatial_plot_is_written(k, p, feasible, tmp_path):
    from gen.planners.plot import plot_regrasp_spatial

    ok, _ = feasible
    out = tmp_path / "toss.png"
    plot_regrasp_spatial(k, ok[0], p, out, "puma560_regrasp")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000


@pytest.mark.slow
def test_numpy_and_casadi_agree_and_dpsi_is_casadi_ad(k, spec, p):
    """Every kernel: numpy and CasADi agree; ∂Ψ/∂λ equals CasADi's algorithmic derivative of ψ."""
    import casadi as ca

    kc = load_kernels(FOLDER, "casadi")
    S = draws(spec, 4, 9)
    lam = np.random.default_rng(9).uniform(0, 1, 4)
    lam_sx, sigma_sx, p_sx = ca.SX.sym("lam"), ca.SX.sym("sigma", S.shape[1]), ca.SX.sym("p", p.size)
    jac = ca.Function("dpsi_ad", [lam_sx, sigma_sx, p_sx], [ca.jacobian(kc.psi(lam_sx, sigma_sx, p_sx), lam_sx)])
    worst = 0.0
    for i in range(len(S)):
        for name in k.KERNELS:
            f_np, f_ca = getattr(k, name), getattr(kc, name)
            if f_ca.n_in() == 3:
                a, b = f_np(lam[i:i + 1], S[i], p), f_ca(lam[i], S[i], p)
            else:
                a, b = f_np(S[i], p), f_ca(S[i], p)
            b = np.array(b).reshape(a.shape)
            worst = max(worst, np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a))))
        ad = np.array(jac(lam[i], S[i], p)).ravel()
        worst = max(worst, np.max(np.abs(ad - k.dpsi_dlam(lam[i:i + 1], S[i], p)) / np.maximum(1.0, np.abs(ad))))
    assert worst < 1e-9, worst
