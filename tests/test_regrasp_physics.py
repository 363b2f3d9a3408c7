"""The regrasp plan is physical (issue 12, point 1): the object keeps clear of every link from
the release to the catch, it separates from the palm at the release, the jaws close on it
without slip, and the arm comes to rest within its limits.

Independent references written here, never taken from gen.regrasp: a planar arm's forward
kinematics and its first two time derivatives in closed form, the object's free flight
from the hand's release state, a dense sampled distance between the object's capsule and
the links' capsules (points along each segment against the other segment, by a clip
formula), and the rigid-body velocity of the object's material at the jaw's contact points.
The kernels are the committed goldens of examples/planar3r_regrasp.yaml (loading them is fast).
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from gen.planners.skip import adaptive_check, dense_max, skip
from gen.runtime import load_kernels
from gen.spec import load_spec

EXAMPLE = ROOT / "examples" / "planar3r_regrasp.yaml"
GOLDEN = ROOT / "generated" / "planar3r_regrasp"


@pytest.fixture(scope="module")
def k():
    return load_kernels(GOLDEN)


@pytest.fixture(scope="module")
def box():
    r = load_spec(EXAMPLE).regrasp
    return np.array(r.lower), np.array(r.upper)


@pytest.fixture(scope="module")
def plan(k, box):
    result = skip(k, *box, seed=0, max_iterations=20)
    assert result.success, result.message
    return result


def P(k):
    return dict(k.PARAMS)


def index(k, name):
    return list(k.SIGMA).index(name)


# ---------------------------------------------------------------- independent geometry

def arm_points(k, q):
    """Chain points (T, 4, 2): base, joints 2 and 3, and the palm point (``palm`` behind the
    jaw centre along the last link); and the jaw centre and hand angle."""
    p = P(k)
    lengths = np.array([p["l1"], p["l2"], p["l3"]])
    theta = np.cumsum(q, axis=-1)
    e = np.stack([np.cos(theta), np.sin(theta)], axis=-1)                # (T, 3, 2)
    joints = np.concatenate([np.zeros(q.shape[:-1] + (1, 2)), np.cumsum(lengths[:, None] * e, axis=-2)], axis=-2)
    palm = joints[..., 3, :] - p["palm"] * e[..., 2, :]
    return np.concatenate([joints[..., :3, :], palm[..., None, :]], axis=-2), joints[..., 3, :], theta[..., 2]


def hand_kinematics(k, q, qd, qdd):
    """Jaw centre position, velocity, acceleration (T, 2) and angle, rate (T,) in closed form:
    x = Σ l_i cos θ_i, ẋ = −Σ l_i sin θ_i θ̇_i, ẍ = −Σ l_i (sin θ_i θ̈_i + cos θ_i θ̇_i²)."""
    p = P(k)
    lengths = np.array([p["l1"], p["l2"], p["l3"]])
    th, thd, thdd = (np.cumsum(a, axis=-1) for a in (q, qd, qdd))
    c, s = np.cos(th), np.sin(th)
    pos = np.stack([(lengths * c).sum(-1), (lengths * s).sum(-1)], -1)
    vel = np.stack([-(lengths * s * thd).sum(-1), (lengths * c * thd).sum(-1)], -1)
    acc = np.stack([-(lengths * (s * thdd + c * thd ** 2)).sum(-1), (lengths * (c * thdd - s * thd ** 2)).sum(-1)], -1)
    return pos, vel, acc, th[..., 2], thd[..., 2]


def segment_distance(points, a, b):
    """Distance of points (..., M, 2) to the segments [a, b] (..., 2) (clip formula)."""
    u = (b - a)[..., None, :]
    w = points - a[..., None, :]
    t = np.clip((w * u).sum(-1) / np.maximum((u * u).sum(-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(w - t[..., None] * u, axis=-1)


def flight_and_arm(k, sigma, n_times=2000):
    """The object's flight from the hand's release state (T, 2 centre, θ) and the arm's chain
    points (T, 4, 2) at n_times uniform times of [t_r, t_g]."""
    p = P(k)
    t_r, t_f = sigma[index(k, "t_r")], sigma[index(k, "t_f")]
    ref_r = k.reference(np.ones(1), sigma)[0]
    pos_r, vel_r, _, phi_r, om_r = hand_kinematics(k, ref_r[:3], ref_r[3:6], ref_r[6:9])
    s = np.linspace(0.0, t_f, n_times)
    centre = pos_r + vel_r * s[:, None] + np.array([0.0, -p["g"] / 2]) * s[:, None] ** 2
    theta = phi_r + om_r * s
    q = k.reference((s / t_f)[:, None], sigma)[:, 1, :3]
    points, _, _ = arm_points(k, q)
    return centre, theta, points


def min_gap(k, sigma, samples=101, n_times=2000):
    """Dense sampled gap (T,) between the flying object's capsule and the links' capsules:
    ``samples`` points along each segment against the other segment, minus both radii."""
    p = P(k)
    centre, theta, points = flight_and_arm(k, sigma, n_times)
    axis = np.stack([-np.sin(theta), np.cos(theta)], -1)
    a_o, b_o = centre + p["L_o"] / 2 * axis, centre - p["L_o"] / 2 * axis
    f = np.linspace(0.0, 1.0, samples)[None, :, None]
    obj_pts = a_o[:, None] + f * (b_o - a_o)[:, None]
    gaps = []
    for j in range(3):
        a, b = points[:, j], points[:, j + 1]
        link_pts = a[:, None] + f * (b - a)[:, None]
        d = np.minimum(segment_distance(obj_pts, a, b).min(-1), segment_distance(link_pts, a_o, b_o).min(-1))
        gaps.append(d - p["r_o"] - p["r_link"])
    return np.min(gaps, axis=0)


# ---------------------------------------------------------------- collision

@pytest.mark.slow
def test_the_plan_keeps_clear_of_every_link_in_flight(k, plan):
    p = P(k)
    gap = min_gap(k, plan.sigma)
    assert gap.min() >= p["clearance"] * (1 - 1e-9), gap.min()
    # the clearance kernel (a plotting output) agrees with the sampled gap
    lam = np.linspace(0.0, 1.0, 2000)[:, None]
    np.testing.assert_allclose(k.clearance(lam, plan.sigma).min(axis=-1), gap, atol=2e-3)


@pytest.mark.slow
def test_every_accepted_sample_keeps_clear(k, plan):
    for sigma in plan.feasible[:10]:
        assert min_gap(k, sigma, n_times=600).min() >= P(k)["clearance"] * (1 - 1e-9)


@pytest.mark.slow
def test_colliding_samples_are_rejected_by_the_kernels(k, box):
    """σ whose object the dense check finds inside a link are infeasible by the clearance
    kernels, and a palm moved onto the jaw centre (the held bar inside link 3) is too."""
    rng = np.random.default_rng(5)
    sigma = rng.uniform(*box, (300, box[0].size))
    names = np.array(k.CONSTRAINTS)
    clear = np.char.find(names, ".clear_") >= 0
    lam = np.linspace(0.0, 1.0, 600)[:, None]
    hits = 0
    for s in sigma:
        gap = min_gap(k, s, samples=61, n_times=600)
        values = k.psi(lam, s)[:, clear]
        if not np.all(np.isfinite(values)):
            continue
        if gap.min() < -1e-3:     # penetration by more than 1 mm
            hits += 1
            assert values.max() > 0
            assert not adaptive_check(k, s).feasible[0]
        if values.max() <= -1e-3:  # the kernels say clear: the dense check agrees
            assert gap.min() >= P(k)["clearance"] * (1 - 1e-9)
    assert hits > 20  # the box does hold colliding samples
    p = P(k)
    p["palm"] = 0.0
    values = k.psi(np.zeros((1, 1)), sigma[:20], np.array(list(p.values())))
    assert np.all(values[:, clear].max(axis=-1) > 0)


# ---------------------------------------------------------------- release and catch

def test_release_separation_against_the_closed_form(k, box):
    """ρ̈_x = e_x(φ) · ((0, −g) − a_hand) at t_r, with a_hand from the closed-form FK; and the
    object's position in the hand frame just after the release follows ρ̈_x h²/2."""
    p = P(k)
    rng = np.random.default_rng(6)
    sigma = rng.uniform(*box, (40, box[0].size))
    names = list(k.CONSTRAINTS)
    col = names.index("event.release_separation")
    for s in sigma:
        ref = k.reference(np.ones(1), s)[0]
        _, _, acc, phi, _ = hand_kinematics(k, ref[:3], ref[3:6], ref[6:9])
        expected = np.cos(phi) * -acc[0] + np.sin(phi) * (-p["g"] - acc[1])
        value = k.psi(np.zeros(1), s)[col]
        np.testing.assert_allclose(p["a_sep"] - p["g"] * value, expected, rtol=1e-8, atol=1e-8)
        # the object's x in the hand frame just after t_r: ρ(h) = ρ̈ h²/2 + ρ⃛ h³/6 + …, so
        # (8 ρ(h) − ρ(2h))/(2 h²) = ρ̈ − ρ⁗ h²/6 + …
        t_f = s[index(k, "t_f")]
        h = 1e-4

        def rho_x(dt):
            bar = k.flight(np.array([dt / t_f]), s)
            pos, _, _, phi_h, _ = hand_kinematics(k, *np.split(k.reference(np.array([dt / t_f]), s)[1], 3))
            return np.cos(phi_h) * (bar[0] - pos[0]) + np.sin(phi_h) * (bar[1] - pos[1])
        np.testing.assert_allclose((8 * rho_x(h) - rho_x(2 * h)) / (2 * h ** 2), expected, rtol=1e-3, atol=1e-3)


def contact_slip(k, s):
    """Relative velocities (2, 2) of the jaw contact points p ± (w_o/2) e_x(φ) and the object's
    material there at t_g, from the hand's planned motion and the object's flight."""
    p = P(k)
    ref = k.reference(np.zeros(1), s)[2]          # the stop phase starts at the catch
    pos, vel, _, phi, om_h = hand_kinematics(k, ref[:3], ref[3:6], ref[6:9])
    bar = k.flight(np.ones(1), s)
    c, v_c, om_o = bar[:2], bar[3:5], bar[5]
    out = []
    for sign in (1, -1):
        d = sign * p["w_o"] / 2 * np.array([np.cos(phi), np.sin(phi)])
        r = pos + d - c
        out.append(vel + om_h * np.array([-d[1], d[0]]) - (v_c + om_o * np.array([-r[1], r[0]])))
    return np.array(out)


def test_catch_slip_against_the_rigid_body_velocity(k, box):
    p = P(k)
    rng = np.random.default_rng(7)
    sigma = rng.uniform(*box, (40, box[0].size))
    names = list(k.CONSTRAINTS)
    cols = [names.index("event.catch_slip1"), names.index("event.catch_slip2")]
    for s in sigma:
        slip = contact_slip(k, s)
        values = k.psi(np.zeros(1), s)[cols]
        np.testing.assert_allclose(values, (slip ** 2).sum(-1) / p["slip_max"] ** 2 - 1, rtol=1e-7, atol=1e-7)
        # the catch velocity is built on the material point: no slip up to rounding
        assert np.abs(slip).max() < 1e-9
    # a spinning object caught with the paper's eq. (2) literally (the hand moving with the
    # object's centre) slips by |ω| |ζ_xy| at both contacts: a closed form
    omega = rng.uniform(-8, 8)
    zeta = np.array([p["zeta_x"], p["zeta_y"]])
    v_c = np.array([0.4, -1.1])
    for phi in (0.0, 0.7):
        R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
        pos = np.zeros(2)
        c = pos + R @ zeta
        for sign in (1, -1):
            d = sign * p["w_o"] / 2 * R[:, 0]
            r = pos + d - c
            slip = v_c + omega * np.array([-d[1], d[0]]) - (v_c + omega * np.array([-r[1], r[0]]))
            np.testing.assert_allclose(np.linalg.norm(slip), abs(omega) * np.linalg.norm(zeta), rtol=1e-12)


# ---------------------------------------------------------------- the stop

@pytest.mark.slow
def test_the_plan_ends_at_rest_within_the_limits(k, plan):
    p = P(k)
    s = plan.sigma
    end = k.reference(np.ones(1), s)[2]
    assert np.abs(end[3:6]).max() < 1e-6 and np.abs(end[6:9]).max() < 1e-6
    lam = np.linspace(0.0, 1.0, 5000)[:, None]
    ref = k.reference(lam, s)[:, 2]
    tau = k.torques(lam, s)[:, 2]
    for j in range(3):
        assert np.all(np.abs(tau[:, j]) <= p[f"tau_max{j + 1}"])
        assert np.all(np.abs(ref[:, 3 + j]) <= p[f"qd_max{j + 1}"])
        assert np.all((ref[:, j] >= p[f"q_min{j + 1}"]) & (ref[:, j] <= p[f"q_max{j + 1}"]))
    # the hand and the object stay above the floor while stopping (closed-form FK)
    pos, _, _, phi, _ = hand_kinematics(k, ref[:, :3], ref[:, 3:6], ref[:, 6:9])
    assert np.all(pos[:, 1] >= p["y_floor"])
    assert dense_max(k, s)[0] <= 0.0


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_seeds_0_to_5_find_a_plan(k, box, seed):
    result = skip(k, *box, seed=seed, max_iterations=0)
    assert result.success, result.message
    assert np.all(dense_max(k, result.feasible) <= 0.0)
