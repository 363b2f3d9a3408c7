"""The one Plan type and plan.json schema (nhgen.plan/1), and the planner registry."""

from __future__ import annotations

import json

import pytest

from conftest import EXAMPLES, GOLDEN_ROOT, run_cli


def test_plan_json_has_the_common_keys_and_method_keys():
    from gen.planners.plan import COMMON_KEYS, SCHEMA, Plan

    plan = Plan("ls", durations=[0.5, 0.5], inputs=[[1, 0], [0, 1]], final_state=[1, 2], final_error=1e-12,
                planning_s=0.1, extra={"iterations": 1}, summary_lines=["LS plan"])
    plan.for_problem("x", ["a", "b"], [0, 0], [1, 2])
    data = plan.as_json()
    assert tuple(data)[:len(COMMON_KEYS)] == COMMON_KEYS and data["schema"] == SCHEMA == "nhgen.plan/1"
    assert data["iterations"] == 1 and data["timings"] == {"planning_s": 0.1, "simulation_s": None}
    assert json.loads(json.dumps(data)) == data
    assert plan.summary()[0] == "x: LS plan" and plan.summary()[-1].startswith("final error")
    with pytest.raises(ValueError, match="one input per interval"):
        Plan("ls", durations=[1.0], inputs=[])
    with pytest.raises(ValueError, match="shadow"):
        Plan("ls", durations=[], inputs=[], extra={"method": "x"})


def test_registry_applies_and_choose():
    from gen.planners.registry import PLANNERS, choose, motion_planners
    from gen.runtime import load_kernels

    assert list(motion_planners()) == ["triangular", "ls"] and PLANNERS["skip"].kind == "regrasp"
    chained = load_kernels(GOLDEN_ROOT / "chained_form")
    harmonic = load_kernels(GOLDEN_ROOT / "harmonic_on_plane")
    assert PLANNERS["ls"].applies(chained) is None and PLANNERS["triangular"].applies(chained)
    assert choose("auto", harmonic, "h")[0] == "triangular"
    assert choose("auto", chained, "c") == ("ls", f"no triangular form: {PLANNERS['triangular'].applies(chained)}")
    method, message = choose("triangular", chained, "c")
    assert method is None and message.endswith("; use --method ls")
    assert PLANNERS["skip"].applies(load_kernels(GOLDEN_ROOT / "planar3r_regrasp")) is None


def _schema_ok(data, method):
    from gen.planners.plan import COMMON_KEYS

    assert data["schema"] == "nhgen.plan/1" and data["method"] == method
    assert set(COMMON_KEYS) <= set(data)
    assert len(data["durations"]) == len(data["inputs"])


@pytest.mark.slow
def test_triangular_and_ls_plans_share_the_schema(tmp_path):
    tri, ls = tmp_path / "tri.json", tmp_path / "ls.json"
    r = run_cli("plan", EXAMPLES / "harmonic_on_plane.yaml", "--from", "0,0,-pi/4,pi/4,0",
                "--to", "0.5,0.2,pi/4,-pi/4,0", "--out", tri, "-q")
    assert r.returncode == 0, r.stderr
    data = json.loads(tri.read_text())
    _schema_ok(data, "triangular")
    assert [u for u in data["inputs"][:2]] == [[data["lambdas"][0], 0.0], [0.0, data["lambdas"][1]]]
    assert data["durations"] == [data["T"]] * data["intervals"] and data["final_error"] < 1e-8
    r = run_cli("plan", EXAMPLES / "chained_form.yaml", "--method", "ls", "--from", "0,0,0,0",
                "--to", "1,0.5,-0.5,0.3", "--out", ls, "-q")
    assert r.returncode == 0, r.stderr
    data = json.loads(ls.read_text())
    _schema_ok(data, "ls")
    assert data["inputs"] == data["lambdas"] and data["timings"]["planning_s"] > 0


@pytest.mark.slow
def test_skip_plans_share_the_schema(tmp_path):
    out = tmp_path / "toss.json"
    r = run_cli("regrasp", EXAMPLES / "planar3r_regrasp.yaml", "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    _schema_ok(data, "skip")
    # release, flight and stop (the arm at rest after t_g + t_s)
    assert data["durations"] == [data["t_r"], data["t_f"], data["t_s"]] and data["inputs"] == [[], [], []]
    assert data["spec"] == "planar3r_regrasp" and data["state"] == list(data["sigma"])
