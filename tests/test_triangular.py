"""The strictly triangular form and seed 000's planner (THEORY §7)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy
from scipy.integrate import solve_ivp

from gen.contact import build_system
from gen.planners.triangular import Flows, plan_triangular, sequence
from gen.runtime import load_kernels
from gen.spec import load_spec
from gen.triangular import NotTriangular, triangular_form

ROOT = Path(__file__).resolve().parents[1]
PI = np.pi


def kernels(name):
    return load_kernels(ROOT / "generated" / name)


def z_to_state(z):
    """seed 000's z = (u, v, ψ, x, y) → STATE (x_f, y_f, u_o, v_o, psi)."""
    return np.array([z[3], z[4], z[0], z[1], z[2]], float)


@pytest.mark.slow
def test_triangular_form_is_derived_and_checked():
    system = build_system(load_spec(ROOT / "examples" / "harmonic_on_plane.yaml"))
    form = triangular_form(system)
    assert [s.name for s in form.z_states] == ["u_o", "v_o", "psi", "x_f", "y_f"]
    G = system.concrete(form.fields)
    assert G[0, :] == sympy.Matrix([[1, 0]]) and G[1, :] == sympy.Matrix([[0, 1]])
    assert G[2, 1] == 0
    v, psi = form.z_states[1], form.z_states[2]
    assert G[2, 0].free_symbols == {v}
    assert all(e.free_symbols <= {v, psi} for e in G[3:, :])
    # σ(v) = (ρ sin v − ρ' cos v)/√(ρ² + ρ'²) (THEORY §7), by hand from seed 000's radius.
    s = sympy.sin(v)
    rho = 1 / (2 * sympy.sqrt(sympy.pi)) + sympy.Rational(2, 5) * sympy.sqrt(3 / (4 * sympy.pi)) * s \
        + sympy.Rational(1, 10) * sympy.sqrt(5 / (4 * sympy.pi)) * (3 * s**2 - 1) / 2
    d = sympy.diff(rho, v)
    sigma = (rho * sympy.sin(v) - d * sympy.cos(v)) / sympy.sqrt(rho**2 + d**2)
    for value in (-1.1, -0.3, 0.4, 1.2):
        assert abs(float((G[2, 0] - sigma).subs(v, value))) < 1e-13


@pytest.mark.slow
def test_sphere_chart_is_triangular_with_swapped_roles_and_ellipsoid_is_not():
    sphere = triangular_form(build_system(load_spec(ROOT / "examples" / "sphere_on_plane.yaml")))
    assert [s.name for s in sphere.z_states][:2] == ["v_o", "u_o"]
    with pytest.raises(NotTriangular):
        triangular_form(build_system(load_spec(ROOT / "examples" / "ellipsoid_on_plane.yaml")))
    with pytest.raises(NotTriangular, match="plane finger"):
        triangular_form(build_system(load_spec(ROOT / "examples" / "sphere_on_sphere.yaml")))


def _ode_flow(k, x, w, duration):
    sol = solve_ivp(lambda t, y: k.rhs(y, k.input_map(y) @ w), (0, duration), x,
                    method="DOP853", rtol=1e-13, atol=1e-14)
    return sol.y[:, -1]


@pytest.mark.parametrize("name", ["harmonic_on_plane", "sphere_on_plane", "torus_on_plane"])
def test_exact_flows_match_integration_of_the_generated_ode(name):
    k = kernels(name)
    flows = Flows(k)
    rng = np.random.default_rng(5)
    for _ in range(3):
        x = rng.uniform(-0.6, 0.6, 5)
        lam = rng.uniform(-1.5, 1.5)
        assert np.allclose(flows.w1(x, lam, 0.7), _ode_flow(k, x, np.array([lam, 0.0]), 0.7), atol=1e-10)
        assert np.allclose(flows.w2(x, lam, 0.4), _ode_flow(k, x, np.array([0.0, lam]), 0.4), atol=1e-10)


def test_remark_1a_sequence_keeps_u_v_psi_of_step_3():
    """The 12 intervals change u by μ0 and v by μ1 only, whatever μ3, μ5, μ7."""
    mu = {"mu0": 0.3, "mu1": -0.2, "mu2": 0.2, "mu3": 0.7, "mu5": -1.1, "mu7": 2.3}
    lam = sequence("1-A", mu)
    assert len(lam) == 12
    assert np.isclose(sum(lam[0::2]), 0.3) and np.isclose(sum(lam[1::2]), -0.2)
    assert len(sequence("1-B", {**mu, "mu1": 0.0})) == 14


@pytest.mark.slow
def test_seed000_worked_example_reaches_the_goal():
    """Seed 000 §4: from z0 = (−π/4, π/4, 0, 0, 0) to zf = (π/4, −π/4, 0, 2, 1), T = 1, with
    the 12-interval plan of Remark 1-A; an independent simulation of the generated ODE
    reaches zf within 1e-8."""
    k = kernels("harmonic_on_plane")
    x0 = z_to_state([-PI / 4, PI / 4, 0, 0, 0])
    xf = z_to_state([PI / 4, -PI / 4, 0, 2, 1])
    plan = plan_triangular(k, x0, xf, T=1.0)
    assert plan.variant == "1-A" and len(plan.lambdas) == 12
    assert plan.final_error < 1e-8
    assert plan.roots_found >= 1
    assert np.isclose(plan.mu["mu0"], PI / 2) and np.isclose(plan.mu["mu1"], -PI / 2)
    assert plan.mu["mu2"] == -plan.mu["mu1"] and plan.mu["mu4"] == plan.mu["mu3"]


@pytest.mark.slow
def test_remark_1b_when_the_elevation_does_not_change():
    k = kernels("harmonic_on_plane")
    x0 = z_to_state([0.0, 0.3, 0.0, 0.0, 0.0])
    xf = z_to_state([0.5, 0.3, 0.4, 0.3, -0.2])
    plan = plan_triangular(k, x0, xf, T=1.0)
    assert plan.variant == "1-B" and len(plan.lambdas) == 14
    assert plan.final_error < 1e-8


def test_plan_cli_writes_json_and_plot(tmp_path):
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    run = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "plan", str(ROOT / "examples" / "harmonic_on_plane.yaml"),
         "--from", "x_f=0,y_f=0,u_o=-pi/4,v_o=pi/4,psi=0", "--to", "2, 1, pi/4, -pi/4, 0",
         "--out", str(out), "--plot", str(png), "-o", str(ROOT / "generated")],
        capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    data = json.loads(out.read_text())
    for key in ("method", "T", "lambdas", "mu", "final_state", "final_error"):
        assert key in data
    assert data["method"] == "triangular" and data["final_error"] < 1e-8 and "mu3" in data["mu"]
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert "mu7" in run.stdout and "plot written to" in run.stdout


def test_plan_cli_rejects_a_bad_state(tmp_path):
    run = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "plan", str(ROOT / "examples" / "harmonic_on_plane.yaml"),
         "--from", "0,0,0", "--to", "0,0,0,0,__import__('os')", "-o", str(ROOT / "generated")],
        capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 2 and "expected 5 comma-separated values" in run.stderr


@pytest.mark.parametrize("name", ["harmonic_on_plane", "sphere_on_plane"])
def test_flow_kernel_agrees_between_numpy_and_casadi(name):
    """Including the sinc limit at δ = 0 (λ = 0 or σ(v) = 0)."""
    k = kernels(name)
    c = load_kernels(ROOT / "generated" / name, "casadi")
    p = c.default_params()
    rng = np.random.default_rng(8)
    for s in ([0.7, 0.5], [0.0, 0.5], [1e-12, 1.0], [-2.0, 0.3]):
        x = rng.uniform(-0.6, 0.6, 5)
        want = k.flow_w1(x, s)
        got = np.array(c.flow_w1(x, s, p), float).ravel()
        assert np.all(np.isfinite(want)) and np.allclose(got, want, rtol=1e-12, atol=1e-14)


def test_steps_1_to_3_in_22_intervals_reach_goals_the_compact_plan_cannot():
    """Remark 1-A ties μ4 to μ3; for this goal μ3 is too small for step 3 to reach (x_f, y_f),
    so 1-A finds no root, while seed 000's steps 1–3 with a free μ4 (22 intervals) do — and
    "auto" falls back to them."""
    from gen.planners.triangular import PlanningError

    k = kernels("harmonic_on_plane")
    x0 = z_to_state([0.1, 0.5, 0.0, 0.0, 0.0])
    xf = z_to_state([0.4, 0.2, 0.3, 0.4, -0.3])
    # The small start grid of the old search (issue 10's dense search does find a 1-A root
    # for this goal, further out, so the fallback is shown with search="grid-lm").
    small = dict(mu5_starts=(-1.0, 0.0, 1.0), mu7_starts=(-3.0, 0.0, 3.0), mu4_choices=(1.0, -1.0),
                 search="grid-lm")
    with pytest.raises(PlanningError, match="no admissible root"):
        plan_triangular(k, x0, xf, variant="1-A", simulate=False, **small)
    plan = plan_triangular(k, x0, xf, **small)
    assert plan.variant == "steps" and len(plan.lambdas) == 22 and plan.final_error < 1e-8
    assert plan.mu["mu4"] != plan.mu["mu3"]


# -- the numeric obstruction, decided before any simplification (gen/triangular/obstruction.py)

def _toy_system(abstract=()):
    """What chart_obstruction reads of a system: states (x_f, y_f, u, v, ψ), boxes, a parameter."""
    import types

    x_f, y_f, u, v, psi = sympy.symbols("x_f y_f u v psi", real=True)
    k = sympy.Symbol("k", positive=True)
    boxes = ((-2, 2), (-2, 2), (-1.2, 1.2), (-1.2, 1.2), (-PI, PI))
    system = types.SimpleNamespace(states=(x_f, y_f, u, v, psi), params={k: 0.7}, abstract=tuple(abstract),
                                   state_boxes=lambda: boxes)
    system.concrete = lambda e: e
    return system, (u, v, psi, x_f, y_f), k


def test_obstruction_is_none_for_a_triangular_toy_and_names_each_broken_condition():
    from gen.triangular.obstruction import chart_obstruction

    system, z, k = _toy_system()
    u, v, psi = z[:3]
    good = sympy.Matrix([[1, 0], [0, 1], [k * sympy.sin(v), 0],
                         [sympy.cos(psi) / (2 + sympy.sin(v)), v * sympy.sin(psi)],
                         [sympy.sin(psi) * k, v**2]])
    assert chart_obstruction(system, good, z) is None
    # unsimplified zeros and u-free entries that only look like they depend on u
    disguised = good.copy()
    disguised[2, 1] = sympy.sin(u)**2 + sympy.cos(u)**2 - 1
    disguised[3, 1] = v * sympy.sin(psi) * (sympy.sin(u)**2 + sympy.cos(u)**2)
    assert chart_obstruction(system, disguised, z) is None
    cases = {(2, 1): (1e-3 * sympy.sin(u), "ψ̇ has a w_2 term"),
             (2, 0): (k * sympy.sin(v) + 1e-3 * u, "σ = ψ̇/w_1 depends on u"),
             (3, 0): (sympy.cos(psi) * sympy.cos(u), "the x_f row depends on u"),
             (4, 1): (v**2 + u * v, "the y_f row depends on u")}
    for (i, j), (entry, reason) in cases.items():
        broken = good.copy()
        broken[i, j] = entry
        assert chart_obstruction(system, broken, z).startswith(reason)


def test_obstruction_evaluates_abstract_functions_and_their_derivatives():
    from gen.triangular.obstruction import chart_obstruction

    x_f, y_f, u, v, psi = sympy.symbols("x_f y_f u v psi", real=True)
    rho = sympy.Function("rho", real=True)(v)
    kappa = sympy.Function("kappa", real=True)(u, v)
    abstract = ((kappa, rho * sympy.cos(u) + sympy.Derivative(rho, v)), (rho, 2 + sympy.sin(v)))
    system, z, _ = _toy_system(abstract)
    fields = sympy.Matrix([[1, 0], [0, 1], [rho, 0], [sympy.cos(psi), 0], [sympy.sin(psi), 1]])
    assert chart_obstruction(system, fields, z) is None
    fields[2, 0] = kappa  # ρ cos u + ρ': depends on u through the abstract value
    assert chart_obstruction(system, fields, z).startswith("σ = ψ̇/w_1 depends on u")
    fields[2, 0] = sympy.Derivative(rho, v)  # ρ' = cos v: no u
    assert chart_obstruction(system, fields, z) is None


SPHEROID = """\
name: spheroid_on_plane
description: An ellipsoid with two equal semi-axes, a body of revolution about its third axis.
parameters: {a: 1.0, c: 0.6}
object:
  surface: ellipsoid
  semi_axes: [a, a, c]
fingers:
  - {name: f, surface: plane, contact: soft_finger}
inputs: finger_relative_to_object
"""


@pytest.mark.slow
def test_ellipsoid_is_ruled_out_numerically_and_a_spheroid_is_triangular(tmp_path):
    """Same surface kind and chart: three different semi-axes → impossible in both charts (the
    numeric obstruction, before any simplification); semi-axes (a, a, c) → the triangular form
    in the swapped chart (v_o is the azimuth about the symmetry axis)."""
    with pytest.raises(NotTriangular, match=r"ψ̇ has a w_2 term in the chart \(u_o, v_o\); "
                                            r"ψ̇ has a w_2 term in the chart \(v_o, u_o\)"):
        triangular_form(build_system(load_spec(ROOT / "examples" / "ellipsoid_on_plane.yaml")))
    # Independent evidence from the generated kernels: ψ̇ = T M α̇ on a plane finger, so in the
    # chart (u, v) the w_2 = v̇ coefficient is (T M)_2 and in the swapped chart (T M)_1.
    k = kernels("ellipsoid_on_plane")
    x = np.array([0.1, 0.2, 0.7, 0.4, 0.3])
    TM = k.torsion_form_object(x) @ k.metric_form_object(x)
    assert abs(TM[0, 0]) > 1e-2 and abs(TM[0, 1]) > 1e-2
    path = tmp_path / "spheroid_on_plane.yaml"
    path.write_text(SPHEROID)
    form = triangular_form(build_system(load_spec(path)))
    assert [s.name for s in form.z_states] == ["v_o", "u_o", "psi", "x_f", "y_f"]
