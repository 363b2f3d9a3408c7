"""Run-time planners: simulate, Lie bracket motions, Lafferriere–Sussmann steering.

Uses the committed generated modules (generated/<name>/numpy_kernels.py) only — no sympy.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gen.planners import (PlannerSingularity, bracket_motion, flows_coordinates, flows_to_segments, hall_trees,
                          nominal_coordinates, parse_tree, phall_coordinates, realize_coordinates,
                          simulate, steer_ls, tree_degree, tree_label)
from gen.runtime import load_kernels

ROOT = Path(__file__).resolve().parents[1]
X0 = np.array([0.1, -0.2, 0.15, 0.3, 0.0])


@pytest.fixture(scope="module")
def kernels():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_kernels(ROOT / "generated" / name)
        return cache[name]
    return get


def independent_endpoint(k, x0, controls, p=None):
    """End state of [(duration, u)] by a plain solve_ivp loop on k.rhs (RK45, not simulate)."""
    x = np.asarray(x0, float)
    for duration, u in controls:
        sol = solve_ivp(lambda t, y: k.rhs(y, u, p), (0.0, duration), x, method="RK45",
                        rtol=1e-10, atol=1e-12)
        assert sol.status == 0
        x = sol.y[:, -1]
    return x


def test_planners_do_not_import_sympy():
    code = ("import sys; import gen.planners; from gen.runtime import load_kernels; "
            "k = load_kernels('generated/sphere_on_sphere'); gen.planners.hall_trees(k); "
            "assert 'sympy' not in sys.modules and 'gen.lie' not in sys.modules, sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_labels_parse_to_hall_trees(kernels):
    k = kernels("chained_form")
    trees = hall_trees(k)
    assert trees[:3] == (0, 1, (0, 1)) and parse_tree("[g2,[g1,g2]]") == (1, (0, 1))
    assert tuple(tree_label(t) for t in trees) == k.HALL_BASIS
    assert [tree_degree(t) for t in trees] == [1, 1, 2, 3, 3, 4, 4, 4]


# ---------------------------------------------------------------------------- simulate


def test_simulate_segments_batch_and_callable(kernels):
    k = kernels("chained_form")
    x0 = np.array([0.1, -0.2, 0.3, 0.05])
    controls = [(0.5, [1.0, 0.0]), (0.25, [0.0, -2.0]), (0.0, [5.0, 5.0]), (0.5, [-1.0, 0.0])]
    traj = simulate(k, x0, controls)
    # closed form for the chained system
    x = x0.copy()
    for d, (u1, u2) in controls:
        x2 = x[1] + u2 * d
        x3 = x[2] + u1 * (x[1] * d + u2 * d * d / 2)
        x4 = x[3] + u1 * (x[2] * d + u1 * (x[1] * d * d / 2 + u2 * d ** 3 / 6))
        x = np.array([x[0] + u1 * d, x2, x3, x4])
    assert np.allclose(traj.final, x, atol=1e-12)
    assert np.allclose(traj.breaks, [0, 0.5, 0.75, 0.75, 1.25]) and traj.x.shape == (len(traj.t), 4)
    batch = simulate(k, np.stack([x0, x0 + 0.1]), controls)
    assert batch.final.shape == (2, 4) and np.allclose(batch.final[0], x, atol=1e-12)
    smooth = simulate(k, x0, lambda t: np.array([np.cos(t), np.sin(t)]), T=1.0, dense=True)
    assert np.allclose(smooth.sol(1.0), smooth.final) and np.isclose(smooth.final[0], x0[0] + np.sin(1.0))


def test_simulator_stops_at_chart_pole(kernels):
    k = kernels("sphere_on_plane")            # u_o' = −sinψ ω_x − cosψ ω_y: ψ = 0, ω = (0, −1)
    x0 = np.array([0.0, 0.0, 1.2, 0.0, 0.0])
    with pytest.raises(PlannerSingularity) as info:
        simulate(k, x0, [(0.2, [0.0, 0.0]), (1.0, [0.0, -1.0])])
    err = info.value
    print(err)
    assert "chart pole (u_o = ±π/2)" in str(err) and err.condition == k.DOMAIN_CONDITIONS[err.condition_index]
    assert abs(err.t - (0.2 + np.pi / 2 - 1.2)) < 1e-6 and "t = 0.5707" in str(err)
    assert "u_o=1.5707" in str(err) and np.all(np.isfinite(err.state))
    assert np.all(np.isfinite(err.trajectory.x)) and err.trajectory.t[-1] == pytest.approx(err.t)
    with pytest.raises(PlannerSingularity, match="at t = 0 .*chart pole"):
        simulate(k, [0.0, 0.0, np.pi / 2, 0.0, 0.0], [(1.0, [1.0, 0.0])])


def test_simulator_stops_where_an_abs_margin_touches_zero(kernels):
    # torus on a plane: the curvature-sum margin is |det|, zero on v_o = ±π/2 without a sign
    # change; ψ = 0, ω = (−1, 0) gives v_o' = 1 and a regular solution straight through it.
    k = kernels("torus_on_plane")
    with pytest.raises(PlannerSingularity, match="curvature sum") as info:
        simulate(k, [0.0, 0.0, 0.0, 1.4, 0.0], [(0.4, [-1.0, 0.0])])
    assert abs(info.value.t - (np.pi / 2 - 1.4)) < 1e-6


def test_nominal_path_through_pole_is_refused(kernels):
    k = kernels("sphere_on_plane")
    x0 = np.array([0.0, 0.0, 1.4, 0.0, 0.0])
    with pytest.raises(PlannerSingularity, match=r"nominal straight path .*t = 0\.4269.*chart pole \(u_o"):
        steer_ls(k, x0, x0 + np.array([0, 0, 0.4, 0, 0]))


# ---------------------------------------------------------------------------- bracket motions


def _bracket_errors(k, x0, j, ts):
    errors = []
    for t in ts:
        reached = simulate(k, x0, bracket_motion(k.HALL_BASIS[j], t, len(k.INPUTS))).final
        exact = solve_ivp(lambda s, x: k.hall_fields(x)[:, j], (0.0, t), x0, method="DOP853",
                          rtol=1e-13, atol=1e-15).y[:, -1]
        errors.append(np.max(np.abs(reached - exact)))
    return np.array(errors)


@pytest.mark.parametrize("name, label", [("chained_form", "[g1,g2]"), ("sphere_on_sphere", "[g1,g2]"),
                                         ("sphere_on_sphere", "[g1,[g1,g2]]"),
                                         ("sphere_on_sphere", "[g2,[g1,g2]]")])
def test_bracket_motion_convergence_rate(kernels, name, label):
    k = kernels(name)
    x0 = X0[:len(k.STATE)] if name != "chained_form" else np.array([0.1, -0.2, 0.3, 0.05])
    j = k.HALL_BASIS.index(label)
    d = tree_degree(parse_tree(label))
    ts = np.array([0.03, 0.01, 0.003, 0.001])
    errors = _bracket_errors(k, x0, j, ts)
    rate = np.polyfit(np.log(ts), np.log(errors), 1)[0]
    print(f"{name} {label}: error ~ t^{rate:.3f} (expected (d+1)/d = {(d + 1) / d:.3f})")
    assert abs(rate - (d + 1) / d) < 0.1
    # negative time = exact inverse motion, approximating the flow of −B
    back = simulate(k, x0, bracket_motion(label, 0.01, 2) + bracket_motion(label, -0.01, 2)).final
    assert np.max(np.abs(back - x0)) < 1e-11


def test_top_degree_motion_exact_for_nilpotent(kernels):
    k = kernels("chained_form")                # degree 3 is the top non-zero degree: exact
    x0 = np.array([0.1, -0.2, 0.3, 0.05])
    j = k.HALL_BASIS.index("[g1,[g1,g2]]")
    assert np.all(_bracket_errors(k, x0, j, [0.1, -0.05]) < 1e-12)


def test_bracket_motion_coordinates(kernels):
    k = kernels("sphere_on_sphere")           # in the free nilpotent group: t e_j + O(t^{(d+1)/d})
    for j, label in enumerate(k.HALL_BASIS):
        d = tree_degree(parse_tree(label))
        for t in (1e-2, -1e-2):
            h = phall_coordinates(k, bracket_motion(label, t, 2))
            expected = np.zeros(len(h))
            expected[j] = t
            assert np.max(np.abs(h - expected)) < 3 * abs(t) ** ((d + 1) / d) + 1e-15


# ---------------------------------------------------------------------------- consistency


def test_phall_coordinates_of_controls_match_phall_rhs(kernels):
    k = kernels("sphere_on_sphere")
    x0 = X0
    h = nominal_coordinates(k, x0, x0 + 0.3 / 16)
    flows, residual = realize_coordinates(k, h)
    assert residual < 1e-12
    controls = flows_to_segments(flows, 2, duration=0.7)
    exact = phall_coordinates(k, controls)
    # independent: solve_ivp on k.phall_rhs with v = (u, 0, 0, 0) segment by segment
    g = np.zeros(len(k.HALL_BASIS))
    for duration, u in controls:
        v = np.concatenate([u, np.zeros(len(g) - 2)])
        g = solve_ivp(lambda t, y: k.phall_rhs(y, v), (0, duration), g, method="DOP853",
                      rtol=1e-13, atol=1e-15).y[:, -1]
    assert np.max(np.abs(exact - g)) < 1e-11 and np.max(np.abs(exact - h)) < 1e-11
    inputs = [i for i, _ in flows]
    assert np.allclose(flows_coordinates(k, inputs, [t for _, t in flows]), exact, atol=1e-13)


def test_product_of_flows_ordering_chained(kernels):
    """x(T) = φ_{b_1}^{h_1} ∘ ⋯ ∘ φ_{b_N}^{h_N}(x0) — the factor e^{h_N B_N} acts first (nilpotent)."""
    k = kernels("chained_form")
    x0 = np.array([0.1, -0.2, 0.15, 0.3])
    rng = np.random.default_rng(1)
    controls = [(0.3, rng.uniform(-1, 1, 2)) for _ in range(7)]
    h = phall_coordinates(k, controls)
    x = x0.copy()
    for j in reversed(range(len(h))):
        x = solve_ivp(lambda s, y: k.hall_fields(y)[:, j] * h[j], (0, 1), x, method="DOP853",
                      rtol=1e-13, atol=1e-15).y[:, -1]
    assert np.max(np.abs(x - simulate(k, x0, controls).final)) < 1e-10


# ---------------------------------------------------------------------------- steering


def test_chained_form_exact_in_one_pass(kernels):
    k = kernels("chained_form")
    x0 = np.array([0.1, -0.2, 0.15, 0.3])
    xf = x0 + np.array([0.3, -0.4, 0.5, 0.6])
    result = steer_ls(k, x0, xf, max_iterations=1, subdivide=1)
    print(f"chained_form: error {result.error:.2e}, {result.iterations} pass, {result.wall_time:.2f} s")
    assert result.iterations == 1 and result.error < 1e-9 and result.converged
    assert result.duration == pytest.approx(1.0)
    assert np.max(np.abs(independent_endpoint(k, x0, result.controls) - xf)) < 1e-9
    # the controls realise the targeted coordinates of degree ≤ 3 exactly
    h = phall_coordinates(k, result.controls)
    low = [j for j, t in enumerate(hall_trees(k)) if tree_degree(t) <= 3]
    assert np.max(np.abs(h[low] - result.h_target[low])) < 1e-12


@pytest.mark.parametrize("name", ["sphere_on_sphere", "sphere_on_plane"])
def test_sphere_steering_within_1e6(kernels, name):
    k = kernels(name)
    xf = X0 + 0.3
    result = steer_ls(k, X0, xf)
    print(f"{name}: error {result.error:.2e} after {result.iterations} passes "
          f"({result.subdivisions} waypoints), {result.wall_time:.2f} s, {len(result.controls)} segments, "
          f"history {['%.1e' % e for e in result.history]}")
    assert result.converged and result.error < 1e-6
    assert np.max(np.abs(independent_endpoint(k, X0, result.controls) - xf)) < 1e-6
    assert np.all(k.domain_margins(result.trajectory.x) > k.DOMAIN_TOLERANCE)
