"""Throwing (examples/throw_ball.yaml, gen/throw, gen/planners/throw.py): closed forms written here.

- a solid ball rolling on a rail that spins at a constant ω in a horizontal plane:
  (m + I/d²) ÿ = m ω² y, so y = y₀ cosh(κ ω t) with κ = √(5d²/(5d² + 2a²)) (√(5/7) for one
  contact line, d = a), to 1e-9 relative;
- the release event against a ball in a spinning drum, whose normal force falls to zero at a
  closed-form time;
- free flight against the ballistic closed form;
- along the example's arm motion, Newton's and Euler's laws in the world frame, by finite
  differences of the ball's world trajectory (independent of the hand-frame derivation);
- the numpy and CasADi kernels agree; the hand pose's rates are its finite differences.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gen.planners import throw as T
from gen.runtime import load_kernels

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "generated" / "throw_ball"


@pytest.fixture(scope="module")
def k():
    return load_kernels(FOLDER)


@pytest.fixture(scope="module")
def kc():
    return load_kernels(FOLDER, "casadi")


def params(k, **values):
    p = dict(k.PARAMS)
    for name, value in values.items():
        assert name in p, name
        p[name] = value
    return np.array(list(p.values()), float)


def hand(acc=(0, 0, 0), omega=(0, 0, 0), omegad=(0, 0, 0), grav=(0, 0, 0)):
    return np.array([*acc, *omega, *omegad, *grav], float)


def rolling_factor(a, spacing):
    """κ of y = y₀ cosh(κ ω t): (m + I/d²) ÿ = m ω² y with I = 2/5 m a², d² = a² − spacing²/4."""
    d2 = a * a - spacing * spacing / 4
    return math.sqrt(5 * d2 / (5 * d2 + 2 * a * a))


@pytest.mark.parametrize("spacing", [0.0, 0.03])
def test_ball_on_a_spinning_rail_follows_cosh(k, spacing):
    a, omega, y0 = 0.03, 7.0, 0.02
    p = params(k, ball_radius=a, finger_spacing=spacing)
    kappa = rolling_factor(a, spacing)
    if spacing == 0:
        assert kappa == pytest.approx(math.sqrt(5 / 7), rel=1e-15)
    # The rail turns about the pads' normal z' (vertical), gravity presses the ball on it.
    model = T.fixed_hand_model(k, hand(omega=(0, 0, omega), grav=(0, 0, -9.81)), p)
    end = 0.5
    rolled = T.roll(model, [0.0], y0, end, finger_length=1e9)
    assert rolled.cause == ("end of motion",)
    t = np.linspace(0, end, 101)
    y = rolled.sol(t)[0]
    exact = y0 * np.cosh(kappa * omega * t)
    assert np.max(np.abs(y / exact - 1)) < 1e-9
    # On the horizontal rail the normal force is the ball's weight.
    forces = k.ball_in_hand(np.stack([y, rolled.sol(t)[1]], axis=-1), hand(omega=(0, 0, omega), grav=(0, 0, -9.81)), p)
    assert np.allclose(forces[:, 3], 0.05 * 9.81, rtol=1e-12)


def test_release_time_in_a_spinning_drum(k):
    """A ball pressed onto a pad at distance R from an axis x' it turns about at ω < 0: the
    axis is at +R z', so a' = (0, 0, ω² R); with d = a (spacing 0), y = y₀ cosh(κ|ω|t) and
    N = m ω² (R − d) + 2 m ω ẏ = m ω² ((R − d) − 2 κ y₀ sinh(κ|ω|t)): zero at
    t* = asinh((R − d)/(2 κ y₀)) / (κ|ω|)."""
    a, omega, R, y0 = 0.03, -6.0, 0.5, 0.01
    p = params(k, ball_radius=a, finger_spacing=0.0)
    kappa = math.sqrt(5 / 7)
    t_star = math.asinh((R - a) / (2 * kappa * y0)) / (kappa * abs(omega))
    model = T.fixed_hand_model(k, hand(acc=(0, 0, omega ** 2 * R), omega=(omega, 0, 0), grav=(-9.81, 0, 0)), p)
    opens = np.array([0.0, 0.013, 0.1])   # the hand is the same at every time: each trial shifts by its opening
    rolled = T.roll(model, opens, y0, 5.0, finger_length=1e9)
    assert rolled.cause == ("normal force",) * 3
    assert np.max(np.abs(rolled.t_release - (opens + t_star))) < 1e-9
    y_star = y0 * math.cosh(kappa * abs(omega) * t_star)
    assert np.allclose(rolled.x_release[:, 0], y_star, rtol=1e-9)


def test_fingertip_and_opening_events(k):
    """The same drum: with fingers shorter than the rolling distance to t*, the ball leaves at
    the fingertip when y₀ cosh(κ|ω|t) = L; with the pad facing outward (a' reversed) N < 0 at
    once and the ball leaves at the opening."""
    a, omega, R, y0, L = 0.03, -6.0, 0.5, 0.01, 0.02
    p = params(k, ball_radius=a, finger_spacing=0.0)
    kappa = math.sqrt(5 / 7)
    model = T.fixed_hand_model(k, hand(acc=(0, 0, omega ** 2 * R), omega=(omega, 0, 0)), p)
    rolled = T.roll(model, [0.0], y0, 5.0, finger_length=L)
    assert rolled.cause == ("fingertip",)
    assert abs(rolled.t_release[0] - math.acosh(L / y0) / (kappa * abs(omega))) < 1e-9
    outward = T.fixed_hand_model(k, hand(acc=(0, 0, -omega ** 2 * R), omega=(omega, 0, 0)), p)
    assert T.roll(outward, [0.2], y0, 5.0, finger_length=L).cause == ("at opening",)


def test_one_throw_at_a_time_is_the_batched_throw(k):
    """One throw per call (the kernel's one-point path) against the same throws integrated
    together: the same causes and hits, release times within the integrators' tolerance."""
    opens = k.THROW["open"] + np.array([-0.02, -0.004, 0.0, 0.003, 0.03])
    batch = T.throws(k, opens)
    for i, t in enumerate(opens):
        one = T.throws(k, [t])
        assert one.rolled.cause[0] == batch.rolled.cause[i]
        assert bool(one.hit[0]) == bool(batch.hit[i])
        assert abs(one.rolled.t_release[0] - batch.rolled.t_release[i]) < 1e-10
        np.testing.assert_allclose(one.flight.position[0], batch.flight.position[i], rtol=0, atol=1e-8)


def test_free_flight_is_ballistic():
    rng = np.random.default_rng(3)
    n = 20
    position = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-0.1, 0.1, n)])
    velocity = np.column_stack([rng.uniform(1, 6, n), rng.uniform(-3, 5, n), rng.uniform(-0.2, 0.2, n)])
    g = np.array([0.0, -9.81, 0.0])
    flight = T.fly(position, velocity, g, 3.0)
    t = (3.0 - position[:, 0]) / velocity[:, 0]
    assert np.max(np.abs(flight.t - t)) < 1e-9
    expected = position + velocity * t[:, None] + 0.5 * g * t[:, None] ** 2
    assert np.max(np.abs(flight.position - expected)) < 1e-9
    assert np.max(np.abs(flight.velocity - (velocity + g * t[:, None]))) < 1e-9
    backwards = T.fly(position[:1], -velocity[:1], g, 3.0)
    assert np.isnan(backwards.t[0])


def test_rolling_obeys_newton_and_euler_in_the_world_frame(k):
    """Along the example's throw: m r̈ = R F′ + m g and I Ω̇ = d F′_t, where r and Ω (the
    ball's spin) come from ball_world and are differentiated numerically — a check of the
    hand-frame equations (apparent forces, rolling) by the inertial frame's."""
    c = k.THROW
    rolled = T.roll(T.kernel_model(k), [c["open"]], c["start"], c["duration"], c["finger_length"])
    assert rolled.cause == ("normal force",)
    m, a, s, g = (k.PARAMS[n] for n in ("ball_mass", "ball_radius", "finger_spacing", "g"))
    d = math.sqrt(a * a - s * s / 4)
    inertia = 0.4 * m * a * a
    h = 1e-4
    for frac in (0.2, 0.5, 0.8):
        tau = frac * (rolled.t_release[0] - c["open"])
        taus = tau + h * np.arange(-2, 3)
        x = rolled.sol(taus).T                                     # (5, 2)
        world = k.ball_world((c["open"] + taus)[:, None], x)       # (5, 7)
        weights = np.array([-1, 16, -30, 16, -1]) / (12 * h * h)   # 4th-order second difference
        accel = weights @ world[:, :3]
        spin_rate = (np.array([1, -8, 0, 8, -1]) / (12 * h)) @ world[:, 6]
        t0 = c["open"] + tau
        force = k.contact_forces([t0], x[2])
        phi = k.hand_pose([t0])[2]
        e_y = np.array([math.cos(phi), math.sin(phi), 0.0])
        e_z = np.array([-math.sin(phi), math.cos(phi), 0.0])
        e_x = np.array([0.0, 0.0, 1.0])
        world_force = force[0] * e_x + force[1] * e_y + force[2] * e_z
        assert np.allclose(m * accel, world_force + m * np.array([0, -g, 0]), rtol=0, atol=2e-6)
        assert inertia * spin_rate == pytest.approx(d * force[1], abs=2e-7)


def test_hand_pose_rates_are_its_derivatives(k):
    t = np.linspace(0.05, 0.55, 7)
    h = 1e-5
    pose = lambda s: k.hand_pose(s[:, None])  # noqa: E731
    d1 = (pose(t + h) - pose(t - h)) / (2 * h)
    P = pose(t)
    assert np.allclose(d1[:, 0], P[:, 3], atol=1e-7) and np.allclose(d1[:, 1], P[:, 4], atol=1e-7)
    assert np.allclose(d1[:, 3], P[:, 5], atol=1e-6) and np.allclose(d1[:, 4], P[:, 6], atol=1e-6)
    assert np.allclose(d1[:, 2], P[:, 7], atol=1e-7) and np.allclose(d1[:, 7], P[:, 8], atol=1e-6)
    # the composed kernels equal the generic ball_in_hand fed with hand_motion
    x = np.array([0.03, 0.4])
    composed = k.rhs(t[:, None], x)
    generic = k.ball_in_hand(x, k.hand_motion(t[:, None]))
    assert np.allclose(composed[:, 1], generic[:, 0], rtol=1e-13, atol=1e-12)
    assert np.allclose(k.contact_forces(t[:, None], x), generic[:, 1:], rtol=1e-13, atol=1e-12)


def test_numpy_and_casadi_kernels_agree(k, kc):
    rng = np.random.default_rng(5)
    worst = 0.0
    for p in (params(k), params(k, ball_radius=0.04, finger_spacing=0.05, dth=2.0, l2=0.4)):
        for _ in range(8):
            t = rng.uniform(0, 0.6, 1)
            x = rng.uniform([-0.05, -2.0], [0.15, 2.0])
            hv = rng.uniform(-30, 30, 12)
            cases = {"ball_in_hand": (x, hv), "hand_motion": (t,), "hand_pose": (t,), "rhs": (t, x),
                     "contact_forces": (t, x), "ball_world": (t, x)}
            for name, args in cases.items():
                a = getattr(k, name)(*args, p)
                b = np.array(getattr(kc, name)(*args, p)).reshape(a.shape)
                worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a)))))
    assert worst < 1e-12, worst


def test_kernels_do_not_import_sympy():
    import subprocess
    import sys

    code = ("import sys; from gen.runtime import load_kernels; import gen.planners.throw as T; "
            f"k = load_kernels({str(FOLDER)!r}); T.throws(k, [k.THROW['open']]); "
            "assert 'sympy' not in sys.modules, 'sympy imported'")
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
