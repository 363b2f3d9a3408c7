"""The contact_dynamics kind: located spec errors, and the push_block kernels against closed
forms (the two-link mass matrix and bias written out here) and finite differences."""

import numpy as np
import pytest

from conftest import ROOT
from gen.runtime import load_kernels
from gen.spec import SpecError, load_spec

EXAMPLE = ROOT / "examples" / "push_block.yaml"
FOLDER = ROOT / "generated" / "push_block"


@pytest.fixture(scope="module")
def k():
    return load_kernels(FOLDER)


def _p(k):
    return np.array(list(k.PARAMS.values()))


def _random_state(rng):
    q = rng.uniform([0.2, -2.5], [1.5, -0.5])
    return np.concatenate([q, [1.2, 0.168], rng.normal(size=4)])


def test_spec_reads_the_seed_values():
    spec = load_spec(EXAMPLE)
    c = spec.contact
    assert spec.kind == "contact_dynamics"
    assert c.dt == 0.02 and [l[:2] for l in c.arm.links] == [(1.0, 1.0), (1.0, 1.0)]
    assert c.body.width == c.body.height == 0.336
    assert [(x.name, x.mu) for x in c.contacts] == [("hand_block", 0.6), ("block_floor", 0.2)]
    assert c.arm.q_min == (0.0, None) and c.arm.q_max == (1.6, None)
    assert c.arm.tau_min == (-5.0, -20.0) and c.arm.tau_max == (20.0, 5.0)
    assert c.task.goal == (0.62, 0.3362) and c.task.l == 0.109


@pytest.mark.parametrize("old, new, key_path, expected", [
    ("dt: 0.02 ", "dt: -0.02 ", "contact_dynamics.dt", "a time step > 0"),
    ("face: top", "face: up", "contact_dynamics.contacts[0].face", "one of top, bottom, left, right"),
    ("mu: 0.2}", "mu: -0.2}", "contact_dynamics.contacts[1].mu", "a friction coefficient mu >= 0"),
    ("tau_max: [20, 5]", "tau_max: [20, -30]", "contact_dynamics.arm.tau_max[1]", "tau_min < tau_max for joint 2"),
    ("shape: box ", "shape: ball ", "contact_dynamics.body.shape", "one of box, disc"),
    ("contact: hand_block", "contact: block_floor", "contact_dynamics.task.contact", "one of hand_block"),
    ("    mass: 1.0  ", "    mass: 1.0\n    rotates: true  ", "contact_dynamics.body.rotates", "false for a box"),
])
def test_located_spec_errors(tmp_path, old, new, key_path, expected):
    text = EXAMPLE.read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(SpecError) as err:
        load_spec(bad)
    assert err.value.key_path == key_path
    assert expected in err.value.expected
    line = next(i for i, t in enumerate(bad.read_text().splitlines(), 1) if new.split("\n")[-1].strip() in t)
    assert err.value.line == line


def test_mass_matrix_and_bias_match_the_two_link_closed_form(k):
    rng = np.random.default_rng(0)
    p = _p(k)
    l1, m1, c1, I1, m2, c2, I2, g, mo = 1.0, 1.0, 0.5, 1 / 12, 1.0, 0.5, 1 / 12, 9.81, 1.0
    for _ in range(20):
        x = _random_state(rng)
        q1, q2, _, _, qd1, qd2, _, _ = x
        M11 = I1 + I2 + m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * np.cos(q2))
        M12 = I2 + m2 * (c2**2 + l1 * c2 * np.cos(q2))
        M22 = I2 + m2 * c2**2
        np.testing.assert_allclose(k.mass_matrix(x, p), np.diag([0, 0, mo, mo]) + np.pad(
            [[M11, M12], [M12, M22]], ((0, 2), (0, 2))), rtol=1e-13, atol=1e-14)
        G1 = (m1 * c1 + m2 * l1) * g * np.cos(q1) + m2 * c2 * g * np.cos(q1 + q2)
        G2 = m2 * c2 * g * np.cos(q1 + q2)
        s = m2 * l1 * c2 * np.sin(q2)
        h = [-s * (2 * qd1 * qd2 + qd2**2) + G1, s * qd1**2 + G2, 0.0, mo * g]
        np.testing.assert_allclose(k.bias(x, p), h, rtol=1e-12, atol=1e-12)


def test_contact_rows_are_the_rates_of_the_gap_and_face_coordinate(k):
    """v_n = d gap/dt and, for the hand on the (straight, fixed-orientation) face, v_t = d s/dt:
    central differences along ξ̇ = ν; J̇ν the difference of J(ξ(t)) ν."""
    rng = np.random.default_rng(1)
    p = _p(k)
    eps = 1e-6
    for _ in range(10):
        x = _random_state(rng)
        nu = x[4:]
        plus, minus = x.copy(), x.copy()
        plus[:4] += eps * nu
        minus[:4] -= eps * nu
        v = k.contact_velocity(x, p)
        np.testing.assert_allclose(v, k.contact_jacobian(x, p) @ nu, rtol=1e-13, atol=1e-13)
        dgap = (k.gaps(plus, p) - k.gaps(minus, p)) / (2 * eps)
        ds = (k.face_coordinates(plus, p) - k.face_coordinates(minus, p)) / (2 * eps)
        m = len(k.CONTACTS)  # hand_block, block_floor, then the joint limits q1_min, q1_max
        assert k.CONTACTS == ("hand_block", "block_floor", "q1_min", "q1_max")
        np.testing.assert_allclose(v[:m], dgap, atol=1e-7)
        np.testing.assert_allclose(v[m:m + 2], ds[:2], atol=1e-7)
        np.testing.assert_array_equal(v[m + 2:], 0.0)           # a joint limit has no tangential row
        np.testing.assert_array_equal(v[2:4], [x[4], -x[4]])    # q1_min: +q̇1, q1_max: −q̇1
        dJ = (k.contact_jacobian(plus, p) - k.contact_jacobian(minus, p)) @ nu / (2 * eps)
        np.testing.assert_allclose(k.jdot_nu(x, p), dJ, atol=1e-7)
        J = k.contact_jacobian(x, p)
        np.testing.assert_array_equal(k.jn(x, p), J[:m, :2])
        np.testing.assert_array_equal(k.wt(x, p), J[m:, 2:].T)


def test_delassus_drift_and_step_blocks_against_numeric_linear_algebra(k):
    rng = np.random.default_rng(2)
    p = _p(k)
    dt = k.PARAMS["dt"]
    for _ in range(10):
        x = _random_state(rng)
        tau = rng.normal(size=2) * 5
        M, h, J = k.mass_matrix(x, p), k.bias(x, p), k.contact_jacobian(x, p)
        A = J @ np.linalg.solve(M, J.T)
        force = np.concatenate([tau, [0, 0]]) - h
        a0 = J @ np.linalg.solve(M, force) + k.jdot_nu(x, p)
        np.testing.assert_allclose(k.delassus(x, p), A, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(k.drift(x, tau, p), a0, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(k.step_matrix(x, p), A * dt, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(k.step_vector(x, tau, p), J @ x[4:] + a0 * dt, rtol=1e-11, atol=1e-11)
        F = rng.normal(size=J.shape[0])
        nu_next = x[4:] + dt * np.linalg.solve(M, force + J.T @ F)
        np.testing.assert_allclose(k.velocity_update(x, tau, F, p), nu_next, rtol=1e-11, atol=1e-11)
        # eq. (49): the contact velocity after the update is K F + b, up to the J̇ν Δt² of J(t+Δt)
        np.testing.assert_allclose(J @ nu_next, k.step_matrix(x, p) @ F + k.step_vector(x, tau, p)
                                   - dt * k.jdot_nu(x, p), rtol=1e-10, atol=1e-10)


def _split(k, flat):
    out, start = {}, 0
    for name, shape in k.STEP_BLOCKS:
        size = int(np.prod(shape))
        out[name] = flat[..., start:start + size].reshape(flat.shape[:-1] + tuple(shape))
        start += size
    assert start == flat.shape[-1]
    return out


def test_step_blocks_are_the_single_kernels_in_one_call(k):
    """The fused kernel's blocks against the separate kernels (M⁻¹ against numpy's inverse of
    mass_matrix), at one state and over a batch."""
    rng = np.random.default_rng(5)
    p = _p(k)
    X = np.array([_random_state(rng) for _ in range(6)])
    batch = _split(k, k.step_blocks(X, p))
    for i, x in enumerate(X):
        blocks = _split(k, k.step_blocks(x, p))
        expected = {"Minv": np.linalg.inv(k.mass_matrix(x, p)), "h": k.bias(x, p), "J": k.contact_jacobian(x, p),
                    "Jdot_nu": k.jdot_nu(x, p), "gaps": k.gaps(x, p), "face": k.face_coordinates(x, p),
                    "hand": k.hand(x, p), "hand_jacobian": k.hand_jacobian(x, p), "arm_gravity": k.arm_gravity(x, p)}
        assert set(blocks) == set(expected)
        for name, value in expected.items():
            np.testing.assert_allclose(blocks[name], value, rtol=1e-12, atol=1e-13, err_msg=name)
            np.testing.assert_array_equal(batch[name][i], blocks[name], err_msg=name)


def test_casadi_kernels_agree_with_numpy(k):
    import casadi as ca

    c = load_kernels(FOLDER, "casadi")
    rng = np.random.default_rng(3)
    p = _p(k)
    x, tau, F = _random_state(rng), rng.normal(size=2), rng.normal(size=2 * len(k.CONTACTS))
    for name, args in [("mass_matrix", (x,)), ("bias", (x,)), ("delassus", (x,)), ("drift", (x, tau)),
                       ("step_vector", (x, tau)), ("velocity_update", (x, tau, F)), ("hand", (x,)),
                       ("step_blocks", (x,))]:
        a = np.asarray(getattr(k, name)(*args, p))
        b = np.array(getattr(c, name)(*(ca.DM(list(v)) for v in (*args, p))), float).reshape(a.shape)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12, err_msg=name)


def test_object_matrices_carry_the_reaction_signs(k):
    """Seed 003 eq. (43) prints W_t = [[1, 1], [0, 0]], W_n = [[0, 0], [1, 1]] without signs:
    here the hand pushes the block down (−F_n1) and drags it with −F_t1, the floor pushes up
    (+F_n2) and rubs with +F_t2; the joint limits do not act on the block."""
    x = _random_state(np.random.default_rng(4))
    p = _p(k)
    np.testing.assert_array_equal(k.wn(x, p), [[0, 0, 0, 0], [-1, 1, 0, 0]])
    np.testing.assert_array_equal(k.wt(x, p), [[-1, 1, 0, 0], [0, 0, 0, 0]])
