"""The CLI's exit-code and message contract under hostile or careless use (issue 9).

0 success; 1 ``--check`` found changes or planning failed; 2 bad spec, bad state or bad
usage; 130 interrupted — never a Python traceback, and the message names what was wrong
and what was expected.
"""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import EXAMPLES, GOLDEN_ROOT, ROOT, run_cli, sigint_for_children, subprocess_env

CHAINED = EXAMPLES / "chained_form.yaml"
REGRASP = EXAMPLES / "planar3r_regrasp.yaml"
FROM, TO = "0,0,0,0", "1,0.5,-0.5,0.3"

# a small holonomic system with a lie: section: [g1, g2] = 0, rank 2 of 3 at every depth
HOLONOMIC = """\
name: flat
system:
  states: [x1, x2, x3]
  inputs: [u1, u2]
  fields:
    u1: [1, 0, 0]
    u2: [0, 1, 0]
lie: {depth: 2}
"""

# the chained form with two inputs; LIE_LINE is the line of its lie: entry
SYSTEM = """\
name: chain
parameters: PARAMETERS
system:
  states: [x1, x2, x3, x4]
  inputs: [u1, u2]
  fields:
    u1: [1, 0, x2, x3]
    u2: [0, 1, 0, 0]
LIE
"""
LIE_LINE = SYSTEM.splitlines().index("LIE") + 1


def system_spec(lie="lie: {depth: 4}", parameters="{}"):
    return SYSTEM.replace("LIE", lie).replace("PARAMETERS", parameters)


def tree(root: Path) -> dict:
    return {p.relative_to(root).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*")) if "__pycache__" not in p.parts}


def assert_clean(result, code: int, *words):
    """Exit ``code``, no traceback, and every one of ``words`` in stderr."""
    assert result.returncode == code, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    for word in words:
        assert word in result.stderr, (word, result.stderr)


def assert_usage_error(result, option: str, *words):
    """argparse's ``usage: … error: argument OPTION: …`` with exit 2."""
    assert_clean(result, 2, f"error: argument {option}: ", *words)
    assert result.stderr.startswith("usage: nhgen "), result.stderr


@pytest.fixture(scope="module")
def kernels(tmp_path_factory) -> Path:
    """An output root holding chained_form/ and flat/, generated once for this module."""
    root = tmp_path_factory.mktemp("hostile_out")
    flat = tmp_path_factory.mktemp("hostile_specs") / "flat.yaml"
    flat.write_text(HOLONOMIC, encoding="utf-8")
    result = run_cli("generate", CHAINED, flat, "-o", root, "-q")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in root.iterdir()) == ["chained_form", "flat"]
    return root


# -- 1. paths and values that used to end in a traceback --------------------------------


@pytest.fixture
def a_file(tmp_path) -> Path:
    path = tmp_path / "somefile.txt"
    path.write_text("not a folder\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("where", ["under_file", "folder"])
@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_plan_output_file_under_a_file_or_at_a_folder(tmp_path, a_file, where, option):
    out = tmp_path / "out"
    target = a_file / "plan.png" if where == "under_file" else tmp_path
    result = run_cli("plan", CHAINED, "--from", FROM, "--to", TO, "-o", out, option, target)
    if where == "under_file":
        assert_usage_error(result, option, f"'{a_file}' is a file, not a folder")
    else:
        assert_usage_error(result, option, "expected a file name", "is an existing folder")
    assert not out.exists(), "the kernels were generated before the option was checked"


@pytest.mark.parametrize("command", ["generate", "plan", "regrasp"])
def test_output_root_that_is_a_file_or_under_one(tmp_path, a_file, command):
    spec = REGRASP if command == "regrasp" else CHAINED
    extra = ("--from", FROM, "--to", TO) if command == "plan" else ()
    for root, words in ((a_file, ("expected a folder", "is an existing file")),
                        (a_file / "sub", (f"'{a_file}' is a file, not a folder",))):
        result = run_cli(command, spec, *extra, "-o", root, "--out" if command != "generate" else "-q",
                         *((tmp_path / "p.json",) if command != "generate" else ()))
        assert_usage_error(result, "-o/--output", *words)
    assert a_file.read_text(encoding="utf-8") == "not a folder\n"


@pytest.mark.parametrize("command", ["plan", "regrasp"])
def test_unknown_plot_extension_lists_the_formats(tmp_path, command):
    spec = REGRASP if command == "regrasp" else CHAINED
    extra = ("--from", FROM, "--to", TO) if command == "plan" else ()
    out = tmp_path / "out"
    result = run_cli(command, spec, *extra, "-o", out, "--plot", tmp_path / "x.xyz")
    assert_usage_error(result, "--plot", "expected a file name ending in a format matplotlib writes",
                       ".png", ".pdf", ".svg", "x.xyz")
    assert not out.exists()


BAD_VALUES = [
    # (command, spec, option, value, words of the message)
    ("analyze", CHAINED, "--samples", "0", "expected a whole number >= 1; got '0'"),
    ("analyze", CHAINED, "--samples", "-5", "expected a whole number >= 1; got '-5'"),
    ("analyze", CHAINED, "--samples", "many", "expected a whole number; got 'many'"),
    ("analyze", CHAINED, "--depth", "0", "expected a whole number >= 1; got '0'"),
    ("regrasp", REGRASP, "--p-feasible", "0", "expected a probability strictly between 0 and 1; got '0'"),
    ("regrasp", REGRASP, "--p-feasible", "2", "expected a probability strictly between 0 and 1; got '2'"),
    ("regrasp", REGRASP, "--p-feasible", "nan", "expected a finite number; got 'nan'"),
    ("regrasp", REGRASP, "--seed", "-1", "expected a non-negative whole number (a seed); got '-1'"),
    ("regrasp", REGRASP, "--samples", "-3", "expected a whole number >= 1; got '-3'"),
    ("regrasp", REGRASP, "--samples", "0", "expected a whole number >= 1; got '0'"),
    ("plan", CHAINED, "-T/--T", "0", "expected a finite time >= 0.001; got '0'"),
    ("plan", CHAINED, "-T/--T", "-1", "expected a finite time >= 0.001; got '-1'"),
    ("plan", CHAINED, "-T/--T", "1e-9", "expected a finite time >= 0.001; got '1e-9'"),
    ("plan", CHAINED, "-T/--T", "nan", "expected a finite number; got 'nan'"),
    ("plan", CHAINED, "-T/--T", "inf", "expected a finite number; got 'inf'"),
    ("generate", CHAINED, "--backend", "", "expected at least one of numpy, casadi, c; got ''"),
    ("generate", CHAINED, "--backend", " , ", "expected at least one of numpy, casadi, c"),
    ("generate", CHAINED, "--backend", "numpy,numpy", "expected each backend at most once; got 'numpy' twice"),
]


@pytest.mark.parametrize("command,spec,option,value,words", BAD_VALUES,
                         ids=[f"{c}{o.split('/')[-1]}={v!r}" for c, _, o, v, _ in BAD_VALUES])
def test_bad_option_values_are_usage_errors_before_any_work(tmp_path, command, spec, option, value, words):
    out = tmp_path / "out"
    flag = option.split("/")[-1]
    extra = {"plan": ("--from", FROM, "--to", TO, "--out", tmp_path / "p.json", "-o", out),
             "regrasp": ("--out", tmp_path / "p.json", "-o", out),
             "generate": ("-o", out), "analyze": ()}[command]
    result = run_cli(command, spec, f"{flag}={value}", *extra)
    assert_usage_error(result, option, words)
    assert not out.exists() and not (tmp_path / "p.json").exists()
    assert result.stdout == ""


def test_option_value_checks_accept_their_bounds():
    import cli

    assert cli.positive_int("1") == 1 and cli.seed("0") == 0
    assert cli.horizon("0.001") == 0.001 and cli.horizon("1e6") == 1e6
    assert cli.probability("0.999") == 0.999
    assert cli.backend_list(" casadi , numpy ") == ("casadi", "numpy")
    for check, value in ((cli.positive_int, "1.5"), (cli.probability, "1"), (cli.horizon, "0.000999")):
        with pytest.raises(argparse.ArgumentTypeError):
            check(value)


# -- 2. Ctrl-C ------------------------------------------------------------------------------


def test_ctrl_c_exits_130_with_one_line_and_keeps_earlier_outputs(kernels, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(kernels, out)
    before = tree(out)
    # the ellipsoid takes far longer than 1.5 s to derive; chained_form's folder exists already
    with sigint_for_children():  # Ctrl-C must reach it even when pytest runs in the background
        process = subprocess.Popen([sys.executable, str(ROOT / "cli.py"), "generate", str(EXAMPLES / "ellipsoid_on_plane.yaml"),
                                    str(CHAINED), "-o", str(out), "-q"], cwd=tmp_path, env=subprocess_env(),
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.5)
    assert process.poll() is None, "the generation ended before it could be interrupted"
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, (process.returncode, stderr)
    assert stderr == "nhgen: interrupted\n", stderr
    assert stdout == ""
    assert tree(out) == before, "an interrupted run changed the previous outputs or left temp folders"


# -- 3. values that were silently accepted -------------------------------------------------


def test_duplicate_names_in_a_state_are_refused_before_generation(tmp_path):
    out = tmp_path / "out"
    result = run_cli("plan", CHAINED, "--from", "x1=0,x1=1,x2=0,x3=0,x4=0", "--to", TO, "-o", out,
                     "--out", tmp_path / "p.json")
    assert_clean(result, 2, "nhgen: --from: expected each state at most once; got 'x1' twice")
    assert not out.exists() and not (tmp_path / "p.json").exists()


def test_two_specs_with_one_name_are_refused_and_nothing_is_written(tmp_path):
    (tmp_path / "first.yaml").write_text(system_spec(), encoding="utf-8")
    (tmp_path / "second.yaml").write_text(system_spec().replace("[1, 0, x2, x3]", "[1, 0, x2, x2]"),
                                          encoding="utf-8")
    out = tmp_path / "out"
    result = run_cli("generate", "first.yaml", "second.yaml", "-o", out, cwd=tmp_path)
    assert_clean(result, 2, "first.yaml and second.yaml both have name: chain", "expected one spec per name")
    assert not out.exists()
    assert "wrote" not in result.stdout


# -- 4. the lie: section ----------------------------------------------------------------------


def spec_error_line(stderr: str) -> str:
    assert stderr.startswith("nhgen: bad spec\n"), stderr
    return stderr.splitlines()[1]


@pytest.mark.parametrize("command", ["generate", "analyze"])
def test_unknown_key_under_lie_is_a_located_spec_error(tmp_path, command):
    (tmp_path / "c.yaml").write_text(system_spec("lie: {depth: 4, dpeth: 3}"), encoding="utf-8")
    result = run_cli(command, "c.yaml", "-q", *(("-o", tmp_path / "out") if command == "generate" else ()),
                     cwd=tmp_path)
    assert_clean(result, 2)
    assert spec_error_line(result.stderr) == (
        f"c.yaml:{LIE_LINE}: lie.dpeth: expected one of the keys basis, depth (in lie); got unknown key 'dpeth'")
    assert "hint: did you mean 'depth'?" in result.stderr


BAD_LABELS = {
    # id -> (basis list, index of the bad label, words of the message)
    "generator_beyond_inputs": ("[g1, g2, '[g1,g3]']", 2,
                                "expected a P. Hall basis label such as [g1,g2] up to degree 4 on g1..g2; "
                                "got '[g1,g3]' (there are only 2 input fields, g1..g2)"),
    "not_in_hall_order": ("[g1, '[g2,g1]']", 1, "got '[g2,g1]' (brackets are written in P. Hall order"),
    "degree_above_depth": ("[g1, '[g1,[g1,[g1,[g1,g2]]]]']", 1, "(its degree 5 is above the depth 4)"),
    "malformed": ("[g1, '[g1 g2]']", 1, "expected a P. Hall basis label such as g1 or [g1,g2]; got '[g1 g2]'"),
    "not_a_label": ("[g1, x1]", 1, "expected a P. Hall basis label such as g1 or [g1,g2]; got 'x1'"),
    "repeated": ("[g1, g2, g1]", 2, "expected each basis label at most once; got 'g1' again (first at lie.basis[0])"),
}


@pytest.mark.parametrize("case", sorted(BAD_LABELS))
def test_a_bad_basis_label_is_a_located_spec_error(tmp_path, case):
    labels, index, words = BAD_LABELS[case]
    (tmp_path / "c.yaml").write_text(system_spec(f"lie: {{depth: 4, basis: {labels}}}"), encoding="utf-8")
    out = tmp_path / "out"
    result = run_cli("generate", "c.yaml", "-o", out, "-q", cwd=tmp_path)
    assert_clean(result, 2)
    line = spec_error_line(result.stderr)
    assert line.startswith(f"c.yaml:{LIE_LINE}: lie.basis[{index}]: "), line
    assert words in line, line
    assert "note:" not in result.stderr
    assert not out.exists()


def test_analyze_depth_below_a_basis_label_is_a_located_spec_error(tmp_path):
    (tmp_path / "c.yaml").write_text(system_spec("lie: {depth: 4, basis: [g1, g2, '[g1,g2]', '[g1,[g1,g2]]']}"),
                                     encoding="utf-8")
    result = run_cli("analyze", "c.yaml", "--depth", "2", "-q", cwd=tmp_path)
    assert_clean(result, 2)
    assert spec_error_line(result.stderr).startswith(
        f"c.yaml:{LIE_LINE}: lie.basis[3]: expected a P. Hall basis label such as [g1,g2] up to degree 2 "
        "on g1..g2; got '[g1,[g1,g2]]' (its degree 3 is above the depth 2)")


# -- 5. messages that misled --------------------------------------------------------------------


def test_parameters_may_use_earlier_parameters(tmp_path):
    (tmp_path / "c.yaml").write_text(system_spec(parameters="{a: 1/2, b: 2*a + 1}").replace(
        "[0, 1, 0, 0]", "[0, b, 0, 0]"), encoding="utf-8")
    result = run_cli("describe", "c.yaml", cwd=tmp_path)
    assert_clean(result, 0)
    assert "params p  = a=0.5, b=2" in result.stdout, result.stdout


def test_a_parameter_used_before_it_is_declared_says_so_plainly(tmp_path):
    (tmp_path / "c.yaml").write_text(system_spec(parameters="{b: 2*a, a: 1}"), encoding="utf-8")
    result = run_cli("describe", "c.yaml", cwd=tmp_path)
    assert_clean(result, 2, "hint: this value must be constant: numbers, pi, E and the functions of them; "
                            "no parameter is declared before this one")
    assert spec_error_line(result.stderr).startswith("c.yaml:2: parameters.b: expected "), result.stderr


def test_a_bad_state_value_gets_a_plain_message(kernels, tmp_path):
    result = run_cli("plan", CHAINED, "--from", "0,0,foo,0", "--to", TO, "-o", kernels,
                     "--out", tmp_path / "p.json")
    assert_clean(result, 2)
    assert result.stderr.splitlines()[-1].startswith(
        "nhgen: --from: value 3: expected a number or a constant expression (numbers, pi, E, + - * / **, "
        "functions); got 'foo'"), result.stderr
    assert "declared parameters" not in result.stderr and "<spec>" not in result.stderr
    result = run_cli("plan", CHAINED, "--from", FROM, "--to", "x1=1,x2=0,x3=0,x4=sqrt(-1)", "-o", kernels,
                     "--out", tmp_path / "p.json")
    assert_clean(result, 2, "nhgen: --to: x4: expected a number or a constant expression", "'sqrt(-1)'")
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_a_large_document_without_aliases_names_the_limit_not_aliases(tmp_path):
    from gen.spec.yaml_loader import MAX_NODES

    items = ", ".join(["0"] * MAX_NODES)
    (tmp_path / "big.yaml").write_text(f"name: big\nbig: [{items}]\n", encoding="utf-8")
    result = run_cli("describe", "big.yaml", cwd=tmp_path)
    assert_clean(result, 2, f"expected a document of at most {MAX_NODES} nodes")
    assert "alias" not in result.stderr, result.stderr


def test_a_document_blown_up_by_aliases_says_so(tmp_path):
    from gen.spec.yaml_loader import MAX_NODES

    row = ", ".join(["0"] * 1000)
    uses = ", ".join(["*row"] * (MAX_NODES // 1000 + 1))
    (tmp_path / "bomb.yaml").write_text(f"name: bomb\nrow: &row [{row}]\nmany: [{uses}]\n", encoding="utf-8")
    result = run_cli("describe", "bomb.yaml", cwd=tmp_path)
    assert_clean(result, 2, f"expected a document of at most {MAX_NODES} nodes", "alias")


def test_ls_on_a_holonomic_system_with_lie_says_not_controllable(kernels, tmp_path):
    (tmp_path / "flat.yaml").write_text(HOLONOMIC, encoding="utf-8")
    result = run_cli("plan", "flat.yaml", "--method", "ls", "--from", "0,0,0", "--to", "1,0,0", "-o", kernels,
                     "--out", tmp_path / "p.json", cwd=tmp_path)
    assert_clean(result, 2, "nhgen: the ls planner does not apply to flat: the system is not controllable",
                 "span rank 2 of 3", "nhgen analyze flat.yaml")
    assert "add lie:" not in result.stderr
    assert not (tmp_path / "p.json").exists()


# -- 6. the default planner -----------------------------------------------------------------------


def test_default_method_on_the_chained_form_is_ls_and_says_why(kernels, tmp_path):
    reason = json.loads((kernels / "chained_form" / "manifest.json").read_text())["triangular_form"]["unavailable"]
    out = tmp_path / "p.json"
    result = run_cli("plan", CHAINED, "--from", FROM, "--to", TO, "-o", kernels, "--out", out)
    assert_clean(result, 0, f"method: ls (no triangular form: {reason})")
    data = json.loads(out.read_text())
    assert data["method"] == "ls" and data["final_error"] < 1e-9
    assert data["to"] == [1.0, 0.5, -0.5, 0.3]


def test_triangular_on_the_chained_form_exits_2_with_the_reason(kernels, tmp_path):
    reason = json.loads((kernels / "chained_form" / "manifest.json").read_text())["triangular_form"]["unavailable"]
    result = run_cli("plan", CHAINED, "--method", "triangular", "--from", FROM, "--to", TO, "-o", kernels,
                     "--out", tmp_path / "p.json")
    assert_clean(result, 2, f"nhgen: the triangular planner does not apply to chained_form: {reason}; "
                            "use --method ls")
    assert "Z_STATE" not in result.stderr and not (tmp_path / "p.json").exists()


def test_no_planner_applies_names_both_reasons(kernels, tmp_path):
    (tmp_path / "flat.yaml").write_text(HOLONOMIC, encoding="utf-8")
    result = run_cli("plan", "flat.yaml", "--from", "0,0,0", "--to", "1,0,0", "-o", kernels,
                     "--out", tmp_path / "p.json", cwd=tmp_path)
    assert_clean(result, 2, "nhgen: no planner applies to flat: triangular: not a rolling-contact spec; "
                            "ls: the system is not controllable")


def test_default_method_picks_triangular_where_there_is_a_triangular_form(tmp_path, capsys):
    """The README's main command (harmonic_on_plane) keeps the triangular planner by default."""
    import cli
    from gen.runtime import load_kernels
    from gen.spec import load_spec

    folder = tmp_path / "harmonic_on_plane"
    shutil.copytree(GOLDEN_ROOT / "harmonic_on_plane", folder)
    z = json.loads((folder / "manifest.json").read_text())["triangular_form"]["z"]
    args = cli.build_parser().parse_args(["plan", str(EXAMPLES / "harmonic_on_plane.yaml"), "--from", "0",
                                          "--to", "0"])
    assert args.method == "auto"
    spec = load_spec(args.spec)
    assert cli._choose_method(args, spec, folder, load_kernels(folder)) == "triangular"
    assert capsys.readouterr().err == f"method: triangular (triangular form in z = ({', '.join(z)}))\n"
