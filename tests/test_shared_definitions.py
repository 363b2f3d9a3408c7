"""Kernel.shared_definitions and Kernel.sorted_terms (gen/ir.py; the spatial regrasp kernels
set both): the emitter takes the definitions as statements as they are and CSEs the outputs
only, the printers keep sympy's argument order — and the rendered numpy kernel is the same
function as with the defaults (evaluated here against the expressions inlined and lambdified
by sympy, an independent evaluation)."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import sympy

from gen.emit.render import render_module
from gen.emit.statements import ConstantPool, kernel_body
from gen.ir import AUXILIARY, Argument, Kernel, KernelModule, ModuleMetadata, column, parameter_argument

lam, s0, s1, a = sympy.symbols("lmbda s0 s1 a", real=True)
d1, d2, d3 = sympy.symbols("d1 d2 d3", real=True)
LAM = Argument("lam", (lam,), "phase", AUXILIARY)
SIGMA = Argument("sigma", (s0, s1), "sample", AUXILIARY)
P = parameter_argument((a,))
DEFS = ((d1, sympy.cos(s0) * a + lam), (d2, d1 ** 2 - sympy.sin(s1) * d1 + sympy.pi * s1), (d3, d2 / (1 + d1 ** 2)))
ENTRIES = [d3 + d1 * d2, sympy.sqrt(1 + d2 ** 2) - s1 * lam * sympy.Rational(3, 7), (d1 + d2 + d3) ** 3]


def _module(**flags):
    kernel = Kernel("f", (LAM, SIGMA, P), column(ENTRIES), (3,), "f", "test", definitions=DEFS, **flags)
    return KernelModule(name="shared_test", description="test", state=(), inputs=(), params={"a": 1.5},
                        domain=(), kernels=(kernel,), spec_hash="0" * 64,
                        metadata=ModuleMetadata(convention="test"), constants={}, kind="regrasp")


def _load(text, name, tmp_path):
    path = tmp_path / f"{name}.py"
    path.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_shared_definitions_are_the_statements_and_only_outputs_are_cse_d():
    kernel = _module(shared_definitions=True).kernels[0]
    body = kernel_body(kernel, ConstantPool())
    names = [s for s, _ in body.temporaries]
    assert names[:3] == [d1, d2, d3]  # the definitions first, in their order, unchanged but for hoisted π
    assert body.temporaries[0][1] == DEFS[0][1] and body.temporaries[2][1] == DEFS[2][1]
    assert all(str(s).startswith("_t") for s in names[3:])  # then the outputs' CSE temporaries


def test_rendered_kernels_agree_with_the_inlined_expressions(tmp_path):
    inlined = [e for e in ENTRIES]
    for s, e in reversed(DEFS):
        inlined = [x.xreplace({s: e}) for x in inlined]
    reference = sympy.lambdify((lam, s0, s1, a), inlined, "numpy")
    rng = np.random.default_rng(0)
    L, S = rng.uniform(-1, 1, (50, 1)), rng.uniform(-2, 2, (50, 2))
    want = np.array(reference(L[:, 0], S[:, 0], S[:, 1], 1.5)).T
    texts = set()
    for k, flags in enumerate(({}, {"shared_definitions": True}, {"sorted_terms": False},
                               {"shared_definitions": True, "sorted_terms": False})):
        text = render_module(_module(**flags), "numpy")
        texts.add(text)
        got = _load(text, f"nhgen_shared_test_{k}", tmp_path).f(L, S)
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
    assert len(texts) == 4  # each flag changes the source (the test sees each path)
