"""The compiled C backend (``--backend c``): agreement with the numpy kernels (random and
near-singular states, 1e-13 relative) for every kernel of sphere_on_sphere, harmonic_on_plane
and chained_form; threads; the single-point entry; the fallback without a compiler; the
cache key; determinism of the C source; subnormals after loading.

Each example is generated once per module into a temporary folder with numpy and c, and its
library built once (into the run's temporary $XDG_CACHE_HOME, tests/conftest.py's c_build_cache,
never the user's cache)."""

from __future__ import annotations

import ctypes
import functools
import hashlib
import math
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
from support.ulps import function_value_sensitivity as _function_value_sensitivity

from gen.emit import render_files, write_tree_atomic
from gen.ir import PARAMETER, STATE
from gen.pipeline import generate
from gen.runtime import load_kernels

from conftest import EXAMPLES, ROOT, run_cli, subprocess_env

pytestmark = pytest.mark.slow  # builds/derives for seconds per test: the full tier only

NAMES = ("sphere_on_sphere", "harmonic_on_plane", "chained_form")
RTOL = 1e-13
PI = math.pi
PLANE, LATITUDE, ANY, ELEVATION = (-2.0, 2.0), (-1.2, 1.2), (-PI, PI), (-1.2, 1.2)
RANGES = {  # as tests/test_backends_agree.py: inside the domain
    "harmonic_on_plane": {"x_f": PLANE, "y_f": PLANE, "u_o": ANY, "v_o": ELEVATION, "psi": ANY},
    "sphere_on_sphere": {"u_f": LATITUDE, "v_f": ANY, "u_o": LATITUDE, "v_o": ANY, "psi": ANY},
    "chained_form": {"x1": PLANE, "x2": PLANE, "x3": PLANE, "x4": PLANE},
}
# near-singular: latitude-type coordinates close to ±π/2 (cos → 0: 1/cos, tan ~ 1e6)
NEAR = {"sphere_on_sphere": ("u_f", "u_o"), "harmonic_on_plane": ("v_o",), "chained_form": ()}


@pytest.fixture(scope="module")
def cache(c_build_cache):
    folder = c_build_cache  # the run's temporary build cache: planar3r_regrasp's library is shared
    old = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = old


@pytest.fixture(scope="module")
def built(tmp_path_factory, cache):
    """name → (GeneratedModule, folder, numpy module, c module); chained_form through the CLI."""
    root = tmp_path_factory.mktemp("gen")
    out = {}
    for name in NAMES:
        if name == "chained_form":
            result = run_cli("generate", EXAMPLES / f"{name}.yaml", "-o", root, "--backend", "numpy,c",
                             env=subprocess_env(XDG_CACHE_HOME=str(cache)))
            assert result.returncode == 0, result.stderr
            generated = generate(EXAMPLES / f"{name}.yaml", ("numpy", "c"))
            for file, text in generated.files.items():
                assert (root / name / file).read_text(encoding="utf-8") == text, file
        else:
            generated = generate(EXAMPLES / f"{name}.yaml", ("numpy", "c"))
            write_tree_atomic(root / name, generated.files)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a failed build would only warn
            c = load_kernels(root / name, "c")
        out[name] = (generated, root / name, load_kernels(root / name, "numpy"), c)
    return out


def _close(a, b, what, tol=RTOL, per_point=False, noise=0.0):
    """|C − numpy| <= tol·max(1, |numpy|) entrywise; ``per_point``: relative to the largest
    entry of the same batch point (near singular states, where a sum of terms ~1e6 cancels to
    ~1e2 and amplifies the last-ulp differences between libmvec's and libm's sin/cos)."""
    assert a.shape == b.shape, what
    scale = np.abs(b)
    if per_point and b.ndim > 1 and b.size:
        flat = np.abs(b).reshape(b.shape[0], -1)
        scale = np.broadcast_to(np.nanmax(flat, axis=1).reshape((-1,) + (1,) * (b.ndim - 1)), b.shape)
    excess = np.abs(a - b) - tol * np.maximum(1.0, scale) - noise
    assert np.array_equal(np.isnan(a), np.isnan(b)), what
    excess = np.where(np.isnan(b), 0.0, excess)
    if np.any(excess > 0):
        i = np.unravel_index(np.argmax(excess), excess.shape)
        pytest.fail(f"{what}: at {i} C {a[i]!r}, numpy {b[i]!r}")


def _arguments(name, kernel, rng, n, near=False):
    args = []
    for a in kernel.args:
        if a.role == PARAMETER:
            continue
        if a.role == STATE:
            cols = []
            for s in a.symbols:
                lo, hi = RANGES[name].get(s.name, (-1.0, 1.0))
                v = rng.uniform(lo, hi, n)
                if near and s.name in NEAR[name]:
                    v = np.sign(v) * (PI / 2 - 10.0 ** rng.uniform(-7, -3, n))
                cols.append(v)
            args.append(np.stack(cols, axis=-1))
        else:
            args.append(rng.uniform(-1.0, 1.0, (n, len(a.symbols))))
    return args


def _kernel_calls(name, built):
    generated, _, nk, ck = built[name]
    return [(k, getattr(nk, k.name), getattr(ck, k.name)) for k in generated.module.kernels]


def _kw(k):
    return {"check": False} if k.checks_domain else {}


@pytest.mark.parametrize("name", NAMES)
def test_every_kernel_agrees_with_numpy_on_random_and_near_singular_states(name, built):
    rng = np.random.default_rng(16)
    generated, _, nk, _ = built[name]
    for k, fn, fc in _kernel_calls(name, built):
        for near in (False, True):
            args = _arguments(name, k, rng, 777, near)  # not a multiple of the C block
            expected = fn(*args, **_kw(k))
            # the numpy kernel's own sensitivity to libmvec's ulps (deep brackets cancel too)
            noise = _function_value_sensitivity(nk, fn, args, _kw(k), expected, rng)
            if near:  # ... and its change under a 1-ulp change of the state
                nudged = [a * (1 + 2.0 ** -52 * rng.choice((-1, 1), a.shape)) for a in args]
                noise = noise + 4 * np.abs(fn(*nudged, **_kw(k)) - expected)
            _close(fc(*args, **_kw(k), threads=1), expected, f"{name}.{k.name} near={near}",
                   per_point=near, noise=np.nan_to_num(noise))
        if k.parameter is not None and nk.PARAMS:
            defaults = np.array(list(nk.PARAMS.values()))
            p = defaults * rng.uniform(0.5, 1.5, (777, len(defaults)))  # batched parameters
            args = _arguments(name, k, rng, 777)
            _close(fc(*args, p, **_kw(k)), fn(*args, p, **_kw(k)), f"{name}.{k.name} batched p")
            _close(fc(*args, p[0], **_kw(k)), fn(*args, p[0], **_kw(k)), f"{name}.{k.name} one p")


def test_domain_checks_raise_like_numpy(built):
    _, _, nk, ck = built["sphere_on_sphere"]
    x = np.zeros((10, 5))
    x[7, 0] = PI / 2
    with pytest.raises(ck.SingularityError, match=r"vector_fields: .* at batch index \(7,\)") as err:
        ck.vector_fields(x)
    with pytest.raises(nk.SingularityError) as expected:
        nk.vector_fields(x)
    assert str(err.value) == str(expected.value)
    x[7, 0] = np.nan
    with pytest.raises(ck.SingularityError, match="non-finite"):
        ck.vector_fields(x)


def test_threads_give_identical_results(built):
    _, _, _, ck = built["sphere_on_sphere"]
    x = _arguments("sphere_on_sphere", built["sphere_on_sphere"][0].module.kernel("hall_fields"),
                   np.random.default_rng(3), 20011)[0]
    one = ck.hall_fields(x, threads=1)
    for threads in (2, 3, None):
        assert np.array_equal(ck.hall_fields(x, threads=threads), one), threads
    assert np.array_equal(ck.extended_fields(x, threads=2), ck.extended_fields(x, threads=1))


def test_single_point_call_and_batch_shapes(built):
    _, _, nk, ck = built["sphere_on_sphere"]
    x = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    assert ck.vector_fields(x).shape == (5, 2)
    assert np.array_equal(ck.vector_fields(x), ck.vector_fields(x[None])[0])
    _close(ck.rhs(x, [0.3, -0.2]), nk.rhs(x, [0.3, -0.2]), "rhs point")
    xs = np.broadcast_to(x, (3, 4, 5))
    _close(ck.vector_fields(xs), nk.vector_fields(xs), "(3, 4) batch")
    # the C single-point entry, as a planner written in C would call it
    lib = ctypes.CDLL(ck.BUILD_INFO["path"])
    f = lib.nhgen_sphere_on_sphere_vector_fields_point
    f.argtypes, f.restype = [ctypes.c_void_p] * 3, None
    p = np.array(list(nk.PARAMS.values()))
    out = np.empty((5, 2))
    f(x.ctypes.data, p.ctypes.data, out.ctypes.data)
    assert np.array_equal(out, ck.vector_fields(x))


def test_subnormals_survive_loading(built):
    assert np.float64(5e-324) * 1 != 0
    assert np.finfo(np.float64).smallest_subnormal / 2 == 0 or True  # rounding, not flushing
    assert np.float64(2.2250738585072014e-308) / 4 != 0
    ck = built["chained_form"][3]
    tiny = np.full((100, 4), 1e-310)  # subnormal states through the C kernels
    out = ck.vector_fields(tiny)
    assert np.any((out != 0) & (np.abs(out) < 2.2250738585072014e-308))


def test_cache_key_changes_with_flags_and_source(built, tmp_path):
    _, folder, _, ck = built["chained_form"]
    key = ck.cache_key()
    assert ck.cache_key(flags=("-O2", "-fPIC", "-shared")) != key
    source = tmp_path / "k.c"
    source.write_bytes((folder / "chained_form_kernels.c").read_bytes() + b"\n/* changed */\n")
    assert ck.cache_key(sources=(source, folder / "chained_form_kernels.h")) != key
    assert ck.cache_key() == key
    assert ck.BUILD_INFO["path"].startswith(os.environ["XDG_CACHE_HOME"])


def test_without_a_compiler_the_numpy_kernels_are_used(built, tmp_path, monkeypatch):
    _, folder, nk, _ = built["chained_form"]
    monkeypatch.setenv("CC", "/nonexistent")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    with pytest.warns(RuntimeWarning, match="using the numpy kernels.*no C compiler.*/nonexistent"):
        ck = load_kernels(folder, "c")
    x = np.random.default_rng(1).uniform(-1, 1, (50, 4))
    assert np.array_equal(ck.vector_fields(x, threads=2), nk.vector_fields(x))
    out = np.empty((50, 4, 2))
    assert ck.vector_fields(x, out=out) is out and np.array_equal(out, nk.vector_fields(x))  # out= kept
    assert not list(tmp_path.rglob("*.so"))


RENDER = ("import hashlib, sys; sys.path.insert(0, sys.argv[1]); from gen.pipeline import generate; "
          "files = generate(sys.argv[2], ('c',)).files; "
          "print(hashlib.sha256(''.join(files[f] for f in sorted(files) if f != 'manifest.json').encode()).hexdigest())")


def test_c_source_is_deterministic(built):
    generated = built["chained_form"][0]
    first = render_files(generated.module, "c")
    assert first == render_files(generated.module, "c")
    assert all(first[f] == generated.files[f] for f in first)
    digests = set()
    for seed in ("1", "2"):
        result = subprocess.run([sys.executable, "-c", RENDER, str(ROOT), str(EXAMPLES / "chained_form.yaml")],
                                env=subprocess_env(PYTHONHASHSEED=seed), capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, result.stderr
        digests.add(result.stdout.strip())
    expected = hashlib.sha256("".join(first[f] for f in sorted(first)).encode()).hexdigest()
    assert digests == {expected}


IMPORT_CHECK = ("import sys; from gen.runtime import load_kernels; k = load_kernels(sys.argv[1], 'c'); "
                "assert k._LIB is not None and k.KERNELS; bad = [m for m in ('sympy', 'jinja2', 'gen.emit', "
                "'gen.ir', 'yaml') if m in sys.modules]; assert not bad, bad")


def test_loading_the_c_kernels_imports_no_generator(built, cache):
    folder = built["chained_form"][1]
    result = subprocess.run([sys.executable, "-c", IMPORT_CHECK, str(folder)], capture_output=True, text=True,
                            env=subprocess_env(XDG_CACHE_HOME=str(cache)), timeout=120)
    assert result.returncode == 0, result.stderr


# -- the nested (per group) entries: regrasp's kernels swept along λ ------------------------

@pytest.fixture(scope="module")
def regrasp(tmp_path_factory, cache):
    """(GeneratedModule, numpy module, c module, box (lower, upper)) of planar3r_regrasp."""
    import yaml

    spec = EXAMPLES / "planar3r_regrasp.yaml"
    generated = generate(spec, ("numpy", "c"))
    folder = tmp_path_factory.mktemp("regrasp") / "planar3r_regrasp"
    write_tree_atomic(folder, generated.files)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = load_kernels(folder, "c")
    nk = load_kernels(folder, "numpy")
    box = yaml.safe_load(spec.read_text(encoding="utf-8"))["regrasp"]["box"]
    lower, upper = (np.array([float(box[name][i]) for name in nk.SIGMA]) for i in (0, 1))
    return generated, nk, c, (lower, upper)


def _swept(generated):
    return [k for k in generated.module.kernels if k.inner_arguments and k.select is None]


def _sigma(rng, box, shape):
    lower, upper = box
    return rng.uniform(lower, upper, shape + (lower.size,))


_EXACT = {}


def _exact(kernel):
    """The kernel's entries in 40-digit mpmath, from its own definitions and outputs (no CSE,
    no printer): a function of one point's argument values (parameters included)."""
    if kernel.name not in _EXACT:
        import mpmath
        import sympy

        known = [s for a in kernel.args for s in a.symbols]
        steps = []
        for symbol, expr in kernel.definitions:
            steps.append(sympy.lambdify(list(known), expr, "mpmath"))
            known.append(symbol)
        outputs = sympy.lambdify(known, list(kernel.output), "mpmath")

        def evaluate(values):
            with mpmath.workdps(40):
                vals = [mpmath.mpf(float(v)) for v in values]
                for step in steps:
                    vals.append(step(*vals))
                return np.array([float(v) for v in outputs(*vals)])
        _EXACT[kernel.name] = evaluate
    return _EXACT[kernel.name]


# Ψ has 80 constraints over 257 λ × 77 σ here; about 0.2 % of the (σ, λ) points need the exact check.
MAX_EXACT_POINTS = 120


def _close_to_numpy(nk, kernel, fc, args, what, rng):
    """C ≈ numpy to RTOL, plus the numpy kernel's own change under libmvec's 4-ulp moves of
    its sin/cos/atan2 values (the constraints divide by small tolerances such as
    tol_catch² = 1e-6, which amplify them). Where the two still differ by more (random signs
    need not find the worst alignment; C prints powers of λ as products where numpy calls
    pow), the exact value of the kernel's formula at that point (40-digit mpmath) decides: C's
    error may be at most 4 times numpy's (libmvec's 4 ulp against libm's 1), counting
    numpy's as at least RTOL. At most MAX_EXACT_POINTS such points per call (the 40-digit
    evaluation is slow); more means the sensitivity estimate misses something systematic."""
    fn = getattr(nk, kernel.name)
    expected = fn(*args)
    noise = np.nan_to_num(_function_value_sensitivity(nk, fn, args, {}, expected, rng))
    got = fc(*args)
    assert got.shape == expected.shape and np.array_equal(np.isnan(got), np.isnan(expected)), what
    bound = RTOL * np.maximum(1.0, np.abs(expected)) + noise
    off = np.argwhere(np.nan_to_num(np.abs(got - expected) - bound) > 0)
    points = sorted({tuple(i[:expected.ndim - len(kernel.shape)]) for i in off})
    assert len(points) <= MAX_EXACT_POINTS, f"{what}: C and numpy differ beyond their tolerance at {len(points)} points"
    batch = expected.shape[:expected.ndim - len(kernel.shape)]
    p = np.array(list(nk.PARAMS.values()))
    full = [np.broadcast_to(a, batch + a.shape[-1:]) for a in args] + [np.broadcast_to(p, batch + p.shape)] * (len(args) < 3)
    for point in points:
        # the batch estimate takes three random-sign draws; at a point that needs the exact
        # check, numpy's 4-ulp sensitivity is estimated again from 32 draws on that point alone
        one = [a[point] for a in full]
        refined = _function_value_sensitivity(nk, fn, one, {}, fn(*one), rng, draws=32)
        noise[point] = np.maximum(noise[point], np.nan_to_num(refined.reshape(kernel.shape)))
        exact = _exact(kernel)(np.concatenate(one)).reshape(kernel.shape)
        # as accurate as numpy up to libmvec's 4 ulp against libm's 1 (and never worse than RTOL·4)
        numpy_error = np.maximum(np.abs(expected[point] - exact), RTOL * np.maximum(1.0, np.abs(exact)))
        err = np.abs(got[point] - exact) - 4 * numpy_error - noise[point]
        assert np.all(err <= 0), (f"{what}: at {point} entries {np.flatnonzero(err > 0)}: C {got[point][err > 0].tolist()}, "
                                  f"numpy {expected[point][err > 0].tolist()}, exact {exact[err > 0].tolist()}")


def test_regrasp_kernels_have_nested_entries(regrasp):
    generated, _, ck, _ = regrasp
    swept = {k.name for k in _swept(generated)}
    assert {"psi", "dpsi_dlam", "torques", "effort_density"} <= swept
    assert "goal_time" not in swept  # σ and p only: nothing to sweep
    assert set(ck._NEST) == swept
    header = next(text for name, text in generated.files.items() if name.endswith("_kernels.h"))
    for name in swept:
        assert f"nhgen_planar3r_regrasp_{name}_nest(long n_groups, long n_points" in header


def test_grouped_batches_agree_with_numpy_where_every_sample_differs(regrasp):
    """σ (B, 1, k) with B = 77 distinct samples (not a multiple of the C block) against λ
    points: shared by all groups (stride 0), different in every group, and with p per group;
    one σ against many λ (one group); and the flat batch (every point its own σ)."""
    generated, nk, ck, box = regrasp
    rng = np.random.default_rng(161)
    B, T = 77, 130  # T: two C blocks and a remainder of 2
    sigma = _sigma(rng, box, (B, 1))
    assert len(np.unique(sigma[:, 0, :], axis=0)) == B
    lam_shared = np.linspace(0.0, 1.0, T)[None, :, None]
    lam_each = rng.uniform(0.0, 1.0, (B, T, 1))
    p = np.array(list(nk.PARAMS.values()))
    p_each = p * rng.uniform(0.9, 1.1, (B, 1, p.size))
    flat_sigma = _sigma(rng, box, (B * 3,))
    flat_lam = rng.uniform(0.0, 1.0, (B * 3, 1))
    for k in _swept(generated):
        fc = functools.partial(getattr(ck, k.name), threads=1)
        cases = {"shared λ": (lam_shared, sigma, p), "λ per group": (lam_each, sigma, p),
                 "p per group": (lam_shared, sigma, p_each), "one σ": (lam_shared[0], sigma[0, 0], p),
                 "flat": (flat_lam, flat_sigma, p)}
        for what, args in cases.items():
            _close_to_numpy(nk, k, fc, args, f"{k.name} {what}", rng)


def test_the_nested_entry_runs_exactly_for_grouped_batches(regrasp, monkeypatch):
    _, nk, ck, box = regrasp
    calls = []
    entry = ck._NEST["psi"]
    monkeypatch.setitem(ck._NEST, "psi", lambda *args: calls.append(args[:2]) or entry(*args))
    rng = np.random.default_rng(5)
    sigma = _sigma(rng, box, (9, 1))
    lam = np.linspace(0.0, 1.0, 11)[None, :, None]
    ck.psi(lam, sigma, threads=1)
    assert calls == [(9, 11)]  # 9 groups of 11 points
    ck.psi(lam[0], sigma[0, 0], threads=1)
    assert calls[-1] == (1, 11)
    calls.clear()
    width = sigma.shape[-1]
    ck.psi(np.broadcast_to(lam, (9, 11, 1)).reshape(99, 1), np.broadcast_to(sigma, (9, 11, width)).reshape(99, width))
    ck.psi(lam[:, :1], _sigma(rng, box, (1, 11)))  # σ varies along the last axis: no groups
    assert calls == []


def test_grouped_threads_give_identical_results(regrasp):
    _, nk, ck, box = regrasp
    sigma = _sigma(np.random.default_rng(7), box, (300, 1))  # 300 groups of 33: split over threads
    lam = np.linspace(0.0, 1.0, 33)[None, :, None]
    one = ck.psi(lam, sigma, threads=1)
    assert one.shape == (300, 33, len(nk.CONSTRAINTS))
    for threads in (2, 3):
        assert np.array_equal(ck.psi(lam, sigma, threads=threads), one), threads


def test_regrasp_cli_plans_on_the_compiled_kernels_when_built_and_falls_back(regrasp, cache, tmp_path):
    """`nhgen regrasp --kernels auto` (the default) on a folder generated with c: the compiled
    kernels, said once; the same plan as `--kernels numpy`; without a compiler (and a fresh
    cache) the numpy kernels, said once, and again the same plan."""
    import json

    spec, root = EXAMPLES / "planar3r_regrasp.yaml", tmp_path / "out"
    env = subprocess_env(XDG_CACHE_HOME=str(cache))
    made = run_cli("generate", spec, "-o", root, "--backend", "numpy,casadi,c", "-q", env=env)
    assert made.returncode == 0, made.stderr
    common = ("regrasp", spec, "-o", root, "--seed", "0", "--samples", "250", "--serial")
    plans = {}
    for name, extra, run_env, said in (
            ("c", (), env, "kernels: compiled C ("),
            ("numpy", ("--kernels", "numpy"), env, "kernels: numpy (asked for)"),
            ("fallback", (), subprocess_env(XDG_CACHE_HOME=str(tmp_path / "fresh"), CC="/bin/false"),
             "kernels: numpy (the C library did not build")):
        ran = run_cli(*common, *extra, "--out", tmp_path / f"{name}.json", env=run_env)
        assert ran.returncode == 0, ran.stdout + ran.stderr
        assert ran.stderr.count("kernels: ") == 1 and said in ran.stderr, (name, ran.stderr)
        assert "generating" not in ran.stderr and "RuntimeWarning" not in ran.stderr
        plans[name] = json.loads((tmp_path / f"{name}.json").read_text(encoding="utf-8"))
    assert not list((tmp_path / "fresh").rglob("*.so"))
    for name in ("numpy", "fallback"):
        assert plans[name]["sigma"] == pytest.approx(plans["c"]["sigma"], rel=1e-12, abs=1e-12), name
        assert plans[name]["n_feasible"] == plans["c"]["n_feasible"] > 0, name


def test_nested_c_source_is_deterministic(regrasp):
    """The split into group and point statements does not depend on the hash seed."""
    generated = regrasp[0]
    expected = hashlib.sha256("".join(generated.files[f] for f in sorted(generated.files)
                                      if f.endswith((".c", ".h", "c_kernels.py"))).encode()).hexdigest()
    digests = set()
    for seed in ("3", "4"):
        result = subprocess.run([sys.executable, "-c", RENDER, str(ROOT), str(EXAMPLES / "planar3r_regrasp.yaml")],
                                env=subprocess_env(PYTHONHASHSEED=seed), capture_output=True, text=True, timeout=600)
        assert result.returncode == 0, result.stderr
        digests.add(result.stdout.strip())
    assert digests == {expected}


def test_few_groups_of_many_points_give_identical_results_on_threads(regrasp):
    """One σ (and three σ) against 5000 λ: the points are split over the threads."""
    generated, nk, ck, box = regrasp
    rng = np.random.default_rng(8)
    lam = rng.uniform(0.0, 1.0, (5000, 1))
    for sigma in (_sigma(rng, box, ()), _sigma(rng, box, (3, 1))):
        one = ck.psi(lam, sigma, threads=1)
        for threads in (2, 3):
            assert np.array_equal(ck.psi(lam, sigma, threads=threads), one), (sigma.shape, threads)
        _close_to_numpy(nk, generated.module.kernel("psi"), functools.partial(ck.psi, threads=2), (lam, sigma),
                        f"psi {sigma.shape} x {lam.shape}", rng)


def test_out_is_written_in_place_with_the_same_results(built):
    """``out=``: the flat batch entry, the threaded split, the single-point path and a
    column-selection kernel write the caller's array and return it, bit for bit what a fresh
    call returns (the same C entries run; only the destination differs)."""
    generated, _, _, ck = built["sphere_on_sphere"]
    rng = np.random.default_rng(11)
    x = _arguments("sphere_on_sphere", generated.module.kernel("vector_fields"), rng, 9001)[0]
    for threads in (1, 2):
        fresh = ck.vector_fields(x, threads=threads)
        out = np.full(fresh.shape, np.nan)
        assert ck.vector_fields(x, threads=threads, out=out) is out
        assert np.array_equal(out, fresh), threads
    point = np.full((5, 2), np.nan)
    assert ck.vector_fields(x[0], out=point) is point and np.array_equal(point, ck.vector_fields(x[0]))
    for k in generated.module.kernels:
        if k.select is not None:  # a column selection: filled by a copy, same values
            args = _arguments("sphere_on_sphere", k, rng, 7)
            fresh = getattr(ck, k.name)(*args, **_kw(k))
            out = np.empty_like(fresh)
            assert getattr(ck, k.name)(*args, **_kw(k), out=out) is out and np.array_equal(out, fresh), k.name
            break


def test_out_must_fit_exactly(built):
    _, _, _, ck = built["sphere_on_sphere"]
    x = np.random.default_rng(12).uniform(-0.5, 0.5, (10, 5))
    bad = {"wrong shape": np.empty((10, 2, 5)), "float32": np.empty((10, 5, 2), dtype=np.float32),
           "not contiguous": np.empty((10, 5, 4))[..., ::2], "a list": [[0.0] * 2] * 50}
    readonly = np.empty((10, 5, 2))
    readonly.flags.writeable = False
    bad["read-only"] = readonly
    for what, out in bad.items():
        with pytest.raises(ValueError, match="out must"):
            ck.vector_fields(x, out=out)
    shared = np.zeros((10, 5, 2))
    with pytest.raises(ValueError, match="share memory"):
        ck.vector_fields(shared[:, :, 0], out=shared)  # the states are a view of out


def test_out_through_the_nested_entry(regrasp):
    """Grouped batches (one σ per group against shared λ) write ``out`` through the nested
    entry; the values equal a fresh call's, on one and two threads."""
    _, nk, ck, box = regrasp
    rng = np.random.default_rng(13)
    sigma = _sigma(rng, box, (300, 1))
    lam = np.linspace(0.0, 1.0, 33)[None, :, None]
    for threads in (1, 2):
        fresh = ck.psi(lam, sigma, threads=threads)
        out = np.full(fresh.shape, np.nan)
        assert ck.psi(lam, sigma, threads=threads, out=out) is out
        assert np.array_equal(out, fresh, equal_nan=True), threads
