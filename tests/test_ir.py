"""The kernel IR and the backend registry, unit tier: modules built by hand (no spec, no
derivation), rendered with every registered backend. Runs in seconds."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import sympy

from conftest import GOLDEN_ROOT, subprocess_env
from gen.backends import BACKENDS, DEFAULT_BACKENDS, Backend
from gen.emit import render_files, write_tree_atomic
from gen.ir import (AUXILIARY, INPUT, PARAMETER, STATE, Argument, IRError, Kernel, KernelModule,
                    ModuleMetadata, NameClash, column, parameter_argument, prune_definitions,
                    select_columns)
from gen.runtime import LOADERS, load_kernels

x1, x2, u1, a, b, lam, r = sympy.symbols("x1 x2 u1 a b l r", real=True)
X = Argument("x", (x1, x2), "state, last axis (x1, x2)", STATE)
U = Argument("u", (u1,), "inputs, last axis (u1)", INPUT)
P = parameter_argument((a, b))
LAM = Argument("lam", (lam,), "a phase, last axis (1)", AUXILIARY)


def _module(with_domain=True, checks=True, **changes):
    G = sympy.Matrix([[sympy.cos(x2) * r], [a * x1 + b]])
    kernels = [
        Kernel("vector_fields", (X, P), G, (2, 1), "G", "fields", definitions=((r, 1 + x1 ** 2),),
               checks_domain=checks and with_domain),
        Kernel("rhs", (X, U, P), G * u1, (2,), "xdot", "rhs", definitions=((r, 1 + x1 ** 2),),
               checks_domain=checks and with_domain),
        Kernel("phase", (LAM, P), column([a * lam, sympy.sin(lam) + b]), (2,), "ph", "phase of lam"),
    ]
    both = Kernel("both", (X, P), sympy.Matrix([[x1, x2, a]]), (1, 3), "B", "both",
                  checks_domain=checks and with_domain)
    kernels += [both, select_columns(both, "tail", (1, 2), "T", "columns 1, 2")]
    domain = ()
    if with_domain:
        kernels.append(Kernel("domain_margins", (X, P), column([1 - x1 ** 2]), (1,), "margins", "margins"))
        domain = ("|x1| < 1",)
    fields = dict(name="hand", description="hand-built", state=("x1", "x2"), inputs=("u1",),
                  params={"a": 2.0, "b": -0.5}, domain=domain, kernels=tuple(kernels), spec_hash="0" * 64,
                  metadata=ModuleMetadata(convention="test"), kind="fields")
    fields.update(changes)
    return KernelModule(**fields)


def _load(module, tmp_path, backend):
    folder = tmp_path / backend
    write_tree_atomic(folder, render_files(module, backend))
    return load_kernels(folder, backend)


# -- construction errors --------------------------------------------------------------------

def test_an_output_symbol_that_is_no_argument_is_refused():
    stray = sympy.Symbol("stray", real=True)
    with pytest.raises(IRError, match=r"kernel 'k': its output uses stray, which is no entry of its arguments \(x, p\)"):
        Kernel("k", (X, P), column([x1 + stray]), (1,), "o", "doc")


def test_a_definition_may_use_only_arguments_and_earlier_definitions():
    s1, s2 = sympy.symbols("s1 s2", real=True)
    Kernel("k", (X,), column([s2]), (1,), "o", "doc", definitions=((s1, x1), (s2, s1 + 1)))
    with pytest.raises(IRError, match="definition 's1' uses s2"):
        Kernel("k", (X,), column([s1]), (1,), "o", "doc", definitions=((s1, s2), (s2, x1)))


def test_prune_definitions_keeps_what_the_outputs_need_transitively_in_order():
    s1, s2, s3, s4 = sympy.symbols("s1 s2 s3 s4", real=True)
    defs = ((s1, x1), (s2, x2 ** 2), (s3, s1 + 1), (s4, s3 * x2))  # s2 is needed by nothing
    assert prune_definitions(defs, [s4 + a]) == ((s1, x1), (s3, s1 + 1), (s4, s3 * x2))
    assert prune_definitions(defs, [s1, x2]) == ((s1, x1),)
    assert prune_definitions(defs, [a * x1]) == ()
    free = {}  # the memo is filled with the free symbols of every kept definition, nothing else
    assert prune_definitions(defs, column([s3, s2]), free) == ((s1, x1), (s2, x2 ** 2), (s3, s1 + 1))
    assert free == {s1: {x1}, s2: {x2}, s3: {s1}}
    # the pruned definitions are valid kernel definitions for those outputs
    Kernel("k", (X,), column([s4]), (1,), "o", "doc", definitions=prune_definitions(defs, [s4]))


def test_checks_domain_without_domain_margins_is_refused():
    with pytest.raises(IRError, match="kernels vector_fields, rhs, both check the domain .* no .domain_margins. kernel"):
        _module(with_domain=False, checks=True, kernels=_module(checks=True).kernels[:4])


def test_names_that_clash_are_refused_on_construction():
    with pytest.raises(NameClash, match="'x1' would be both a state .* and a parameter"):
        Kernel("k", (X, Argument("p", (x1,), "parameters", PARAMETER)), column([x1]), (1,), "o", "doc")
    with pytest.raises(NameClash, match="derived quantity"):
        Kernel("k", (X,), column([x1]), (1,), "o", "doc", definitions=((x1, x2),))


def test_other_malformed_modules_are_refused():
    with pytest.raises(IRError, match="role 'weird'"):
        Argument("x", (x1,), "state", "weird")
    with pytest.raises(IRError, match="parameter argument 'p' has entries"):
        _module(params={"b": 1.0, "a": 2.0})
    with pytest.raises(IRError, match="two kernels are named"):
        k = _module().kernels
        _module(kernels=k + (k[0],))
    with pytest.raises(IRError, match="selects columns of 'missing'"):
        _module(kernels=_module().kernels + (Kernel("t2", (X, P), sympy.Matrix([[x1]]), (1, 1), "T", "t",
                                                     select=("missing", (0,)), checks_domain=True),))


def test_module_fields_are_frozen():
    module = _module()
    with pytest.raises(TypeError):
        module.params["a"] = 3.0
    with pytest.raises(AttributeError):
        module.metadata.convention = "changed"
    assert not hasattr(module, "extra")


# -- rendering ------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_every_backend_renders_and_loads_a_hand_built_module(backend, tmp_path):
    module = _module()
    files = render_files(module, backend)
    assert sorted(files) == sorted(o for _, o in BACKENDS[backend].outputs("hand"))
    for name, text in files.items():
        opening = '"""hand: ' if name.endswith(".py") else "/* hand: "  # the shared header (C: a comment)
        assert text.startswith(opening) and "Spec sha256: " + "0" * 64 in text, name
    k = _load(module, tmp_path, backend)
    assert k.KERNELS == ("vector_fields", "rhs", "phase", "both", "tail", "domain_margins")


def test_a_module_without_domain_margins_has_no_domain_helpers(tmp_path):
    module = _module(with_domain=False)
    for backend in BACKENDS:
        for text in render_files(module, backend).values():
            for absent in ("SingularityError", "check_domain", "def singular", "DOMAIN_CONDITIONS",
                           "DOMAIN_TOLERANCE", "check=True"):
                assert absent not in text, (backend, absent)
    k = _load(module, tmp_path, "numpy")
    assert not hasattr(k, "check_domain") and k.STATE == ("x1", "x2")


def test_a_module_with_domain_margins_checks_where_the_ir_says(tmp_path):
    k = _load(_module(), tmp_path, "numpy")
    with pytest.raises(k.SingularityError, match=r"\|x1\| < 1"):
        k.rhs(np.array([2.0, 0.0]), np.array([1.0]))
    assert np.all(np.isfinite(k.rhs(np.array([2.0, 0.0]), np.array([1.0]), check=False)))
    with pytest.raises(k.SingularityError):
        k.tail(np.array([2.0, 0.0]))
    k.phase(np.array([3.0]))  # no state argument: no check (and no ``check`` keyword)
    with pytest.raises(TypeError):
        k.phase(np.array([3.0]), check=False)


def test_a_parameter_role_argument_defaults_to_params_whatever_its_name(tmp_path):
    theta = Argument("theta", (a, b), "parameters", PARAMETER)
    k = Kernel("phase", (LAM, theta), column([a * lam + b]), (1,), "ph", "phase")
    module = KernelModule("named", "", (), (), {"a": 2.0, "b": -0.5}, (), (k,), "0" * 64, kind="regrasp")
    text = render_files(module, "numpy")["numpy_kernels.py"]
    assert "def phase(lam, theta=None, ):" in text and "STATE =" not in text and "INPUTS =" not in text
    loaded = _load(module, tmp_path, "numpy")
    assert loaded.phase(np.array([3.0]))[0] == pytest.approx(5.5)
    assert loaded.phase(np.array([3.0]), np.array([1.0, 0.0]))[0] == pytest.approx(3.0)


def test_numpy_and_casadi_agree_on_a_hand_built_module(tmp_path):
    module = _module()
    kn, kc = _load(module, tmp_path, "numpy"), _load(module, tmp_path, "casadi")
    rng = np.random.default_rng(0)
    p = np.array(list(module.params.values()))
    for _ in range(5):
        x, u, l = rng.uniform(-0.9, 0.9, 2), rng.uniform(-1, 1, 1), rng.uniform(0, 1, 1)
        for name, args in (("vector_fields", (x,)), ("rhs", (x, u)), ("phase", (l,)), ("tail", (x,)),
                           ("domain_margins", (x,))):
            numeric = getattr(kn, name)(*args, p)
            symbolic = np.array(getattr(kc, name)(*args, p)).reshape(numeric.shape)
            assert np.allclose(numeric, symbolic, rtol=1e-13, atol=1e-14), name


# -- the registry and the runtime -----------------------------------------------------------

def test_every_backend_is_complete_and_loadable_without_the_generator():
    for name, backend in BACKENDS.items():
        assert isinstance(backend, Backend) and backend.name == name
        assert backend.loader in LOADERS
        assert backend.printer() is not None


def test_load_kernels_reads_the_manifest(tmp_path):
    module = _module()
    files = render_files(module, "numpy")
    folder = tmp_path / "m"
    files = {"elsewhere.py": files["numpy_kernels.py"],
             "manifest.json": json.dumps({"outputs": {"numpy": {"files": ["elsewhere.py"], "entry": "elsewhere.py",
                                                                  "loader": "python_module"}}})}
    write_tree_atomic(folder, files)
    assert load_kernels(folder).KERNELS[0] == "vector_fields"


IMPORT_CHECK = ("import sys; from gen.runtime import load_kernels; k = load_kernels(sys.argv[1], sys.argv[2]); "
                "assert k.KERNELS; bad = [m for m in ('sympy', 'jinja2', 'gen.emit', 'gen.ir', 'yaml') "
                "if m in sys.modules]; assert not bad, bad")


@pytest.mark.parametrize("backend", DEFAULT_BACKENDS)  # the goldens' backends (c: tests/test_c_backend.py)
def test_loading_generated_kernels_imports_no_sympy_nor_jinja2(backend):
    folders = sorted(p.parent for p in GOLDEN_ROOT.glob("*/manifest.json"))
    assert folders
    for folder in folders:
        result = subprocess.run([sys.executable, "-c", IMPORT_CHECK, str(folder), backend], env=subprocess_env(),
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, f"{folder} ({backend}): {result.stderr[-2000:]}"
