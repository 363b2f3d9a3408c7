"""`nhgen regrasp SPEC` end to end, and the ``regrasp:`` spec kind (gen/spec/regrasp.py).

The committed example examples/planar3r_regrasp.yaml uses the arm, task and box of
tests/test_regrasp.py (known to have a feasible fraction of about 0.1).
"""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from conftest import ROOT, run_cli
from gen.planners.skip import dense_max
from gen.runtime import load_kernels
from gen.spec import SpecError, load_spec
from gen.spec.regrasp import SIGMA_NAMES

EXAMPLE = ROOT / "examples" / "planar3r_regrasp.yaml"
GOLDEN = ROOT / "generated" / "planar3r_regrasp"
TEXT = EXAMPLE.read_text(encoding="utf-8")


def variant(tmp_path, old, new, name="variant.yaml"):
    assert old in TEXT
    path = tmp_path / name
    path.write_text(TEXT.replace(old, new, 1), encoding="utf-8")
    return path


def error_for(path) -> SpecError:
    with pytest.raises(SpecError) as info:
        load_spec(path)
    return info.value


# ---------------------------------------------------------------- the spec kind

def test_example_spec_reads_as_a_regrasp_spec():
    spec = load_spec(EXAMPLE)
    r = spec.regrasp
    assert spec.object is None and spec.fingers == () and spec.system is None
    assert r.links[0] == (0.40, 2.0, 0.20, 0.030, 0.05) and len(r.links) == 3
    assert r.task.zeta == pytest.approx((0.0, 0.05, 0.0)) and r.task.tau_max == (40.0, 25.0, 8.0)
    assert len(r.box) == len(SIGMA_NAMES) and r.box[-3:] == ((0.4, 1.0), (0.25, 0.5), (0.2, 0.5))
    assert r.sigma_names == SIGMA_NAMES and r.options["release_degree"] == 5
    obj = r.task.object
    assert (obj.shape, obj.mass, obj.length, obj.radius) == ("bar", 0.1, 0.2, 0.01)
    assert r.task.palm == 0.07 and r.task.clearance == 0.005 and r.task.slip_max == 0.02
    assert r.cost == "time"
    for other in sorted((ROOT / "examples").glob("*.yaml")):
        if other != EXAMPLE and other.name != "puma560_regrasp.yaml":  # the spatial regrasp example
            assert load_spec(other).regrasp is None


def test_sigma_names_match_the_generated_module():
    k = load_kernels(GOLDEN)
    assert tuple(k.SIGMA) == SIGMA_NAMES
    P = dict(k.PARAMS)
    assert P["zeta_y"] == 0.05 and P["tau_max1"] == 40.0 and P["l1"] == 0.40 and P["y_floor"] == -0.6
    # the object's catalogue values: a thin rod's m L²/12, its capsule and the jaw width
    assert P["I_o"] == pytest.approx(0.1 * 0.2 ** 2 / 12) and P["L_o"] == 0.2 and P["r_o"] == 0.01
    assert P["w_o"] == 0.02 and P["palm"] == 0.07 and P["r_link"] == 0.015


def test_committed_numpy_and_casadi_kernels_agree():
    k, kc = load_kernels(GOLDEN), load_kernels(GOLDEN, "casadi")
    spec = load_spec(EXAMPLE).regrasp
    rng = np.random.default_rng(0)
    sigma = rng.uniform(spec.lower, spec.upper, (5, len(SIGMA_NAMES)))
    p = np.array(list(k.PARAMS.values()))
    for i, lam in enumerate(rng.uniform(0, 1, 5)):
        for name in ("psi", "dpsi_dlam", "torques"):
            a = getattr(k, name)(np.array([lam]), sigma[i], p)
            b = np.array(getattr(kc, name)(lam, sigma[i], p)).reshape(a.shape)
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10)
    assert isinstance(kc.psi, ca.Function)


@pytest.mark.parametrize("old, new, path, hint", [
    ("  task:\n", "  tsk:\n", "regrasp.tsk", "did you mean 'task'?"),
    ("    floor: -0.6", "    flor: -0.6", "regrasp.task.flor", "did you mean 'floor'?"),
    ("{length: 0.40, mass: 2.0", "{lenght: 0.40, mass: 2.0", "regrasp.arm.links[0].lenght", "did you mean 'length'?"),
    ("    t_f: [0.25, 0.5]", "    t_ff: [0.25, 0.5]", "regrasp.box.t_ff", "did you mean 't_f'?"),
    ("    palm: 0.07", "    plam: 0.07", "regrasp.task.plam", "did you mean 'palm'?"),
    ("  object: {shape: bar, mass: 0.1, length: 0.2, radius: 0.01}",
     "  object: {shape: bar, mass: 0.1, lenght: 0.2, radius: 0.01}", "regrasp.object.lenght", "did you mean 'length'?"),
])
def test_unknown_keys_are_located_with_a_did_you_mean(tmp_path, old, new, path, hint):
    err = error_for(variant(tmp_path, old, new))
    assert err.key_path == path and err.hint == hint
    assert err.line == TEXT[:TEXT.index(old)].count("\n") + 1  # the line of the misspelt key


@pytest.mark.parametrize("old, new, path, expected", [
    ("mass: 0.1, length: 0.2", "mass: heavy, length: 0.2", "regrasp.object.mass", ""),
    ("mass: 0.1, length: 0.2", "mass: -0.1, length: 0.2", "regrasp.object.mass", "an object mass > 0"),
    ("{shape: bar,", "{shape: rod,", "regrasp.object.shape", "one of bar, cylinder, box, sphere"),
    ("{shape: bar, mass: 0.1, length: 0.2, radius: 0.01}", "{shape: box, mass: 0.1, size: [0.02, 0.2]}",
     "regrasp.object.size", "a list of 3 lengths"),
    ("{shape: bar, mass: 0.1, length: 0.2, radius: 0.01}", "{mass: 0.1}", "regrasp.object", "a 'shape' key"),
    ("    palm: 0.07", "    palm: -0.07", "regrasp.task.palm", "palm > 0"),
    ("    slip_max: 0.02", "    slip_max: 0", "regrasp.task.slip_max", "slip_max > 0"),
    ("    t_s: [0.2, 0.5]", "    t_s: [0.0, 0.5]", "regrasp.box.t_s", "a positive time"),
    ("    t_s: [0.2, 0.5]", "", "regrasp.box", "'t_s'"),
    ("  cost: time", "  motion: {release_degree: 2}\n  cost: time", "regrasp.motion.release_degree",
     "a whole number in [3, 9]"),
    ("  cost: time", "  motion: {direction: 2}\n  cost: time", "regrasp.motion.direction", "+1 or -1"),
    ("  cost: time", "  motion: {catch_velocity: tip}\n  cost: time", "regrasp.motion.catch_velocity",
     "one of grasp, centre"),
    ("  cost: time", "  motion: {release_degree: 6}\n  cost: time", "regrasp.box", "'w1_6'"),
    ("    q0: [-1.2, 1.6, 0.6]", "    q0: [-1.2, 1.6]", "regrasp.task.q0", "a list of 3 numbers"),
    ("    t_r: [0.4, 1.0]", "    t_r: [1.0, 0.4]", "regrasp.box.t_r", "lo < hi"),
    ("    t_r: [0.4, 1.0]", "", "regrasp.box", "'t_r'"),
    ("  cost: time", "  cost: speed", "regrasp.cost", "one of time, effort"),
])
def test_bad_values_are_located(tmp_path, old, new, path, expected):
    err = error_for(variant(tmp_path, old, new))
    assert err.key_path == path, str(err)
    assert expected in err.expected, str(err)
    assert err.file == str(tmp_path / "variant.yaml") and err.line is not None


def test_at_least_three_links_are_required(tmp_path):
    line = "      - {length: 0.15, mass: 0.5, com: 0.07, inertia: 0.002, viscous: 0.02}\n"
    err = error_for(variant(tmp_path, line, ""))
    assert err.key_path == "regrasp.arm.links" and "3 to 8 links" in err.expected


def test_a_four_link_arm_states_its_joint_vectors_and_gets_its_layout(tmp_path):
    line = "      - {length: 0.15, mass: 0.5, com: 0.07, inertia: 0.002, viscous: 0.02}\n"
    path = variant(tmp_path, line, line + line)
    err = error_for(path)   # the task's q0 has 3 entries: the 4-R arm needs its own
    assert err.key_path == "regrasp.task.q0" and "a list of 4 numbers" in err.expected
    text = path.read_text()
    for old, new in (("q0: [-1.2, 1.6, 0.6]", "q0: [-1.2, 1.2, 0.6, 0.3]"),
                     ("tau_max: [40.0, 25.0, 8.0]", "tau_max: [40.0, 25.0, 8.0, 8.0]"),
                     ("q_min: [-2.6, 0.15, -2.6]", "q_min: [-2.6, 0.15, -2.6, -2.6]"),
                     ("q_max: [2.6, 2.6, 2.6]", "q_max: [2.6, 2.6, 2.6, 2.6]"),
                     ("qd_max: [8.0, 10.0, 15.0]", "qd_max: [8.0, 10.0, 15.0, 15.0]")):
        assert old in text
        text = text.replace(old, new)
    path.write_text(text)
    err = error_for(path)   # now the box misses the 4-R layout's entries (q3_r first)
    assert err.key_path == "regrasp.box" and "'q3_r'" in str(err)


@pytest.mark.slow
def test_a_fixed_box_entry_stays_fixed(tmp_path):
    path = variant(tmp_path, "    t_s: [0.2, 0.5]", "    t_s: 0.35")
    r = load_spec(path).regrasp
    assert r.box[-1] == (0.35, 0.35)
    from gen.planners.skip import skip

    result = skip(load_kernels(GOLDEN), r.lower, r.upper, seed=1, n_samples=300, max_iterations=3)
    assert result.success and np.all(result.feasible[:, -1] == 0.35) and result.sigma[-1] == 0.35


# ---------------------------------------------------------------- the CLI

def test_regrasp_cli_plans_the_example(tmp_path):
    plan, plot = tmp_path / "plan.json", tmp_path / "toss.png"
    result = run_cli("regrasp", EXAMPLE, "--seed", "0", "--plot", plot, "--out", plan)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "generating" not in result.stderr  # the committed kernels are fresh: reused as they are
    data = json.loads(plan.read_text(encoding="utf-8"))
    assert tuple(data["sigma"]) == SIGMA_NAMES
    sigma = np.array(list(data["sigma"].values()))
    spec = load_spec(EXAMPLE).regrasp
    assert np.all(sigma >= spec.lower) and np.all(sigma <= spec.upper)
    assert data["t_r"] == data["sigma"]["t_r"]
    assert data["t_g"] == pytest.approx(data["t_r"] + data["sigma"]["t_f"])
    assert data["cost"] == pytest.approx(data["t_g"] + data["sigma"]["t_s"]) and data["cost_kind"] == "time"
    assert data["t_rest"] == pytest.approx(data["cost"]) and data["smax"] == "certified"
    assert data["n_samples"] == 459 and 0 < data["n_feasible"] <= 459
    assert dense_max(load_kernels(GOLDEN), sigma)[0] <= 0.0  # the plan is feasible on 10⁴ λ per phase
    for name in SIGMA_NAMES:
        assert f"{name} = " in result.stdout
    assert f"N = 459 samples, {data['n_feasible']} feasible" in result.stdout
    assert "t_g = " in result.stdout and "cost (time) = " in result.stdout and "S_max: certified" in result.stdout
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 10_000


def test_regrasp_cli_infeasible_box_exits_1_cleanly(tmp_path):
    spec = variant(tmp_path, "    t_r: [0.4, 1.0]", "    t_r: [0.05, 0.06]")
    spec.write_text(spec.read_text().replace("    t_f: [0.25, 0.5]", "    t_f: [0.05, 0.06]"))
    out = tmp_path / "plan.json"
    result = run_cli("regrasp", spec, "--samples", "64", "--out", out, "-o", tmp_path / "gen", "-q")
    assert result.returncode == 1, result.stdout + result.stderr
    assert "no feasible point among 64 samples" in result.stderr
    assert "Traceback" not in result.stderr and not out.exists()
    assert (tmp_path / "gen" / "planar3r_regrasp" / "manifest.json").is_file()  # regenerated there


def test_regrasp_cli_bad_key_exits_2(tmp_path):
    spec = variant(tmp_path, "    floor: -0.6", "    flor: -0.6")
    result = run_cli("regrasp", spec, "--out", tmp_path / "plan.json", "-o", tmp_path / "gen")
    assert result.returncode == 2, result.stdout + result.stderr
    assert "bad spec" in result.stderr and "regrasp.task.flor" in result.stderr
    assert "did you mean 'floor'?" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "gen").exists()


def test_regrasp_cli_rejects_a_non_regrasp_spec(tmp_path):
    result = run_cli("regrasp", ROOT / "examples" / "chained_form.yaml", "-o", tmp_path / "gen")
    assert result.returncode == 2
    assert "chained_form.yaml is a fields spec: `nhgen regrasp` does not apply; use `nhgen plan " in result.stderr


def test_other_commands_refuse_a_regrasp_spec():
    result = run_cli("analyze", EXAMPLE)
    assert result.returncode == 2 and "nhgen regrasp" in result.stderr and "Traceback" not in result.stderr
