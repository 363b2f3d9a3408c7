"""Montana's equations (generated kernels) against an independent rigid-body rolling simulation.

The generated ODE for the contact coordinates η = (α_f, α_o, ψ) is integrated together with
the finger's pose (R, p), driven by the same relative twist. If the equations are right, the
contact points coincide, the normals oppose and the frames keep the angle ψ, for all time,
to integration tolerance — and the material points in contact have zero relative velocity.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gen.runtime import load_kernels
from support import rigid

ROOT = Path(__file__).resolve().parents[1]

CASES = {
    # name: (finger chart, object chart, initial η, sign of the inputs for the rigid motion)
    "sphere_on_sphere": (rigid.sphere(0.5), rigid.sphere(1.0), [0.3, -0.2, 0.1, 0.4, 0.7], -1),
    "sphere_on_plane": (rigid.plane(), rigid.sphere(1.0), [0.2, -0.3, 0.3, -0.5, 1.1], +1),
    "ellipsoid_on_plane": (rigid.plane(), rigid.ellipsoid(1.0, 0.8, 0.6), [0.0, 0.1, 0.4, 0.6, -0.8], +1),
    "torus_on_plane": (rigid.plane(), rigid.torus(1.0, 0.3), [0.1, 0.0, 0.3, 0.5, 0.4], +1),
    "harmonic_on_plane": (rigid.plane(), rigid.radial(rigid.seed000_radius), [0.0, 0.0, 0.4, 0.3, 0.2], +1),
}


def _inputs(t, m, seed):
    """Smooth, seeded input signals u(t) in INPUTS order."""
    rng = np.random.default_rng(seed)
    amp, freq, phase = rng.uniform(-1, 1, m), rng.uniform(0.5, 3, m), rng.uniform(0, 6, m)
    return 0.6 * amp * np.sin(freq * t + phase)


def _twist(k, u):
    """Map the module's INPUTS to (v_x, v_y, ω_x, ω_y, ω_z)."""
    twist = np.zeros(5)
    slot = {"v_x": 0, "v_y": 1, "omega_x": 2, "omega_y": 3, "omega_z": 4}
    for name, value in zip(k.INPUTS, u):
        twist[slot[name]] = value
    return twist


@pytest.mark.parametrize("name", sorted(CASES))
def test_generated_contact_equations_roll_without_slipping(name):
    k = load_kernels(ROOT / "generated" / name)
    finger, obj, eta0, sign = CASES[name]
    R0, p0 = rigid.initial_pose(finger, obj, np.array(eta0))
    assert max(rigid.contact_errors(finger, obj, np.array(eta0), R0, p0)) < 1e-8
    m = len(k.INPUTS)

    def ode(t, y):
        eta, R, p = y[:5], y[5:14].reshape(3, 3), y[14:]
        u = _inputs(t, m, seed=7)
        deta = k.rhs(eta, u)
        dR, dp = rigid.rigid_rhs(obj, eta, R, p, sign * _twist(k, u))
        return np.concatenate([deta, dR.ravel(), dp])

    y0 = np.concatenate([eta0, R0.ravel(), p0])
    sol = solve_ivp(ode, (0.0, 1.5), y0, rtol=1e-10, atol=1e-12, dense_output=True)
    assert sol.success
    moved = np.linalg.norm(sol.y[:5, -1] - sol.y[:5, 0])
    assert moved > 0.05, "the inputs should move the contact noticeably"
    for t in np.linspace(0, 1.5, 16):
        y = sol.sol(t)
        eta, R, p = y[:5], y[5:14].reshape(3, 3), y[14:]
        gap, normal, frame = rigid.contact_errors(finger, obj, eta, R, p)
        assert gap < 1e-6, f"{name}: contact points separate by {gap:.2e} at t={t:.2f}"
        assert normal < 1e-6, f"{name}: normals fail to oppose by {normal:.2e} at t={t:.2f}"
        assert frame < 1e-6, f"{name}: contact angle ψ drifts by {frame:.2e} at t={t:.2f}"


@pytest.mark.parametrize("name", ["sphere_on_sphere", "harmonic_on_plane"])
def test_material_points_in_contact_have_zero_relative_velocity(name):
    """Velocity of the finger's material point at the contact, by finite differences of the
    integrated pose (the object is fixed): zero for rolling without slipping."""
    k = load_kernels(ROOT / "generated" / name)
    finger, obj, eta0, sign = CASES[name]
    R0, p0 = rigid.initial_pose(finger, obj, np.array(eta0))
    m = len(k.INPUTS)

    def ode(t, y):
        eta, R, p = y[:5], y[5:14].reshape(3, 3), y[14:]
        u = _inputs(t, m, seed=3)
        dR, dp = rigid.rigid_rhs(obj, eta, R, p, sign * _twist(k, u))
        return np.concatenate([k.rhs(eta, u), dR.ravel(), dp])

    sol = solve_ivp(ode, (0.0, 1.0), np.concatenate([eta0, R0.ravel(), p0]),
                    rtol=1e-11, atol=1e-13, dense_output=True)
    dt = 1e-4
    for t in (0.3, 0.6, 0.9):
        y = sol.sol(t)
        eta, R, p = y[:5], y[5:14].reshape(3, 3), y[14:]
        body_point = R.T @ (obj(eta[2], eta[3]) - p)
        later, earlier = sol.sol(t + dt), sol.sol(t - dt)
        pos = lambda s: s[5:14].reshape(3, 3) @ body_point + s[14:]
        velocity = (pos(later) - pos(earlier)) / (2 * dt)
        speed = np.linalg.norm(_twist(k, _inputs(t, m, 3))[2:])
        assert np.linalg.norm(velocity) < 1e-6 * max(1.0, speed)


@pytest.mark.parametrize("wrong", ["opposite sign", "object frame"])
def test_a_wrong_convention_is_detected(wrong):
    """The check can fail: driving the rigid motion with the opposite sign, or with the
    twist expressed in the object's frame, separates the bodies — so passing above is
    evidence about the generated equations, not a tautology."""
    k = load_kernels(ROOT / "generated" / "sphere_on_sphere")
    finger, obj, eta0, sign = CASES["sphere_on_sphere"]
    R0, p0 = rigid.initial_pose(finger, obj, np.array(eta0))

    def ode(t, y):
        eta, R, p = y[:5], y[5:14].reshape(3, 3), y[14:]
        u = _inputs(t, 2, seed=7)
        if wrong == "opposite sign":
            dR, dp = rigid.rigid_rhs(obj, eta, R, p, -sign * _twist(k, u))
        else:
            frame = np.column_stack(rigid.gauss_frame(obj, eta[2], eta[3]))
            dR, dp = rigid.rigid_rhs(obj, eta, R, p, sign * _twist(k, u), frame)
        return np.concatenate([k.rhs(eta, u), dR.ravel(), dp])

    sol = solve_ivp(ode, (0.0, 1.5), np.concatenate([eta0, R0.ravel(), p0]), rtol=1e-10, atol=1e-12)
    y = sol.y[:, -1]
    gap, normal, _ = rigid.contact_errors(finger, obj, y[:5], y[5:14].reshape(3, 3), y[14:])
    assert max(gap, normal) > 1e-2


SLIDING_SPEC = """
name: slide_check
parameters: {r_f: 0.4}
object: {surface: torus, major_radius: 1.0, minor_radius: 0.3}
fingers:
  - {name: f, surface: sphere, radius: r_f, contact: rolling, sliding: true}
  - {name: g, surface: plane, contact: soft_finger}
"""


def test_twist_and_sliding_directions_and_two_fingers(tmp_path):
    """ω_z and the sliding velocities v_x, v_y (finger f), and a second finger's block."""
    from gen.emit import write_tree_atomic
    from gen.pipeline import generate

    spec = tmp_path / "slide_check.yaml"
    spec.write_text(SLIDING_SPEC)
    result = generate(spec, ("numpy",))
    write_tree_atomic(tmp_path / "out", result.files)
    k = load_kernels(tmp_path / "out")
    assert k.STATE == ("u_f", "v_f", "u_o_f", "v_o_f", "psi_f", "x_g", "y_g", "u_o_g", "v_o_g", "psi_g")
    assert k.INPUTS == ("omega_x_f", "omega_y_f", "omega_z_f", "v_x_f", "v_y_f", "omega_x_g", "omega_y_g")
    cases = [(rigid.sphere(0.4), rigid.torus(1.0, 0.3), slice(0, 5), slice(0, 5)),
             (rigid.plane(), rigid.torus(1.0, 0.3), slice(5, 10), slice(5, 7))]
    eta0 = np.array([0.2, 0.3, 0.1, -0.4, 0.5, 0.3, -0.2, -0.3, 0.2, 1.2])
    poses = [rigid.initial_pose(f, o, eta0[rows]) for f, o, rows, _ in cases]

    def ode(t, y):
        eta = y[:10]
        u = _inputs(t, 7, seed=11)
        rates = [k.rhs(eta, u)]
        for (f, o, rows, cols), i in zip(cases, range(2)):
            R, p = y[10 + 12 * i:19 + 12 * i].reshape(3, 3), y[19 + 12 * i:22 + 12 * i]
            names = [n.rsplit("_", 1)[0] for n in k.INPUTS[cols]]
            twist = np.zeros(5)
            for n, value in zip(names, u[cols]):
                twist[{"v_x": 0, "v_y": 1, "omega_x": 2, "omega_y": 3, "omega_z": 4}[n]] = value
            dR, dp = rigid.rigid_rhs(o, eta[rows], R, p, twist)
            rates += [dR.ravel(), dp]
        return np.concatenate(rates)

    y0 = np.concatenate([eta0] + [np.concatenate([R.ravel(), p]) for R, p in poses])
    sol = solve_ivp(ode, (0.0, 1.0), y0, rtol=1e-10, atol=1e-12)
    assert sol.success
    y = sol.y[:, -1]
    for (f, o, rows, _), i in zip(cases, range(2)):
        R, p = y[10 + 12 * i:19 + 12 * i].reshape(3, 3), y[19 + 12 * i:22 + 12 * i]
        assert max(rigid.contact_errors(f, o, y[:10][rows], R, p)) < 1e-6
