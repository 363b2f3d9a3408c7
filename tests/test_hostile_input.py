"""Hostile and careless input: spec text never runs, names never clash, outputs never lost.

Each test here failed before the fix it pins: a ``description`` with ``\"\"\"`` ran as code
when the kernels were imported; a parameter called like a state silently replaced it; ``--out``
could overwrite the spec; two writers of one output folder crashed on a fixed temporary name;
an empty batch raised inside numpy.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import EXAMPLES, run_cli
from gen.emit import render_files
from gen.backends import BACKENDS
from gen.emit.render import check_names, docstring_text
from gen.emit.write import write_file_atomic, write_tree_atomic
from gen.ir import PARAMETER, STATE, Argument, Kernel, KernelModule, ModuleMetadata, NameClash
from gen.runtime import load_kernels
from gen.spec.expressions import symbol

# Classic ways out of a docstring: close it, smuggle an escape, break the line in ways
# Python reads but a naive escaper misses, end on a backslash or a quote.
BREAKOUTS = [
    '"""\nPWNED = 1\n"""',
    '""" ; PWNED = 1 ; """',
    "'''\nPWNED = 1\n'''",
    'a quote at the end"',
    'two quotes at the end""',
    "a backslash at the end \\",
    '\\"""\nPWNED = 1\n"""',
    "\\N{LATIN SMALL LETTER A} \\x41 \\u0041 \\U00000041 \\0 \\n \\",
    "CR\rPWNED = 1\r",
    "CRLF\r\nPWNED = 1\r\n",
    "line separator\u2028PWNED = 1\u2029",
    "NUL \x00 and form feed \x0c and vertical tab \x0b",
    '# comment\n"""  # PWNED = 1\n',
    "{{ 7 * 7 }} {% raw %} {# jinja #}",
    "non-BMP \U0001F600 and a lone surrogate \ud800",
    "*/ #include <no_such_header.h> /* and **/ and */*/",
]


def _tiny_module(description: str) -> KernelModule:
    """One kernel, hand-built: G(x) = [[1], [a x1]] with parameter a."""
    x1, x2, a = symbol("x1"), symbol("x2"), symbol("a")
    x = Argument("x", (x1, x2), "state, last axis (x1, x2)", STATE)
    p = Argument("p", (a,), "parameters, last axis (a); None uses PARAMS' defaults", PARAMETER)
    G = Kernel("vector_fields", (x, p), __import__("sympy").Matrix([[1], [a * x1]]), (2, 1), "G",
               "Control vector fields. Shape (..., 2, 1).", checks_domain=True)
    margins = Kernel("domain_margins", (x, p), __import__("sympy").Matrix([1]), (1,), "margins",
                     "Always positive. Shape (..., 1).")
    return KernelModule("tiny", description, ("x1", "x2"), ("u1",), {"a": 2.0}, ("always",),
                        (G, margins), "0" * 64, ModuleMetadata(convention="given vector fields"))


@pytest.mark.parametrize("backend", sorted(BACKENDS))
@pytest.mark.parametrize("payload", BREAKOUTS, ids=range(len(BREAKOUTS)))
def test_description_cannot_escape_the_docstring(backend, payload, tmp_path):
    for name, text in render_files(_tiny_module(payload), backend).items():  # every file (C: .c, .h, .py)
        (tmp_path / name).write_text(text, encoding="utf-8")
    module = load_kernels(tmp_path, backend)  # the C backend compiles its source here
    assert not hasattr(module, "PWNED")
    assert payload in module.__doc__  # the docstring holds the text exactly, escapes undone


def test_c_sources_keep_spec_text_inside_their_comments():
    payload = "*/ #include <no_such_header.h> /* x **/ \x00 \u2028"
    files = render_files(_tiny_module(payload), "c")
    sources = {name: text for name, text in files.items() if name.endswith((".c", ".h"))}
    assert sources
    for name, text in sources.items():
        assert "*/ #include" not in text and "**/ " not in text, name
        assert "\x00" not in text and "\u2028" not in text, name
        # outside comments nothing of the payload remains: strip them and look
        import re
        assert "no_such_header" not in re.sub(r"/\*.*?\*/", "", text, flags=re.S), name


def test_docstring_text_escapes_every_quote_and_backslash():
    escaped = docstring_text('a"b\\c\rd\n')
    assert escaped == 'a\\"b\\\\c\\x0dd\n'
    assert eval('"""' + escaped + '"""') == 'a"b\\c\rd\n'  # the literal reads back as the text


def test_description_from_a_spec_does_not_run_on_import(tmp_path):
    payload = '"""\nimport pathlib; pathlib.Path("PWNED").write_text("x")\n"""'
    spec = tmp_path / "evil.yaml"
    spec.write_text(yaml.safe_dump({
        "name": "evil", "description": payload, "parameters": {"r": 1},
        "object": {"surface": "sphere", "radius": "r"},
        "fingers": [{"name": "f", "surface": "plane", "contact": "rolling"}]}), encoding="utf-8")
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q", "--backend", ",".join(sorted(BACKENDS)),
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for backend in sorted(BACKENDS):
        module = load_kernels(tmp_path / "out" / "evil", backend)
        assert payload in module.__doc__
    assert not (tmp_path / "PWNED").exists()


# -- name clashes -----------------------------------------------------------------------------

def _rolling_spec(tmp_path, parameters, radius, finger="f", extra=""):
    spec = tmp_path / "clash.yaml"
    spec.write_text(textwrap.dedent(f"""\
        name: clash
        parameters: {parameters}
        object: {{surface: sphere, radius: {radius}}}
        fingers:
          - {{name: {finger}, surface: plane, contact: rolling}}
        {extra}"""), encoding="utf-8")
    return spec


@pytest.mark.parametrize("parameters, radius, what", [
    ("{psi: 1.5}", "psi", "contact angle"),
    ("{omega_x: 1.5}", "omega_x", "an input"),
    ("{u_o: 3}", "u_o", "object's coordinate u"),
    ("{x_f: 3}", "1", "finger f's coordinate x"),
])
def test_parameter_named_like_a_state_or_input_is_refused(tmp_path, parameters, radius, what):
    spec = _rolling_spec(tmp_path, parameters, radius)
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q")
    assert result.returncode == 2, result.stderr
    name = parameters.strip("{}").split(":")[0]
    assert f"clash.yaml:2: parameters.{name}: expected a parameter name that is not also" in result.stderr
    assert what in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_finger_whose_states_would_shadow_the_objects_is_refused(tmp_path):
    spec = tmp_path / "o.yaml"  # finger o's chart coordinate u would be the state u_o, as the object's
    spec.write_text("name: o\nobject: {surface: sphere, radius: 1}\n"
                    "fingers:\n  - {name: o, surface: sphere, radius: 2, contact: rolling}\n", encoding="utf-8")
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q")
    assert result.returncode == 2, result.stderr
    assert "o.yaml:2: object.coordinates: expected names that do not clash" in result.stderr
    assert "'u_o' is already the state of finger o's coordinate u" in result.stderr


def test_system_input_named_like_a_state_is_refused(tmp_path):
    spec = tmp_path / "sys.yaml"
    spec.write_text("name: s\nsystem:\n  states: [a, b]\n  inputs: [b]\n  fields: {b: [1, 0]}\n",
                    encoding="utf-8")
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q")
    assert result.returncode == 2, result.stderr
    assert "sys.yaml:4: system.inputs[0]: expected names that do not clash" in result.stderr


def test_parameter_named_like_a_generated_definition_is_refused(tmp_path):
    # A radial surface's radius becomes the definition rho_o in every kernel.
    spec = tmp_path / "rev.yaml"
    spec.write_text("name: rev\nparameters: {rho_o: 2}\n"
                    "object: {surface: surface_of_revolution, profile: 1 + cos(v)/4}\n"
                    "fingers:\n  - {name: f, surface: plane, contact: soft_finger}\n", encoding="utf-8")
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q")
    assert result.returncode == 2, result.stderr
    assert "rev.yaml:2: parameters.rho_o:" in result.stderr
    assert "a derived quantity" in result.stderr


@pytest.mark.parametrize("name", ["_t0", "_C0", "_private"])
def test_names_starting_with_an_underscore_are_reserved(tmp_path, name):
    spec = _rolling_spec(tmp_path, "{" + name + ": 1}", name)
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q")
    assert result.returncode == 2, result.stderr
    assert f"parameters.{name}: expected a parameter name that does not start with _" in result.stderr


def test_ir_refuses_a_symbol_in_two_arguments_and_escaped_names_that_collide():
    s, x_ = symbol("x"), symbol("x_")
    x = Argument("x", (s,), "state", STATE)
    shared = Argument("p", (s,), "parameters", PARAMETER)
    with pytest.raises(NameClash, match="'x' would be both a state .* and a parameter"):
        check_names(Kernel("k", (x, shared), __import__("sympy").Matrix([s]), (1,), "o", "doc"))
    # ``x`` is printed as ``x_`` (it is the argument's name), so a symbol x_ would collide with it
    with pytest.raises(NameClash, match="'x_'"):
        check_names(Kernel("k", (Argument("x", (s, x_), "state", STATE),), __import__("sympy").Matrix([s + x_]),
                           (1,), "o", "doc"))


# -- outputs ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def chained(tmp_path_factory):
    """examples/chained_form.yaml copied to a tmp folder, with its kernels generated there."""
    folder = tmp_path_factory.mktemp("chained")
    spec = folder / "chained_form.yaml"
    spec.write_text((EXAMPLES / "chained_form.yaml").read_text(encoding="utf-8"), encoding="utf-8")
    result = run_cli("generate", spec, "-o", folder / "out", "-q")
    assert result.returncode == 0, result.stderr
    return spec


PLAN = ("--method", "ls", "--from", "0,0,0,0", "--to", "1,0.5,-0.5,0.3")


@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_plan_refuses_to_write_over_the_spec(chained, option):
    before = chained.read_bytes()
    extra = ("--out", chained.parent / "plan.json") if option == "--plot" else ()
    result = run_cli("plan", chained, *PLAN, "-o", chained.parent / "out", *extra,
                     option, chained.parent / "." / chained.name)
    assert result.returncode == 2, result.stderr
    # --plot is refused by its extension already (.yaml is no image format); --out by the check
    expected = "ending in a format matplotlib writes" if option == "--plot" else "is the spec file itself"
    assert f"{option} " in result.stderr and expected in result.stderr
    assert chained.read_bytes() == before


def test_plot_onto_a_spec_named_like_an_image_is_refused(chained):
    spec = chained.parent / "chained_form.svg"  # a spec may have any name
    spec.write_bytes(chained.read_bytes())
    result = run_cli("plan", spec, *PLAN, "-o", chained.parent / "out", "--out", chained.parent / "p.json",
                     "--plot", spec)
    assert result.returncode == 2, result.stderr
    assert "--plot " in result.stderr and "is the spec file itself" in result.stderr
    assert spec.read_bytes() == chained.read_bytes()


def test_plan_refuses_the_same_file_for_plan_and_plot(chained):
    target = chained.parent / "both.svg"  # an image name, so that only the clash is wrong
    result = run_cli("plan", chained, *PLAN, "-o", chained.parent / "out", "--out", target,
                     "--plot", target)
    assert result.returncode == 2, result.stderr
    assert "are the same file" in result.stderr
    assert not target.exists()


def test_regrasp_refuses_to_write_over_the_spec(tmp_path):
    spec = tmp_path / "r.yaml"
    spec.write_text((EXAMPLES / "planar3r_regrasp.yaml").read_text(encoding="utf-8"), encoding="utf-8")
    before = spec.read_bytes()
    result = run_cli("regrasp", spec, "--out", spec, "-o", tmp_path / "out")
    assert result.returncode == 2, result.stderr
    assert "is the spec file itself" in result.stderr
    assert spec.read_bytes() == before
    assert not (tmp_path / "out").exists()  # refused before any generation


def test_plan_output_is_replaced_atomically(chained):
    target = chained.parent / "plan.json"
    result = run_cli("plan", chained, *PLAN, "-o", chained.parent / "out", "--out", target, "-q")
    assert result.returncode == 0, result.stderr
    assert json.loads(target.read_text(encoding="utf-8"))["final_error"] < 1e-10
    assert not [p.name for p in chained.parent.iterdir() if p.name.startswith(".plan.json")]


def test_a_failed_write_leaves_the_previous_file_and_no_temporary(tmp_path):
    from gen.emit.write import atomic_path

    target = tmp_path / "plan.json"
    write_file_atomic(target, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half", encoding="utf-8")
            raise RuntimeError("disk full")
    assert target.read_text(encoding="utf-8") == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def _writer(args):
    root, k = args
    for i in range(15):
        write_tree_atomic(Path(root) / "out", {"a.txt": f"{k} {i}\n", "b.txt": f"{k} {i}\n"})
    return k


def test_concurrent_writers_of_one_folder_never_crash_and_one_result_wins(tmp_path):
    with multiprocessing.get_context("fork").Pool(6) as pool:
        assert sorted(pool.map(_writer, [(str(tmp_path), k) for k in range(6)])) == list(range(6))
    out = tmp_path / "out"
    a, b = (out / "a.txt").read_text(), (out / "b.txt").read_text()
    assert a == b  # both files from the same writer: one consistent result
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging or displaced folders


def test_concurrent_generate_into_one_folder(chained):
    import subprocess
    import sys

    from conftest import ROOT, subprocess_env

    out = chained.parent / "race"
    runs = [subprocess.Popen([sys.executable, str(ROOT / "cli.py"), "generate", str(chained), "-o", str(out),
                              "-q"], env=subprocess_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True) for _ in range(3)]
    for run in runs:
        _, err = run.communicate(timeout=300)
        assert run.returncode == 0, err
    reference = chained.parent / "out" / "chained_form"
    for name in ("numpy_kernels.py", "casadi_kernels.py", "manifest.json"):
        assert (out / "chained_form" / name).read_bytes() == (reference / name).read_bytes()
    assert sorted(p.name for p in out.iterdir()) == ["chained_form"]


# -- empty batches ------------------------------------------------------------------------------

@pytest.mark.slow  # derives an example (seconds)
def test_kernels_take_an_empty_batch(tmp_path):
    from gen.pipeline import generate

    # one fresh generation of the one example used (not the session's every example: under
    # pytest-xdist this module and tests/test_golden.py run in different processes)
    write_tree_atomic(tmp_path / "sphere_on_sphere", generate(EXAMPLES / "sphere_on_sphere.yaml", ("numpy",)).files)
    k = load_kernels(tmp_path / "sphere_on_sphere")
    n, m = len(k.STATE), len(k.INPUTS)
    assert k.vector_fields(np.zeros((0, n))).shape == (0, n, m)
    assert k.rhs(np.zeros((0, n)), np.zeros((0, m))).shape == (0, n)
    assert k.vector_fields(np.zeros((3, 0, n))).shape == (3, 0, n, m)
    assert k.domain_margins(np.zeros((0, n))).shape == (0, len(k.DOMAIN_CONDITIONS))
    assert k.singular(np.zeros((0, n))).shape == (0,)
    k.check_domain(np.zeros((0, n)))  # nothing to refuse


@pytest.mark.parametrize("radius, parameters", [("1e400", "{}"), ("1e200**2", "{}"), ("a*a", "{a: 1e300}")])
def test_shape_values_beyond_floating_point_range_are_refused(tmp_path, radius, parameters):
    spec = _rolling_spec(tmp_path, parameters, radius)
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q")
    assert result.returncode == 2, result.stderr
    assert "clash.yaml:3: object.radius: expected a number within floating-point range" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_chart_that_overflows_floating_point_is_refused(tmp_path):
    spec = _rolling_spec(tmp_path, "{}", "1e200")  # finite, but c_u × c_v ~ 1e400
    result = run_cli("generate", spec, "-o", tmp_path / "out", "-q")
    assert result.returncode == 2, result.stderr
    assert "clash.yaml:3: object:" in result.stderr and "overflow floating point" in result.stderr
    assert "Traceback" not in result.stderr
