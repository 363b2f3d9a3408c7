"""Issue 11: the ``grasp`` kind — spec reading and strata, and each stratum's generated
kernels checked against independent computations (tests/support/rigid.py's rigid-body
rolling and sliding, closed-form rigid-body rotation)."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gen.emit import write_tree_atomic
from gen.pipeline import generate
from gen.runtime import load_kernels
from gen.spec import SpecError, load_spec
from support import rigid

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "four_fingers_sphere.yaml"
R_O, R_F = 4.0, 1.375  # the example's parameters, written here by hand

GOOD = """\
name: g
parameters: {r_o: 4.0, r_f: 1.375}
grasp:
  object: {surface: sphere, radius: r_o}
  fingers:
    - {name: a, surface: sphere, radius: r_f, contact: soft_finger}
    - {name: b, surface: sphere, radius: r_f, contact: soft_finger}
    - {name: c, surface: sphere, radius: r_f, contact: CONTACT}
  torsion: 0.1
  min_contacts: MIN
"""


def spec_text(contact="soft_finger", min_contacts="2"):
    return GOOD.replace("CONTACT", contact).replace("MIN", min_contacts)


def load(tmp_path, text):
    path = tmp_path / "g.yaml"
    path.write_text(text, encoding="utf-8")
    return load_spec(path)


def error(tmp_path, text) -> SpecError:
    with pytest.raises(SpecError) as info:
        load(tmp_path, text)
    return info.value


# -- (a) the spec -------------------------------------------------------------------------

def test_example_strata():
    spec = load_spec(EXAMPLE)
    assert spec.kind == "grasp" and spec.min_contacts == 3
    assert [s.name for s in spec.strata] == ["S_B", "S_a_b_c", "S_a_b_d", "S_a_c_d", "S_b_c_d"]
    assert spec.strata[0].lifted == () and spec.strata[4].lifted == ("a",)


def test_min_contacts_defaults_to_all_but_one_and_two_soft_fingers_may_hold(tmp_path):
    spec = load(tmp_path, spec_text(min_contacts="2"))
    # 1 (S_B) + 3 pairs... plus the three sets of two: C(3,3) + C(3,2) = 4
    assert [s.name for s in spec.strata] == ["S_B", "S_a_b", "S_a_c", "S_b_c"]
    spec = load(tmp_path, spec_text().replace("  min_contacts: 2\n", ""))
    assert spec.min_contacts == 2


def test_a_pair_with_a_point_contact_cannot_hold(tmp_path):
    err = error(tmp_path, spec_text(contact="rolling", min_contacts="2"))
    text = str(err)
    assert text.startswith(f"{tmp_path / 'g.yaml'}:10: grasp.min_contacts: expected a number of contacts "
                           "that can hold the object (at least 3 for these fingers); got 2: the contact "
                           "set {a, c} would be allowed"), text
    assert "point contacts with friction (c)" in text and "raise min_contacts to 3" in text


def test_one_soft_finger_cannot_hold(tmp_path):
    err = error(tmp_path, spec_text(min_contacts="1"))
    assert (err.line, err.key_path) == (10, "grasp.min_contacts")
    assert "a single soft finger cannot hold an object" in str(err)


@pytest.mark.parametrize("old, new, line, key_path, expected", [
    ("min_contacts: 2", "min_contacts: 4", 10, "grasp.min_contacts", "at most the number of fingers (3)"),
    ("min_contacts: 2", "min_contacts: two", 10, "grasp.min_contacts", "a number of fingers in contact"),
    ("min_contacts: 2", "min_contact: 2", 10, "grasp.min_contact", "one of the keys"),
    ("contact: soft_finger}\n    - {name: b", "contact: soft}\n    - {name: b", 6, "grasp.fingers[0].contact",
     "one of rolling, soft_finger"),
    ("name: b,", "name: a,", 7, "grasp.fingers[1].name", "a finger name not used by another finger"),
    ("  min_contacts: 2", "  friction: -1\n  min_contacts: 2", 10, "grasp.friction", "a friction coefficient"),
    ("  torsion: 0.1", "  torsion: 0", 9, "grasp.torsion", "a torsion coefficient"),
    ("  torsion: 0.1\n", "", 3, "grasp", "a 'torsion' key (required in a grasp with soft fingers (a, b"),
])
def test_located_errors(tmp_path, old, new, line, key_path, expected):
    text = spec_text()
    assert old in text
    err = error(tmp_path, text.replace(old, new, 1))
    assert (err.line, err.key_path) == (line, key_path), str(err)
    assert expected in err.expected, str(err)


def test_gait_keys_default_and_are_read(tmp_path):
    import sympy

    spec = load(tmp_path, spec_text())
    assert (spec.station_angle, spec.lift_height, spec.segment_angle) == (30, sympy.Rational(1, 10), 3)
    spec = load(tmp_path, spec_text() + "  station_angle: 40\n  lift_height: r_f / 10\n  segment_angle: 30\n")
    assert float(spec.station_angle) == 40 and float(spec.segment_angle) == 30
    assert str(spec.lift_height) == "r_f/10"


@pytest.mark.parametrize("line_text, key_path, expected", [
    ("station_angle: 90", "grasp.station_angle", "an angle in degrees in (0, 90)"),
    ("station_angle: 0", "grasp.station_angle", "an angle in degrees in (0, 90)"),
    ("station_angle: -10", "grasp.station_angle", "the stations' angle from ±axis"),
    ("station_angle: r_q", "grasp.station_angle", "unknown symbol 'r_q'"),
    ("lift_height: 0", "grasp.lift_height", "a lift height > 0"),
    ("lift_height: -r_f", "grasp.lift_height", "a lift height > 0"),
    ("segment_angle: 30.5", "grasp.segment_angle", "an angle in degrees in (0, 30]"),
    ("segment_angle: 0", "grasp.segment_angle", "an angle in degrees in (0, 30]"),
])
def test_gait_keys_located_errors(tmp_path, line_text, key_path, expected):
    err = error(tmp_path, spec_text() + f"  {line_text}\n")
    assert (err.line, err.key_path) == (11, key_path), str(err)
    assert expected in str(err), str(err)


def test_fewer_than_two_fingers(tmp_path):
    text = spec_text().split("    - {name: b")[0] + "  min_contacts: 1\n"
    err = error(tmp_path, text)
    assert err.key_path == "grasp.fingers" and "at least two fingers" in err.expected


# -- (b) the kernels of each stratum ----------------------------------------------------------

@pytest.fixture(scope="module")
def k(tmp_path_factory):
    root = tmp_path_factory.mktemp("grasp")
    result = generate(EXAMPLE, ("numpy",))
    write_tree_atomic(root / result.name, result.files)
    return load_kernels(root / result.name)


def test_module_carries_the_gait_keys_and_fingertip_radii(k):
    """The example's grasp.station_angle/lift_height/segment_angle (30°, 0.1, 3°) and its
    fingertip radius r_f = 1.375, as the generated module's GAIT and FINGERTIP_RADII."""
    assert k.GAIT == {"station_angle_deg": 30.0, "lift_height": 0.1, "segment_angle_deg": 3.0}
    assert k.FINGERTIP_RADII == {f: R_F for f in FINGERS}


FINGERS = "abcd"
# Initial contact coordinates (u_f, v_f, u_o, v_o, ψ) per finger, hand-picked off the poles.
ETA0 = {"a": [0.2, 0.1, 0.3, 0.0, 0.4], "b": [-0.1, 0.3, -0.2, 1.6, -0.6],
        "c": [0.3, -0.2, 0.4, 3.0, 1.0], "d": [0.0, 0.4, -0.3, -1.7, 0.2]}


def initial_state(k):
    x = np.zeros(len(k.STATE))
    for i, f in enumerate(FINGERS):
        x[5 * i:5 * i + 5] = ETA0[f]
    x[k.STATE.index("q_w")] = 1.0
    return x


def smooth_inputs(t, m, seed):
    rng = np.random.default_rng(seed)
    amp, freq, phase = rng.uniform(-1, 1, m), rng.uniform(0.5, 3, m), rng.uniform(0, 6, m)
    return np.where(np.abs(amp) < 0.3, np.sign(amp) * 0.3, amp) * np.sin(freq * t + phase)


def relative_twist(labels, u, finger):
    """(v_x, v_y, ω_x, ω_y, ω_z) of ``finger`` from a stratum's labelled inputs."""
    slot = {"v_x": 0, "v_y": 1, "omega_x": 2, "omega_y": 3, "omega_z": 4}
    twist = np.zeros(5)
    for label, value in zip(labels, u):
        name, _, owner = label.rpartition("_")
        if owner == finger and name in slot:
            twist[slot[name]] = value
    return twist


@pytest.mark.slow
@pytest.mark.parametrize("stratum", ["S_B", "S_b_c_d"])
def test_every_finger_rolls_or_slides_as_a_rigid_body(k, stratum):
    """Integrate the stratum's fields with smooth inputs together with each fingertip's pose
    relative to the object, driven by the same relative twist (tests/support/rigid.py): in
    contact (rolling, no v) and lifted at zero gap (eq. (9): sliding v_x, v_y too), the contact
    points coincide, the normals oppose and ψ is the frame angle, to integration tolerance."""
    labels = k.STRATA[stratum]["inputs"]
    m = len(labels)
    fields = getattr(k, f"vector_fields_{stratum}")
    finger, obj = rigid.sphere(R_F), rigid.sphere(R_O)
    poses = [rigid.initial_pose(finger, obj, np.array(ETA0[f])) for f in FINGERS]
    x0 = initial_state(k)
    lift = [labels.index(f"v_z_{f}") for f in k.STRATA[stratum]["lifted"]]

    def u_of(t):
        u = smooth_inputs(t, m, seed=11)
        u[lift] = 0.0  # stay at zero gap: eq. (9) is the motion of the facing point there
        return u

    def ode(t, y):
        x, u = y[:len(x0)], u_of(t)
        out = [fields(x) @ u]
        for i, f in enumerate(FINGERS):
            R, p = y[len(x0) + 12 * i:len(x0) + 12 * i + 9].reshape(3, 3), y[len(x0) + 12 * i + 9:len(x0) + 12 * i + 12]
            dR, dp = rigid.rigid_rhs(obj, x[5 * i:5 * i + 5], R, p, relative_twist(labels, u, f))
            out += [dR.ravel(), dp]
        return np.concatenate(out)

    y0 = np.concatenate([x0] + [np.concatenate([R.ravel(), p]) for R, p in poses])
    sol = solve_ivp(ode, (0.0, 1.2), y0, rtol=1e-10, atol=1e-12, dense_output=True)
    assert sol.success
    for i, f in enumerate(FINGERS):
        assert np.linalg.norm(sol.y[5 * i:5 * i + 5, -1] - x0[5 * i:5 * i + 5]) > 0.02, f
    for t in np.linspace(0, 1.2, 9):
        y = sol.sol(t)
        for i, f in enumerate(FINGERS):
            base = len(x0) + 12 * i
            errors = rigid.contact_errors(finger, obj, y[5 * i:5 * i + 5], y[base:base + 9].reshape(3, 3),
                                          y[base + 9:base + 12])
            assert max(errors) < 1e-7, f"{stratum}, finger {f} at t={t:.2f}: {errors}"


def test_in_contact_fingers_have_only_their_models_inputs(k):
    """Soft fingers: no relative ω_z (torsion is resisted) and no sliding in contact; a lifted
    finger has eq. (9)'s five relative velocities and its gap rate."""
    assert k.STRATA["S_B"]["inputs"][6:8] == ["omega_x_a", "omega_y_a"]
    assert not any(label.startswith(("v_x", "v_y", "v_z", "omega_z_")) for label in k.STRATA["S_B"]["inputs"])
    assert k.STRATA["S_b_c_d"]["inputs"][6:12] == ["v_x_a", "v_y_a", "omega_x_a", "omega_y_a", "omega_z_a", "v_z_a"]


def test_shared_columns_agree_across_strata_and_lift_is_the_gap(k):
    rng = np.random.default_rng(2)
    x = initial_state(k) + 0.1 * rng.standard_normal(len(k.STATE))
    bottom = dict(zip(k.STRATA["S_B"]["inputs"], np.moveaxis(k.vector_fields_S_B(x), -1, 0)))
    lifted = dict(zip(k.STRATA["S_b_c_d"]["inputs"], np.moveaxis(k.vector_fields_S_b_c_d(x), -1, 0)))
    for label in ("omega_x_a", "omega_y_a", "omega_x_b", "omega_po_z", "v_po_x"):
        np.testing.assert_allclose(bottom[label], lifted[label], rtol=1e-13, atol=1e-15)
    e = np.zeros(len(k.STATE))
    e[k.STATE.index("h_a")] = 1.0
    np.testing.assert_array_equal(lifted["v_z_a"], e)
    np.testing.assert_array_equal(k.lift_fields(x)[:, 0], e)
    # the object's twist moves the pose only
    for label in ("v_po_x", "omega_po_y"):
        assert not np.any(bottom[label][:24])


def test_object_twist_moves_the_pose_as_a_rigid_body(k):
    """Constant ω: q(t) = q0 ⊗ (cos(|ω|t/2), sin(|ω|t/2) ω/|ω|); constant v (ω = 0):
    p(t) = p0 + R(q0) v t — closed forms, written here."""
    labels = k.STRATA["S_B"]["inputs"]
    x0 = initial_state(k)
    q0 = np.array([np.cos(0.35), np.sin(0.35) * 0.6, 0.0, np.sin(0.35) * 0.8])
    iq = k.STATE.index("q_w")
    x0[iq:iq + 4] = q0
    w, v, T = np.array([0.3, -0.5, 0.9]), np.array([0.2, 0.7, -0.4]), 1.7

    def run(u):
        sol = solve_ivp(lambda t, x: k.vector_fields_S_B(x) @ u, (0, T), x0, rtol=1e-12, atol=1e-13)
        return sol.y[:, -1]

    u = np.zeros(len(labels))
    u[labels.index("omega_po_x"):labels.index("omega_po_x") + 3] = w
    angle = np.linalg.norm(w) * T
    dq = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * w / np.linalg.norm(w)])
    a, b = q0, dq
    expected = np.array([a[0] * b[0] - a[1:] @ b[1:], *(a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:]))])
    np.testing.assert_allclose(run(u)[iq:iq + 4], expected, atol=1e-10)
    u = np.zeros(len(labels))
    u[:3] = v
    qw, qv = q0[0], q0[1:]
    R0 = (qw**2 - qv @ qv) * np.eye(3) + 2 * np.outer(qv, qv) + 2 * qw * rigid.hat(qv)
    np.testing.assert_allclose(run(u)[iq + 4:iq + 7], R0 @ v * T, atol=1e-10)


def test_a_pair_that_cannot_roll_is_located_under_grasp(tmp_path):
    from gen.pipeline import build_module

    text = spec_text().replace("{name: b, surface: sphere, radius: r_f,", "{name: b, surface: cylinder, radius: r_f,")
    text = text.replace("object: {surface: sphere, radius: r_o}", "object: {surface: plane}")
    spec = load(tmp_path, text)
    with pytest.raises(SpecError) as info:
        build_module(spec)
    assert (info.value.line, info.value.key_path) == (7, "grasp.fingers[1]"), str(info.value)
    assert "curvature sum" in info.value.expected
