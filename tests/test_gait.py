"""Issue 11: gait plans on the generated four-finger kernels (gen/planners/gait.py, nhgen gait).

References: the target orientation is the hand-written quaternion (cos θ/2, sin θ/2 · axis)
of the palm-frame rotation (the object starts at the identity); the nominal contact
coordinates at the goal are the hand-written sphere chart inverted at the station directions
turned into the object's frame; at least three fingers in contact is read from each step's
stratum; gaps are read from the simulated states; the lifted fingers' clearance is the distance
of the fingertip sphere's centre to the object, minimised over the object's hand-written chart,
less the tip radius; force-closure margins are recomputed exactly at the plan's states.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from gen.planners.closure import grasp_margin
from gen.planners.gait import GaitError, initial_state, plan_gait, stations
from gen.runtime import load_kernels

pytestmark = pytest.mark.slow  # builds/derives for seconds per test: the full tier only

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "four_fingers_sphere.yaml"
LIFT = 0.1  # the stated clearance of a lifted finger (the example's grasp.lift_height)
R_O, R_F = 4.0, 1.375  # examples/four_fingers_sphere.yaml
STATION = np.radians(30.0)  # its grasp.station_angle


def ball(u, v, r=R_O):
    return r * np.array([np.cos(u) * np.cos(v), -np.cos(u) * np.sin(v), np.sin(u)])


def nominal_goal(axis, degrees):
    """(N, 2) object coordinates (u, v) of the points facing the stations after the turn: the
    station d seen in the turned object's frame is Rot(−θ·axis) d (Rodrigues, written here)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    th = -np.radians(degrees)
    out = []
    for d in stations(a, 4, STATION):
        b = d * np.cos(th) + np.cross(a, d) * np.sin(th) + a * (a @ d) * (1 - np.cos(th))
        out.append((np.arcsin(b[2]), np.arctan2(-b[1], b[0])))
    return np.array(out)


@pytest.fixture(scope="module")
def k():
    return load_kernels(ROOT / "generated" / "four_fingers_sphere")


def rotation_error(q, axis, degrees):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    half = np.radians(degrees) / 2
    target = np.array([np.cos(half), *(np.sin(half) * axis)])
    # angle of q⁻¹ ⊗ target, computed as the angle between the two unit quaternions
    c = abs(float(np.dot(q / np.linalg.norm(q), target)))
    s = np.sqrt(max(0.0, 1 - c * c))
    return 2 * np.arctan2(s, c)


def check_plan(k, plan, axis, degrees):
    iq = k.STATE.index("q_w")
    assert rotation_error(plan.final[iq:iq + 4], axis, degrees) < 1e-6
    gaps = [k.STATE.index(f"h_{f}") for f in k.FINGERS]
    for step, before, after in zip(plan.steps, plan.states[:-1], plan.states[1:]):
        contacts = k.STRATA[step.stratum]["contacts"]
        assert len(contacts) >= 3
        for f, i in zip(k.FINGERS, gaps):
            if f in contacts and step.kind != "lift":
                assert abs(after[i]) < 1e-9 and abs(before[i]) < 1e-9 or step.kind == "lower"
            if step.kind == "slide" and f == step.finger:
                assert before[i] >= LIFT - 1e-12 and after[i] >= LIFT - 1e-12  # clears the object
    assert all(abs(plan.final[i]) < 1e-12 for i in gaps)  # every finger back in contact
    assert plan.worst_margin > 0.05 and plan.min_contacts == 3
    # fingertip spheres apart: centres on the normal at r_o + r_f + h (hand-written chart); the
    # plan's value is a minimum over more states (inside the steps too), so at most this one
    tips = min(float(np.linalg.norm(ball(x[5 * i + 2], x[5 * i + 3], R_O + R_F + x[gaps[i]])
                                    - ball(x[5 * j + 2], x[5 * j + 3], R_O + R_F + x[gaps[j]]))) - 2 * R_F
               for x in plan.states for i in range(4) for j in range(i + 1, 4))
    assert 0 < plan.fingertip_distance <= tips + 1e-12 and plan.fingertip_distance > tips - 1e-2
    lifted = {step.finger for step in plan.steps if step.kind == "lift"}
    assert lifted == set(k.FINGERS)  # every finger gaits
    goal = nominal_goal(axis, degrees)
    for i in range(4):  # the object coordinates end on the nominal path's end (v modulo 2π)
        u, v = plan.final[5 * i + 2], plan.final[5 * i + 3]
        assert abs(u - goal[i, 0]) < 1e-9 and abs(np.angle(np.exp(1j * (v - goal[i, 1])))) < 1e-9
        # α_f and ψ are held by the nominal path
        np.testing.assert_allclose(plan.final[[5 * i, 5 * i + 1, 5 * i + 4]], plan.x0[[5 * i, 5 * i + 1, 5 * i + 4]],
                                   atol=1e-9)


def test_gait_60_degrees_about_minus1_1_1(k):
    plan = plan_gait(k, [-1, 1, 1], np.radians(60))
    check_plan(k, plan, [-1, 1, 1], 60)
    assert plan.contact_error < 1e-9 and plan.contact_error_along < 5e-3
    lifts = sum(1 for step in plan.steps if step.kind == "lift")  # flows grouped by stratum
    assert lifts <= 3 * len(k.FINGERS) * (plan.segments + plan.correction_passes)


@pytest.mark.slow
def test_gait_180_degrees_about_z(k):
    plan = plan_gait(k, [0, 0, 1], np.pi)
    check_plan(k, plan, [0, 0, 1], 180)
    assert plan.contact_error < 1e-9


@pytest.mark.slow
def test_gait_two_full_turns_about_x(k):
    plan = plan_gait(k, [1, 0, 0], 4 * np.pi)
    check_plan(k, plan, [1, 0, 0], 720)


def test_a_gait_that_would_lose_force_closure_is_refused(k):
    x0 = initial_state(k, [0, 0, 1])
    for i in range(4):  # every contact in one cap: three of them cannot hold the ball
        x0[5 * i + 2], x0[5 * i + 3] = 1.2, i * np.pi / 2
    with pytest.raises(GaitError, match="force closure lost at the start"):
        plan_gait(k, [0, 0, 1], np.radians(30), x0=x0)


def cap_state(k, polar):
    """Every contact at ``polar`` from +z, 90° apart in azimuth (the object at the identity)."""
    x = np.zeros(len(k.STATE))
    x[k.STATE.index("q_w")] = 1.0
    for i, d in enumerate(cap(polar)):
        x[5 * i + 2], x[5 * i + 3] = np.arcsin(d[2]), np.arctan2(-d[1], d[0])
    return x


def cap(polar):
    return np.array([[np.sin(polar) * np.cos(t), np.sin(polar) * np.sin(t), np.cos(polar)]
                     for t in np.arange(4) * np.pi / 2 + 0.3])


def test_a_gait_that_loses_force_closure_on_the_way_is_refused(k):
    """A start in force closure (contacts 60° from +z) whose stations lie in a smaller cap
    (45°): the gait carries the contacts into the cap, where four contacts no longer hold the
    ball, and the plan is refused during a step, not at the start."""
    x0 = cap_state(k, np.radians(60))
    assert min(grasp_margin(k, x0, s) for s in k.STRATA) > 0.03
    assert grasp_margin(k, cap_state(k, np.radians(45)), "S_B") <= 0
    with pytest.raises(GaitError, match=r"force closure lost during step \d+ \((roll|slide|lift|lower) on S_"):
        plan_gait(k, [0, 0, 1], np.radians(6), x0=x0, directions=cap(np.radians(45)), segments=2)


@pytest.fixture(scope="module")
def plan_6(k):
    """A 6° gait about (−1, 1, 1): planned once, read by the two tests below."""
    return plan_gait(k, [-1, 1, 1], np.radians(6))


def test_force_closure_bounds_hold_at_every_state_of_a_plan(k, plan_6):
    """The planner's per-step margin is a lower bound of the exact margin at each step's end
    (recomputed here), and not a vacuous one."""
    plan = plan_6
    exact = [grasp_margin(k, x, step.stratum) for step, x in zip(plan.steps, plan.states[1:])]
    bounds = plan.margins[:len(plan.steps)]
    assert all(b <= e + 1e-12 for b, e in zip(bounds, exact))
    assert plan.worst_margin > 0.5 * min(exact) > 0
    assert plan.closure_samples > 4 * plan.closure_hulls  # most states are bounded, not hulled


def test_lifted_fingers_clear_the_object_on_the_offset_surface(k, plan_6):
    """Every sampled state of every slide: the fingertip sphere's centre, placed along the
    object's normal at gap h from the facing point, is at least LIFT from the object's surface
    offset by the tip radius — the distance minimised over the chart by scipy, not read from h."""
    from scipy.optimize import minimize

    plan = plan_6
    assert plan.clearance == pytest.approx(LIFT, abs=1e-12)
    worst, slides = np.inf, 0
    for step, before, after in zip(plan.steps, plan.states[:-1], plan.states[1:]):
        if step.kind != "slide":
            continue
        slides += 1
        i = list(k.FINGERS).index(step.finger)
        for x in (before, after):
            u, v, h = x[5 * i + 2], x[5 * i + 3], x[k.STATE.index(f"h_{step.finger}")]
            centre = ball(u, v, R_O + R_F + h)  # outward normal of a ball centred at the origin
            gap = minimize(lambda w: np.sum((ball(*w) - centre) ** 2), [u + 0.05, v - 0.05],
                           method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14}).fun
            worst = min(worst, np.sqrt(gap) - R_F)
    assert slides > 10 and worst >= LIFT - 1e-6


def test_cli_writes_plan_json(tmp_path, capsys):
    import cli

    out = tmp_path / "plan.json"
    assert cli.main(["gait", str(EXAMPLE), "--rotate=-1,1,1:60", "--out", str(out), "-q"]) == 0
    text = capsys.readouterr().out
    assert "four_fingers_sphere: gait turning the object 60° about (-1, 1, 1)" in text
    data = json.loads(out.read_text())
    for key in ("spec", "kind", "axis", "angle_rad", "segments", "lift_height", "state_names", "x0", "final",
                "target_quaternion", "orientation_error_rad", "contact_error", "worst_force_closure_margin",
                "min_contacts", "steps"):
        assert key in data, key
    assert data["kind"] == "gait" and data["min_contacts"] == 3 and data["orientation_error_rad"] < 1e-6
    assert {s["kind"] for s in data["steps"]} == {"move", "roll", "lift", "slide", "lower"}


@pytest.mark.parametrize("rotate", ["z", "w:30", "0,0,0:30", "z:0", "z:abc"])
def test_cli_refuses_a_bad_rotation(rotate, capsys):
    import cli

    with pytest.raises(SystemExit) as info:
        cli.main(["gait", str(EXAMPLE), f"--rotate={rotate}"])
    assert info.value.code == 2
    assert "--rotate" in capsys.readouterr().err


def test_gait_refuses_a_spec_of_another_kind(capsys):
    import cli

    assert cli.main(["gait", str(ROOT / "examples" / "sphere_on_sphere.yaml"), "--rotate=z:30", "-q"]) == 2
    assert "is a rolling spec: `nhgen gait` does not apply" in capsys.readouterr().err


def test_fingers_in_contact_keep_contact_along_a_plan_as_rigid_bodies(k):
    """Every in-contact fingertip's pose relative to the object, integrated as a rigid body
    (tests/support/rigid.py) from the relative twists of the plan's steps, stays in contact
    with the object (gap, normals, ψ) along a 20° plan — independent of the contact equations.
    A lifted finger is placed afresh at its new contact when it is lowered (it flew there)."""
    from scipy.integrate import solve_ivp

    from gen.planners.strata import stratum_field
    from support import rigid

    plan = plan_gait(k, [-1, 1, 1], np.radians(20))
    finger, obj = rigid.sphere(1.375), rigid.sphere(4.0)
    x = plan.x0.copy()
    poses = {f: rigid.initial_pose(finger, obj, x[5 * i:5 * i + 5]) for i, f in enumerate(k.FINGERS)}
    slot = {"omega_x": 2, "omega_y": 3}
    worst = 0.0
    for step, expected in zip(plan.steps, plan.states[1:]):
        if step.kind not in ("move", "roll"):  # the in-contact fingers do not move relative to the object
            x = expected
            if step.kind == "lower":  # the free-flying fingertip is placed at its new contact
                i = list(k.FINGERS).index(step.finger)
                poses[step.finger] = rigid.initial_pose(finger, obj, x[5 * i:5 * i + 5])
            continue
        twists = {f: np.zeros(5) for f in k.FINGERS}
        for label, value in step.inputs.items():
            name, _, owner = label.rpartition("_")
            if owner in twists and name in slot:
                twists[owner][slot[name]] = value
        G = stratum_field(k, step.stratum, step.inputs)
        n = len(x)

        def ode(t, y):
            out = [G(y[:n])]
            for i, f in enumerate(k.FINGERS):
                R, p = y[n + 12 * i:n + 12 * i + 9].reshape(3, 3), y[n + 12 * i + 9:n + 12 * i + 12]
                dR, dp = rigid.rigid_rhs(obj, y[5 * i:5 * i + 5], R, p, twists[f])
                out += [dR.ravel(), dp]
            return np.concatenate(out)

        y0 = np.concatenate([x] + [np.concatenate([poses[f][0].ravel(), poses[f][1]]) for f in k.FINGERS])
        y = solve_ivp(ode, (0, step.duration), y0, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
        x = y[:n]
        np.testing.assert_allclose(x, expected, atol=1e-9)  # the plan's own simulation
        for i, f in enumerate(k.FINGERS):
            R, p = y[n + 12 * i:n + 12 * i + 9].reshape(3, 3), y[n + 12 * i + 9:n + 12 * i + 12]
            poses[f] = (R, p)
            gap, normal, frame = rigid.contact_errors(finger, obj, x[5 * i:5 * i + 5], R, p)
            worst = max(worst, gap)
            assert normal < 1e-7 and frame < 1e-7, (step, f)
    assert worst < 1e-9, worst


@pytest.mark.slow
def test_gait_plot_draws_the_fingertip_paths_on_the_object(k, tmp_path):
    """The 3-D panel's paths are the contact points on the object's surface (|p| = r_o for the
    ball, whatever the state), dotted exactly where the finger is lifted."""
    mpimg = pytest.importorskip("matplotlib.image")
    from gen.planners.gait import contact_paths, plot_gait

    plan = plan_gait(k, [0, 0, 1], np.radians(20))
    paths = contact_paths(plan, k)
    X = np.asarray(plan.states)
    for f, (points, lifted) in paths.items():
        assert points.shape == (len(plan.states), 3)
        np.testing.assert_allclose(np.linalg.norm(points, axis=1), k.PARAMS["r_o"], rtol=1e-12)
        assert np.array_equal(lifted, X[:, k.STATE.index(f"h_{f}")] > 0) and lifted.any() and not lifted.all()
        assert np.ptp(points, axis=0).max() > 0.1  # the contact moves over the object
    path = plot_gait(plan, k, tmp_path / "gait.png", "20° about z")
    image = mpimg.imread(path)
    assert image.shape[:2] == (650, 1300)
    assert np.std(image[:, image.shape[1] // 2:, :3]) > 0.02  # the 3-D panel is drawn
