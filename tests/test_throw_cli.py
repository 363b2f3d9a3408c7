"""`nhgen throw SPEC` end to end, and the ``throw:`` spec kind (gen/spec/throw.py)."""

from __future__ import annotations

import json
import shutil

import pytest

from conftest import ROOT, run_cli, subprocess_env
from gen.spec import SpecError, load_spec

EXAMPLE = ROOT / "examples" / "throw_ball.yaml"
TEXT = EXAMPLE.read_text(encoding="utf-8")


def variant(tmp_path, old, new, name="variant.yaml"):
    assert old in TEXT, old
    path = tmp_path / name
    path.write_text(TEXT.replace(old, new, 1), encoding="utf-8")
    return path


def error_for(path) -> SpecError:
    with pytest.raises(SpecError) as info:
        load_spec(path)
    return info.value


def line_of(text, needle):
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


# ---------------------------------------------------------------- the spec kind

def test_example_is_a_throw_spec():
    spec = load_spec(EXAMPLE)
    assert spec.kind == "throw"
    assert spec.throw.links == (0.55, 0.35)
    assert spec.throw.limits == (6.0, 58.0)
    assert spec.throw.target == (3.0, 0.0, 0.1)


@pytest.mark.parametrize("old, new, key, expected", [
    ("spacing: 0.02", "spacing: 0.07", "throw.fingers.spacing", "a contact spacing in [0, 2 × ball radius)"),
    ("start: 0.02}", "start: 0.2}", "throw.ball.start", "a start position on the fingers"),
    ("hand: {open: 0.33}", "hand: {open: 0.8}", "throw.hand.open", "an opening time in [0, duration)"),
    ("radius: 0.03,", "radius: -0.03,", "throw.ball.radius", "a ball radius > 0"),
    ("duration: 0.6 ", "duraton: 0.6 ", "throw.arm.duraton", "one of the keys"),
    ('- "e0*(1 - t/T_s + sin(2*pi*t/T_s)/(2*pi))"', '- "e0*(1 - s/T_s)"', "throw.arm.joints[1]", ""),
    ("  e0: 0.6 ", "  g: 0.6 ", "parameters.g", "a parameter name other than t"),
])
def test_bad_values_are_located(tmp_path, old, new, key, expected):
    err = error_for(variant(tmp_path, old, new))
    assert err.key_path == key
    assert err.line == line_of(TEXT.replace(old, new, 1), new)
    assert expected in str(err)


def test_joint_count_must_match_links(tmp_path):
    err = error_for(variant(tmp_path, "links: [0.55, 0.35]", "links: [0.55, 0.35, 0.1]"))
    assert err.key_path == "throw.arm.joints"
    assert "a list of 3 joint angle expressions" in str(err)


# ---------------------------------------------------------------- the command

@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("throw")
    result = run_cli("throw", EXAMPLE, "--trials", "40", "--seed", "2", "--out", out / "t.json",
                     "--plot", out / "t.png", "-q")
    return result, out


def test_throw_command_reports_the_nominal_throw(run):
    result, out = run
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    data = json.loads((out / "t.json").read_text())
    assert data["schema"] == "nhgen.throw/1" and data["spec"] == "throw_ball"
    nominal = data["nominal"]
    assert nominal["cause"] == "normal force"
    assert nominal["t_open"] == 0.33 and nominal["t_release"] > 0.33
    assert nominal["landing"]["hit"] is True
    assert data["limits"]["within"] is True
    assert data["limits"]["max_speed"] <= 6.0 and data["limits"]["max_acceleration"] <= 58.0
    trials = data["trials"]
    assert trials["n"] == 40 and trials["seed"] == 2 and trials["timing_noise"] == 0.005
    assert sum(trials["causes"].values()) == 40
    assert 0 <= trials["hit_rate"] <= 1 and trials["rigid"]["hits"] <= 40
    assert f"the ball leaves at t = {nominal['t_release']:.6f} s (normal force)" in result.stdout
    assert "the paper: about 40 %" in result.stdout
    assert (out / "t.png").stat().st_size > 10_000


def test_throw_is_deterministic_and_quiet_changes_only_stderr(run, tmp_path):
    result, out = run
    again = run_cli("throw", EXAMPLE, "--trials", "40", "--seed", "2", "--out", tmp_path / "t.json")
    assert again.returncode == 0
    assert "simulating the nominal throw" in again.stderr
    strip = lambda text: [line for line in text.splitlines() if not line.startswith(("throw written", "plot written"))]  # noqa: E731
    assert strip(again.stdout) == strip(result.stdout)
    a, b = json.loads((out / "t.json").read_text()), json.loads((tmp_path / "t.json").read_text())
    a.pop("timings"), b.pop("timings")
    assert a == b


def test_throw_plot_is_the_same_bytes_under_another_hash_seed(run, tmp_path):
    """The README's figure is rewritten byte for byte: the fixture's plot against one written
    under PYTHONHASHSEED=1 (and =0), a modest PNG at dpi 100 (1500 × 480 pixels)."""
    result, out = run
    first = (out / "t.png").read_bytes()
    for seed in ("0", "1"):
        again = run_cli("throw", EXAMPLE, "--trials", "40", "--seed", "2", "--out", tmp_path / "t.json",
                        "--plot", tmp_path / "t.png", "-q", env=subprocess_env(PYTHONHASHSEED=seed))
        assert again.returncode == 0, again.stderr
        assert (tmp_path / "t.png").read_bytes() == first
    assert 10_000 < len(first) < 200_000
    assert first[16:24] == (1500).to_bytes(4, "big") + (480).to_bytes(4, "big")  # IHDR width, height


def test_throw_refuses_other_kinds_and_bad_options(tmp_path):
    other = run_cli("throw", ROOT / "examples" / "planar3r_regrasp.yaml", "--out", tmp_path / "x.json", "-q")
    assert other.returncode == 2
    assert ("planar3r_regrasp.yaml is a regrasp spec: `nhgen throw` does not apply; "
            "use `nhgen regrasp " in other.stderr)
    bad = run_cli("throw", EXAMPLE, "--timing-noise", "-1", "-q")
    assert bad.returncode == 2 and "--timing-noise: expected a standard deviation >= 0" in bad.stderr
    same = run_cli("throw", EXAMPLE, "--out", EXAMPLE, "-q")
    assert same.returncode == 2 and "is the spec file itself" in same.stderr


def test_a_ball_that_is_never_released_fails(tmp_path):
    """Fingers far longer than the rolling distance and a pad pressed until the motion ends
    (the hand opens late in a motion that keeps N > 0): exit 1, 'not thrown'."""
    spec = variant(tmp_path, "hand: {open: 0.33}", "hand: {open: 0.59}")
    spec.write_text(spec.read_text().replace("name: throw_ball", "name: throw_late"))
    result = run_cli("throw", spec, "--trials", "0", "--out", tmp_path / "t.json", "-o", tmp_path / "gen", "-q")
    data = json.loads((tmp_path / "t.json").read_text())
    if data["nominal"]["cause"] in ("normal force", "fingertip", "at opening"):
        pytest.fail(f"expected the ball to stay in the hand, got {data['nominal']['cause']}")
    assert result.returncode == 1
    assert "the ball is not thrown" in result.stderr
    shutil.rmtree(tmp_path / "gen")


def test_a_motion_outside_its_domain_is_reported(tmp_path):
    """q1(t) = th0 + sqrt(0.3 - t) is not real once the hand opens at 0.33 s: exit 1 with a
    message, not NaN results or a hung integrator."""
    spec = variant(tmp_path, '"th0 + dth*(t/T_s - sin(2*pi*t/T_s)/(2*pi))"', '"th0 + sqrt(0.3 - t)"')
    spec.write_text(spec.read_text().replace("name: throw_ball", "name: throw_nan"))
    result = run_cli("throw", spec, "--trials", "0", "--out", tmp_path / "t.json", "-o", tmp_path / "gen", "-q")
    assert result.returncode == 1, result.stderr
    assert "the simulation failed: the equations of motion are not finite" in result.stderr
    assert "Traceback" not in result.stderr
