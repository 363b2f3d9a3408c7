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
    assert r.task.zeta == pytest.approx((0.0, 0.05, np.pi)) and r.task.tau_max == (40.0, 25.0, 8.0)
    assert len(r.box) == len(SIGMA_NAMES) and r.box[-2:] == ((0.4, 1.0), (0.25, 0.6))
    assert r.cost == "time"
    for other in sorted((ROOT / "examples").glob("*.yaml")):
        if other != EXAMPLE:
            assert load_spec(other).regrasp is None


def test_sigma_names_match_the_generated_module():
    k = load_kernels(GOLDEN)
    assert tuple(k.SIGMA) == SIGMA_NAMES
    P = dict(k.PARAMS)
    assert P["zeta_y"] == 0.05 and P["tau_max1"] == 40.0 and P["l1"] == 0.40 and P["y_floor"] == -0.6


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
    ("    t_f: [0.25, 0.6]", "    t_ff: [0.25, 0.6]", "regrasp.box.t_ff", "did you mean 't_f'?"),
])
def test_unknown_keys_are_located_with_a_did_you_mean(tmp_path, old, new, path, hint):
    err = error_for(variant(tmp_path, old, new))
    assert err.key_path == path and err.hint == hint
    assert err.line == TEXT[:TEXT.index(old)].count("\n") + 1  # the line of the misspelt key


@pytest.mark.parametrize("old, new, path, expected", [
    ("    bar_mass: 0.1", "    bar_mass: heavy", "regrasp.task.bar_mass", ""),
    ("    bar_mass: 0.1", "    bar_mass: -0.1", "regrasp.task.bar_mass", "bar_mass > 0"),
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


def test_three_links_are_required(tmp_path):
    line = "      - {length: 0.15, mass: 0.5, com: 0.07, inertia: 0.002, viscous: 0.02}\n"
    err = error_for(variant(tmp_path, line, ""))
    assert err.key_path == "regrasp.arm.links" and "3 links" in err.expected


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
    assert data["cost"] == pytest.approx(data["t_g"]) and data["cost_kind"] == "time"
    assert data["n_samples"] == 459 and 0 < data["n_feasible"] <= 459
    assert dense_max(load_kernels(GOLDEN), sigma)[0] <= 0.0  # the plan is feasible on 10⁴ λ per phase
    for name in SIGMA_NAMES:
        assert f"{name} = " in result.stdout
    assert f"N = 459 samples, {data['n_feasible']} feasible" in result.stdout
    assert "t_g = " in result.stdout and "cost (time) = " in result.stdout
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 10_000


def test_regrasp_cli_infeasible_box_exits_1_cleanly(tmp_path):
    spec = variant(tmp_path, "    t_r: [0.4, 1.0]", "    t_r: [0.05, 0.06]")
    spec.write_text(spec.read_text().replace("    t_f: [0.25, 0.6]", "    t_f: [0.05, 0.06]"))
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
    assert result.returncode == 2 and "not a regrasp spec" in result.stderr


def test_other_commands_refuse_a_regrasp_spec():
    result = run_cli("analyze", EXAMPLE)
    assert result.returncode == 2 and "nhgen regrasp" in result.stderr and "Traceback" not in result.stderr
