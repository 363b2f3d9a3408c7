"""Closed forms of Coulomb friction against one time step of generated contact kernels.

Each system is a contact_dynamics spec written here, generated into a temporary folder; the
incline angle, μ and the applied force are run-time parameters (p), so one module serves a
whole sweep. From a consistent state (on the ground, v_n = 0) one Euler step gives the exact
acceleration a = (ν⁺ − ν)/Δt of the constant-force problem:

* block on an incline θ: sticks iff tan θ ≤ μ, else slides down with a = g (sin θ − μ cos θ);
* block on a flat floor pushed by F: friction −min(F, μ m g);
* solid sphere (a disc with I = 2/5 m r²) on an incline: rolls with a = (5/7) g sin θ,
  ω̇ = a/r while μ ≥ (2/7) tan θ; beyond, slides with a = g (sin θ − μ cos θ) and
  ω̇ = μ m g cos θ r / I = (5/2) μ g cos θ / r.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gen.pipeline import generate
from gen.planners.hybrid import step
from gen.planners.lcp import SLIP_NEG, SLIP_POS, STICK
from gen.runtime import load_kernels

G = 9.81
BLOCK = """name: {name}
contact_dynamics:
  dt: 0.01
  gravity: 9.81
  body: {{shape: box, width: 0.2, height: 0.1, mass: 2.0}}
  contacts:
    - {{name: ground, kind: body_on_ground, mu: 0.3, angle: 0.2}}
"""
DISC = """name: disc_incline
contact_dynamics:
  dt: 0.01
  gravity: 9.81
  body: {shape: disc, radius: 0.15, mass: 3.0, rotates: true, inertia: 0.027}
  contacts:
    - {name: ground, kind: body_on_ground, mu: 0.3, angle: 0.2}
"""


def _kernels(tmp_path, name, text):
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(text)
    folder = tmp_path / name
    folder.mkdir()
    for file, body in generate(spec).files.items():
        (folder / file).write_text(body)
    return load_kernels(folder)


@pytest.fixture(scope="module")
def block(tmp_path_factory):
    return _kernels(tmp_path_factory.mktemp("block"), "block_incline", BLOCK.format(name="block_incline"))


@pytest.fixture(scope="module")
def disc(tmp_path_factory):
    return _kernels(tmp_path_factory.mktemp("disc"), "disc_incline", DISC)


def _p(k, **values):
    p = dict(k.PARAMS)
    p.update(values)
    return np.array(list(p.values()))


def _resting(theta, d, nb, speed=0.0):
    """Centre at distance d from the line through the origin with normal (−sin θ, cos θ),
    moving along the line at ``speed`` (downhill < 0); nb body coordinates."""
    n = np.array([-math.sin(theta), math.cos(theta)])
    t = np.array([math.cos(theta), math.sin(theta)])
    pos = np.zeros(nb)
    pos[:2] = d * n
    vel = np.zeros(nb)
    vel[:2] = speed * t
    return np.concatenate([pos, vel]), n, t


def _acceleration(k, x, p):
    x1, report = step(k, x, (), p)
    nb = len(x) // 2
    return (x1[nb:] - x[nb:]) / k.PARAMS["dt"], report


@pytest.mark.parametrize("mu", [0.1, 0.3, 0.7])
def test_block_on_an_incline_sticks_exactly_when_tan_theta_le_mu(block, mu):
    edge = math.atan(mu)
    for theta in [0.0, 0.3 * edge, 0.9 * edge, edge * (1 - 1e-9), edge * (1 + 1e-6), 1.2 * edge, 1.4]:
        if theta >= math.pi / 2:
            continue
        p = _p(block, alpha_ground=theta, mu_ground=mu)
        x, n, t = _resting(theta, 0.05, 2)
        a, report = _acceleration(block, x, p)
        if math.tan(theta) <= mu:
            assert report.modes == (STICK,), theta
            np.testing.assert_allclose(a, 0.0, atol=1e-12)
        else:
            assert report.modes == (SLIP_NEG,), theta  # down the slope: v_t < 0
            assert a @ n == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("mu, theta, speed", [(0.1, 0.4, 0.0), (0.3, 0.5, 0.0), (0.5, 1.0, 0.0), (0.2, 0.6, -0.7),
                                              (0.0, 0.3, 0.0)])
def test_sliding_block_accelerates_at_g_sin_minus_mu_cos(block, mu, theta, speed):
    p = _p(block, alpha_ground=theta, mu_ground=mu)
    x, n, t = _resting(theta, 0.05, 2, speed)
    a, report = _acceleration(block, x, p)
    expected = -G * (math.sin(theta) - mu * math.cos(theta))  # along t (uphill positive)
    assert report.modes == (SLIP_NEG,)
    assert a @ t == pytest.approx(expected, rel=1e-10)
    assert a @ n == pytest.approx(0.0, abs=1e-12)
    assert report.F[0] == pytest.approx(2.0 * G * math.cos(theta), rel=1e-12)  # F_n = m g cos θ


def test_pushed_block_friction_is_min_of_push_and_mu_m_g(block):
    m, mu = 2.0, 0.3
    limit = mu * m * G
    for F in [0.0, 1.0, 0.5 * limit, limit * (1 - 1e-9), limit * (1 + 1e-6), 1.5 * limit, 40.0]:
        p = _p(block, alpha_ground=0.0, mu_ground=mu, f_x=F)
        x, _, _ = _resting(0.0, 0.05, 2)
        a, report = _acceleration(block, x, p)
        friction = report.F[1]  # F_t on the block along +x
        assert friction == pytest.approx(-min(F, limit), rel=1e-12, abs=1e-12)
        assert report.F[0] == pytest.approx(m * G, rel=1e-13)
        assert report.modes == ((STICK,) if F <= limit else (SLIP_POS,))
        assert a[0] == pytest.approx(max(0.0, F - limit) / m, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("theta", [0.1, 0.3, 0.6, 1.0])
def test_solid_sphere_rolls_at_five_sevenths_g_sin_theta_or_slips(disc, theta):
    r, m = 0.15, 3.0
    I = 2 / 5 * m * r**2  # the spec's inertia, 0.027
    assert disc.PARAMS["I_o"] == pytest.approx(I, rel=1e-15)
    edge = 2 / 7 * math.tan(theta)
    for mu in [edge * 3, edge * (1 + 1e-6), edge * (1 - 1e-4), edge * 0.5, 0.0]:
        p = _p(disc, alpha_ground=theta, mu_ground=mu)
        x, n, t = _resting(theta, r, 3)
        a, report = _acceleration(disc, x, p)
        along, spin = a[:2] @ t, a[2]
        if mu >= edge:
            assert report.modes == (STICK,), mu
            assert along == pytest.approx(-5 / 7 * G * math.sin(theta), rel=1e-10)
            assert spin == pytest.approx(5 / 7 * G * math.sin(theta) / r, rel=1e-10)
        else:
            assert report.modes == (SLIP_NEG,), mu
            assert along == pytest.approx(-G * (math.sin(theta) - mu * math.cos(theta)), rel=1e-10)
            assert spin == pytest.approx(mu * m * G * math.cos(theta) * r / I, rel=1e-10, abs=1e-12)
