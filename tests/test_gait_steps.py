"""The gait planner's steps on the generated four-finger kernels, one at a time (fast).

References: finite differences of the nominal path; ``gen.planners.ls.nominal_coordinates``
(DOP853 on ``phall_rhs`` along a straight path, the one-finger LS machinery) for the
Chebyshev–Picard CFS integration; exact convex-hull margins (recomputed at every state) for the
force-closure bounds; the closed-form chart for the nominal goal.
"""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from gen.planners import ls
from gen.planners.closure import ClosureWatch, ForceClosureLost, grasp_margin
from gen.planners.gait import (_finger_path, _nominal, finger_view, initial_state, path_coordinates,
                               quat_rot)
from gen.runtime import load_kernels

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def k():
    return load_kernels(ROOT / "generated" / "four_fingers_sphere")


def test_nominal_rates_are_the_derivative_of_the_nominal_values():
    axis = np.array([-1.0, 1, 1]) / np.sqrt(3)
    q0 = np.array([np.cos(0.2), np.sin(0.2), 0.0, 0.0])
    d = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    values, rates = _nominal(axis, np.radians(60), q0, d, 20, 7, 0.0)
    t = np.linspace(0.05, 0.95, 7)
    step = 1e-6
    fd = (values(t + step) - values(t - step)) / (2 * step)
    np.testing.assert_allclose(rates(t), fd, atol=1e-8)
    # at t = 1 of segment 7 the object has turned 8/20 of 60°: the facing point is R(τ)ᵀ d
    th = 8 / 20 * np.radians(60)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = (np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K) @ quat_rot(q0)
    b = R.T @ d
    u, v = values(np.array([1.0]))[0]
    assert u == pytest.approx(np.arcsin(b[2]), abs=1e-13)
    assert np.angle(np.exp(1j * (v - np.arctan2(-b[1], b[0])))) == pytest.approx(0, abs=1e-13)


def test_cfs_coordinates_of_a_path_match_the_ls_machinery(k):
    """h(1) of a straight path of finger b's coordinates: Chebyshev–Picard (the planner) against
    ls.nominal_coordinates (DOP853 on the same phall_rhs, its own fictitious inputs)."""
    view = finger_view(k, "b")
    x = initial_state(k, [0, 0, 1])
    rows = view.rows
    goal = x[rows] + np.array([0.04, -0.03, 0.05, 0.02, -0.06])
    eta, deta, end = _finger_path(x, rows, goal=goal)
    np.testing.assert_allclose(eta(np.array([0.0, 1.0])), [x[rows], goal], atol=1e-15)
    h = path_coordinates(k, view, x, eta, deta)

    def fields(y, p=None, check=True):
        z = np.broadcast_to(x, np.shape(y)[:-1] + x.shape).copy()
        z[..., rows] = y
        return k.finger_fields_b(z, p, check=check)

    five = SimpleNamespace(HALL_BASIS=view.HALL_BASIS, BASIS_INDEX=view.BASIS_INDEX, BASIS=view.BASIS,
                           INPUTS=view.INPUTS, phall_rhs=view.phall_rhs, extended_fields=fields,
                           STATE=tuple(k.STATE[rows]))
    reference = ls.nominal_coordinates(five, x[rows], goal)
    np.testing.assert_allclose(h, reference, atol=1e-12)
    assert np.max(np.abs(h[5:])) > 1e-5  # the brackets' coordinates are not trivially zero


def cap_state(k, polar):
    """Every contact at ``polar`` from +z, 90° apart in azimuth (the object at the identity)."""
    x = np.zeros(len(k.STATE))
    x[k.STATE.index("q_w")] = 1.0
    for i, t in enumerate(np.arange(4) * np.pi / 2 + 0.3):
        x[5 * i + 2], x[5 * i + 3] = np.pi / 2 - polar, -t
    return x


def test_closure_watch_bounds_the_exact_margin_and_refuses_a_lost_grasp(k):
    """The four contacts close in on +z, from 60° to 45° (four contacts in a cap that small
    cannot hold the ball): at every state the watch's bound is at most the exact margin, and it
    raises where the exact margin is <= 0."""
    watch = ClosureWatch(k)
    path = [cap_state(k, polar) for polar in np.radians(np.linspace(60, 45, 80))]
    exact = [grasp_margin(k, x, "S_B") for x in path]
    lost_at = next((i for i, m in enumerate(exact) if m <= 0), None)
    assert lost_at is not None and lost_at > 20
    for x, margin in zip(path[:lost_at], exact):
        assert watch.check(x[None], "S_B") <= margin + 1e-12
    assert watch.exact < lost_at  # some states were bounded without a hull
    with pytest.raises(ForceClosureLost):
        for x in path[lost_at:]:
            watch.check(x[None], "S_B")


def runs(flows, lifted):
    """The maximal runs of consecutive flows on lifted generators (each one lift)."""
    count, up = 0, False
    for i, _ in flows:
        if lifted[i] and not up:
            count += 1
        up = lifted[i]
    return count


@pytest.mark.parametrize("case", ["generic", "no_net_slide", "no_net_roll", "small_brackets"])
def test_grouped_flows_reach_the_coordinates_on_the_generated_cfs_equation(k, case):
    """grouped_flows' closed form, checked by flowing its flows through the generated CFS
    equation (ls.flows_coordinates on phall_rhs_m4): all ten coordinates of degree <= 2 to
    1e-14, with the lifted generators in K separate runs (K lifts) — 2 when the brackets are
    small against the net slide, 3 when the net slide is zero."""
    from gen.planners.motions import grouped_flows

    view = finger_view(k, "c")
    lifted = [":" in label for label in view.INPUTS]
    assert lifted == [False, False, True, True]
    rng = np.random.default_rng(7)
    for _ in range(20):
        h = rng.standard_normal(10) * np.r_[np.ones(4), 0.3 * np.ones(6)]
        if case == "no_net_slide":
            h[2:4] = 0.0
        elif case == "no_net_roll":
            h[0:2] = 0.0
        elif case == "small_brackets":
            h[4:] *= 1e-4
        flows, lifts = grouped_flows(h, view.HALL_BASIS, lifted)
        reached = ls.flows_coordinates(view, [i for i, _ in flows], [t for _, t in flows])
        np.testing.assert_allclose(reached, h, atol=1e-14)
        assert runs(flows, lifted) == lifts
        if case == "no_net_slide":
            assert lifts == 3  # two slides summing to zero cannot span the two sliding directions
        elif case == "small_brackets":
            assert lifts == 2  # the gait's regime: brackets of the order of a segment squared
        else:
            assert lifts in (2, 3)
        assert len(flows) <= 24


def test_grouped_flows_without_slides_and_at_order_one(k):
    """No lifted coordinate needed: no lift; order 1 (degree-one coordinates only): one run of
    each kind, the degree-one coordinates exact."""
    from gen.planners.motions import grouped_flows

    view = finger_view(k, "a")
    lifted = [":" in label for label in view.INPUTS]
    h = np.zeros(10)
    h[[0, 1, 4]] = 0.2, -0.1, 0.03  # rolls and their bracket only
    flows, lifts = grouped_flows(h, view.HALL_BASIS, lifted)
    assert lifts == 0 and not any(lifted[i] for i, _ in flows)
    np.testing.assert_allclose(ls.flows_coordinates(view, [i for i, _ in flows], [t for _, t in flows]), h,
                               atol=1e-15)
    h = np.array([0.2, -0.1, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
    flows, lifts = grouped_flows(h, view.HALL_BASIS, lifted, order=1)
    assert lifts == 1 and runs(flows, lifted) == 1
    reached = ls.flows_coordinates(view, [i for i, _ in flows], [t for _, t in flows])
    np.testing.assert_allclose(reached[:4], h[:4], atol=1e-15)


R_O, R_F = 4.0, 1.375  # examples/four_fingers_sphere.yaml, written here by hand


def ball(u, v, r):
    """The object's chart c = r (cos u cos v, −cos u sin v, sin u), written here: a ball
    centred at the origin, so the outward normal at (u, v) is c / r."""
    return r * np.array([np.cos(u) * np.cos(v), -np.cos(u) * np.sin(v), np.sin(u)])


def tip_distances(x):
    """{(f, g): |c_f − c_g| − 2 r_f}, the centres from the hand-written chart: a fingertip of
    radius r_f touching (or at gap h above) the ball at (u_o, v_o) has its centre on the
    normal, at r_o + r_f + h from the ball's centre."""
    centres = [ball(x[5 * i + 2], x[5 * i + 3], R_O + R_F + x[20 + i]) for i in range(4)]
    return {(f, g): float(np.linalg.norm(centres[i] - centres[j])) - 2 * R_F
            for i, f in enumerate("abcd") for j, g in enumerate("abcd") if i < j}


def test_fingertip_watch_distances_match_the_ball_chart(k):
    from gen.planners.gait import FingertipWatch

    assert list(k.STATE[20:24]) == ["h_a", "h_b", "h_c", "h_d"]
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = initial_state(k, [0, 0, 1])
        x[[2, 3, 7, 8, 12, 13, 17, 18]] += rng.uniform(-0.3, 0.3, 8)
        x[20:24] = rng.uniform(0, 0.3, 4)
        watch = FingertipWatch(k)
        assert watch.check(x, None, all_pairs=True) == pytest.approx(min(tip_distances(x).values()), abs=1e-12)
        expected = min(d for pair, d in tip_distances(x).items() if "b" in pair)
        assert FingertipWatch(k).check(x, "b") == pytest.approx(expected, abs=1e-12)


def test_a_gait_whose_fingertips_collide_is_refused(k):
    """Finger c starts 32° from finger a (tips 0.21 apart by the ball chart) and is sent to a
    station 20° from a's (there the tips would overlap): the plan is refused during a step."""
    from gen.planners.gait import GaitError, plan_gait, sphere_chart, stations

    d = stations([0, 0, 1], 4, np.radians(30))
    a, c = d[0], d[2]
    n = np.cross(a, c) / np.linalg.norm(np.cross(a, c))

    def toward(degrees):
        t = np.radians(degrees)
        return a * np.cos(t) + np.cross(n, a) * np.sin(t)

    x0 = initial_state(k, [0, 0, 1])
    x0[12], x0[13] = sphere_chart(toward(32))
    assert tip_distances(x0)[("a", "c")] == pytest.approx(2 * (R_O + R_F) * np.sin(np.radians(16)) - 2 * R_F)
    assert tip_distances(x0)[("a", "c")] > 0.2
    there = x0.copy()
    there[12], there[13] = sphere_chart(toward(20))
    assert tip_distances(there)[("a", "c")] < 0
    directions = d.copy()
    directions[2] = toward(20)
    with pytest.raises(GaitError, match=r"fingertips a and c collide during step \d+ \((roll|slide|lift|lower) "):
        plan_gait(k, [0, 0, 1], np.radians(6), x0=x0, directions=directions, segments=6)
