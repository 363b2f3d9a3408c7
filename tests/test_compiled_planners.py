"""The planners on the compiled C kernels (``--backend c``): the single-point paths of the c
module (the wrappers' 1-D fast path and ``point(kernel, p, count)``) agree with the numpy
kernels; ``simulate``, LS steering and the triangular planner give the same results on C as
on numpy; ``gen.runtime.planner_kernels`` and ``--kernels`` choose once, say so, and fall
back to numpy without a compiler.

Examples are generated once per module with numpy and c into a temporary folder; the
libraries are built with this machine's gcc into a temporary $XDG_CACHE_HOME."""

from __future__ import annotations

import inspect
import os
import shutil
import warnings

import numpy as np
import pytest
from support.ulps import function_value_sensitivity

from gen.emit import write_tree_atomic
from gen.pipeline import generate
from gen.planners.ls import steer_ls
from gen.planners.simulate import PlannerSingularity, simulate
from gen.planners.triangular import plan_triangular
from gen.runtime import KernelChoiceError, load_kernels, planner_kernels

from conftest import EXAMPLES, run_cli, subprocess_env

pytestmark = pytest.mark.slow  # generates and compiles: the full tier only

NAMES = ("harmonic_on_plane", "sphere_on_sphere", "chained_form", "sphere_on_plane", "torus_on_plane")
RTOL = 1e-13
GCC = shutil.which("gcc")
# elevation-type coordinates whose cosine divides (1/cos, tan): near-singular at ±π/2
NEAR = {"harmonic_on_plane": ("v_o",), "sphere_on_sphere": ("u_f", "u_o"), "sphere_on_plane": ("u_o",),
        "torus_on_plane": (), "chained_form": ()}


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    """A fresh cache folder and this machine's gcc, for this module's builds."""
    if GCC is None:
        pytest.fail("these tests build the C kernels with gcc, which is not on PATH")
    cache = tmp_path_factory.mktemp("cache")
    saved = {key: os.environ.get(key) for key in ("XDG_CACHE_HOME", "CC")}
    os.environ.update(XDG_CACHE_HOME=str(cache), CC=GCC)
    yield {"XDG_CACHE_HOME": str(cache), "CC": GCC}
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="module")
def built(tmp_path_factory, env):
    """name → (folder, numpy module, c module); root: the folder of the generated examples."""
    root = tmp_path_factory.mktemp("gen")
    out = {}
    for name in NAMES:
        write_tree_atomic(root / name, generate(EXAMPLES / f"{name}.yaml", ("numpy", "c")).files)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a failed build would only warn
            ck = load_kernels(root / name, "c")
        assert ck.compiled()
        out[name] = (root / name, load_kernels(root / name, "numpy"), ck)
    out["root"] = root
    return out


def _close(got, want, what, per_point=False, noise=0.0):
    """|C − numpy| <= 1e-13·max(1, |numpy|) entrywise; ``per_point``: relative to the largest
    entry of the same point (near-singular states, where terms ~1e17 cancel to ~1e3 and
    amplify last-ulp differences between libmvec's and libm's sin/cos; as tests/test_c_backend.py);
    ``noise``: the numpy kernel's own change under a 1-ulp change of its arguments, allowed on top."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, (what, got.shape, want.shape)
    if not want.size:  # chained_form's domain_margins: no conditions
        return
    scale = np.abs(want)
    if per_point == "batch":  # the leading axis counts points
        scale = np.broadcast_to(scale.reshape(len(scale), -1).max(axis=1).reshape((-1,) + (1,) * (want.ndim - 1)),
                                want.shape)
    elif per_point and want.size:  # one point
        scale = np.full(want.shape, scale.max())
    bound = RTOL * np.maximum(1.0, scale) + noise
    bad = ~(np.abs(got - want) <= bound)
    assert not np.any(bad), f"{what}: max relative difference {np.max(np.abs(got - want) / bound) * RTOL:.2e}"


def _states(name, k, rng, count, near=False):
    x = rng.uniform(-1.2, 1.2, (count, len(k.STATE)))
    if near:
        for coordinate in NEAR[name]:
            i = k.STATE.index(coordinate)
            x[:, i] = np.sign(rng.uniform(-1, 1, count)) * (np.pi / 2 - 10.0 ** rng.uniform(-7, -3, count))
    return x


def _numpy(nk, kernel, args, p):
    fn = getattr(nk, kernel)
    extra = {"check": False} if "check" in inspect.signature(fn).parameters else {}
    if "p" in inspect.signature(fn).parameters:
        extra["p"] = p
    return fn(*args, **extra)


def _arguments(ev, x, rng):
    """Values for a bound kernel's inputs: the state where the buffer has the state's size."""
    return [x if buffer.shape[-1] == x.shape[-1] and i == 0 else rng.uniform(-1, 1, buffer.shape)
            for i, buffer in enumerate(ev.inputs)]


@pytest.mark.parametrize("name", NAMES[:3])
@pytest.mark.parametrize("near", (False, True), ids=("random", "near-singular"))
def test_single_point_paths_agree_with_numpy(built, name, near):
    """Every kernel, one point at a time: the bound kernel (run on its buffers and called with
    arguments), the ordinary wrapper on 1-D arguments, and a bound batch (count=), each
    against the numpy kernel, ≤ 1e-13 relative; also with non-default parameters."""
    _, nk, ck = built[name]
    rng = np.random.default_rng(11 if near else 7)
    X = _states(name, nk, rng, 12, near)
    params = [None] + ([np.array(tuple(nk.PARAMS.values())) * 1.3] if nk.PARAMS else [])
    for kernel in nk.KERNELS:
        for p in params:
            ev = ck.point(kernel, p)
            for x in X:
                args = _arguments(ev, x, rng)
                want = _numpy(nk, kernel, args, p)
                noise = 0.0
                if near:  # the numpy kernel's own sensitivity, as tests/test_c_backend.py
                    nudged = [a * (1 + 2.0 ** -52 * rng.choice((-1, 1), a.shape)) for a in args]
                    noise = np.nan_to_num(4 * np.abs(_numpy(nk, kernel, nudged, p) - want))
                _close(ev(*args), want, f"{kernel} point(x)", near, noise)
                for buffer, a in zip(ev.inputs, args):
                    buffer[...] = a
                assert ev.run() == np.count_nonzero(~np.isfinite(want))
                _close(ev.out, want, f"{kernel} run()", near, noise)
                wrapper = getattr(ck, kernel)
                extra = {"check": False} if "check" in inspect.signature(wrapper).parameters else {}
                with_p = {"p": p} if "p" in inspect.signature(wrapper).parameters else {}
                _close(wrapper(*args, **with_p, **extra), want, f"{kernel} wrapper 1-D", near, noise)
                if extra and not near:  # with the domain check (the compiled one-point check_domain)
                    _close(wrapper(*args, **with_p), want, f"{kernel} wrapper 1-D, check=True")
            batch = ck.point(kernel, p, count=len(X))
            args = _arguments(batch, X, rng)
            assert batch(*args) is batch.out and batch.out.shape == (len(X),) + ev.out.shape
            want = _numpy(nk, kernel, args, p)
            noise = 0.0
            if near:  # the batch loops use libmvec: as tests/test_c_backend.py, its 4-ulp bound too
                nudged = [a * (1 + 2.0 ** -52 * rng.choice((-1, 1), a.shape)) for a in args]
                noise = np.nan_to_num(4 * np.abs(_numpy(nk, kernel, nudged, p) - want)
                                      + function_value_sensitivity(nk, lambda *a: _numpy(nk, kernel, a, p), args, {},
                                                                   want, rng))
            _close(batch.out, want, f"{kernel} count={len(X)}", "batch" if near else False, noise)


def test_bound_kernel_buffers_non_finite_count_and_errors(built):
    _, nk, ck = built["sphere_on_sphere"]
    ev = ck.point("rhs")
    out, x = ev.out, ev.x
    ev(np.full(5, 0.2), [1.0, 0.0])
    ev(np.full(5, 0.3), [0.0, 1.0])
    assert ev.out is out and ev.x is x and ev.inputs == (ev.x, ev.u)  # no new buffers per call
    nan_state = np.array([np.nan, 0.1, 0.2, 0.3, 0.4])
    want = nk.rhs(nan_state, [1.0, 0.5], check=False)
    ev(nan_state, [1.0, 0.5])
    assert ev.bad == np.count_nonzero(~np.isfinite(want)) > 0
    with pytest.raises(ValueError, match="no kernel 'nope'"):
        ck.point("nope")
    with pytest.raises(TypeError, match="expected 2 argument"):
        ev(np.zeros(5))
    with pytest.raises(ValueError, match="count must be a positive"):
        ck.point("rhs", count=0)
    # the compiled check_domain fast path raises as numpy's does
    with pytest.raises(ValueError, match="rhs: .*chart pole.*batch index \\(\\)"):
        ck.rhs(np.array([np.pi / 2, 0.0, 0.0, 0.0, 0.0]), [1.0, 0.0])
    ck.check_domain(np.array([0.1, 0.2, 0.3, 0.4, 0.5]))  # inside: no error


def test_simulate_on_c_matches_numpy_single_batch_dense_and_callable(built):
    """Same trajectories on both backends. Tolerance: the kernels agree to ~1e-16 (≤ 1e-13
    tested above); DOP853 at rtol 1e-11 turns that into differences far below 1e-9."""
    _, nk, ck = built["sphere_on_sphere"]
    x0 = np.array([0.1, -0.2, 0.15, 0.3, 0.0])
    controls = [(0.5, [1.0, 0.0]), (0.3, [0.0, -2.0]), (0.2, [0.4, 0.7])]
    a, b = (simulate(k, x0, controls, dense=True) for k in (nk, ck))
    assert np.max(np.abs(a.final - b.final)) < 1e-9 and np.array_equal(a.breaks, b.breaks)
    for t in (0.1, 0.55, 0.95):
        assert np.max(np.abs(a.sol(t) - b.sol(t))) < 1e-9
    batch = np.stack([x0, x0 + 0.1])
    assert np.max(np.abs(simulate(nk, batch, controls).final - simulate(ck, batch, controls).final)) < 1e-9
    law = lambda t: np.array([np.cos(3 * t), np.sin(2 * t)])  # noqa: E731
    fa, fb = (simulate(k, x0, law, T=1.0).final for k in (nk, ck))
    assert np.max(np.abs(fa - fb)) < 1e-9


def test_singular_set_events_on_c_as_on_numpy(built):
    """The margin events (crossing, and a margin |det| touching zero: the local-minimum
    events) stop the compiled simulation where they stop the numpy one, with the same message."""
    cases = [("sphere_on_plane", [0.0, 0.0, 1.2, 0.0, 0.0], [(0.2, [0.0, 0.0]), (1.0, [0.0, -1.0])],
              "chart pole", 0.2 + np.pi / 2 - 1.2),
             ("torus_on_plane", [0.0, 0.0, 0.0, 1.4, 0.0], [(0.4, [-1.0, 0.0])], "curvature sum", np.pi / 2 - 1.4)]
    for name, x0, controls, condition, t_hit in cases:
        _, nk, ck = built[name]
        errors = []
        for k in (nk, ck):
            with pytest.raises(PlannerSingularity, match=condition) as info:
                simulate(k, x0, controls)
            errors.append(info.value)
        a, b = errors
        assert abs(a.t - t_hit) < 1e-6 and abs(b.t - a.t) < 1e-9
        assert a.condition == b.condition and np.max(np.abs(a.state - b.state)) < 1e-8
        assert str(a).split(";")[0].split(" (margin")[0] == str(b).split(";")[0].split(" (margin")[0]


def test_feedback_by_kernel_name_and_unknown_name(built):
    _, nk, ck = built["harmonic_on_plane"]
    x0 = np.array([0.0, 0.0, -np.pi / 4, np.pi / 4, 0.0])
    by_name = simulate(ck, x0, [(1.0, [0.0, 0.7])], feedback="input_map").final
    by_callable = simulate(nk, x0, [(1.0, [0.0, 0.7])], feedback=lambda y: nk.input_map(y, check=False)).final
    assert np.max(np.abs(by_name - by_callable)) < 1e-9
    with pytest.raises(ValueError, match="feedback 'nope' is not a kernel"):
        simulate(ck, x0, [(1.0, [0.0, 0.7])], feedback="nope")


def test_triangular_plan_on_c_is_the_numpy_plan(built):
    """Same roots, same least-input plan, same independent simulation. Tolerance: Newton stops
    at |R| <= 1e-13 on either backend, the root's Jacobian is O(1) here, so μ5, μ7 agree to
    ~1e-12; 1e-9 leaves room for the DOP853 simulation (rtol 1e-12) of 12 intervals."""
    _, nk, ck = built["harmonic_on_plane"]
    x0, xf = np.array([0, 0, -np.pi / 4, np.pi / 4, 0]), np.array([2, 1, np.pi / 4, -np.pi / 4, 0])
    a, b = (plan_triangular(k, x0, xf, T=1.0) for k in (nk, ck))
    assert a.roots_found == b.roots_found and a.variant == b.variant
    assert np.max(np.abs(np.array(a.lambdas) - b.lambdas)) < 1e-9
    assert a.final_error < 1e-8 and b.final_error < 1e-8
    assert np.max(np.abs(np.array(a.final_state) - b.final_state)) < 1e-9


def test_ls_plan_on_c_is_the_numpy_plan(built):
    """Same passes and waypoints, controls equal to 1e-8 relative (the passes are Gauss–Newton solves
    to 1e-13 on kernels that agree to 1e-13; iterating amplifies that by at most the passes'
    contraction factors), and both reach the goal to the planner's tolerance."""
    _, nk, ck = built["sphere_on_sphere"]
    x0 = np.array([0.1, -0.2, 0.15, 0.3, 0.0])
    a, b = (steer_ls(k, x0, x0 + 0.3) for k in (nk, ck))
    assert (a.iterations, a.subdivisions, len(a.controls)) == (b.iterations, b.subdivisions, len(b.controls))
    for (da, ua), (db, ub) in zip(a.controls, b.controls):
        ua, ub = np.asarray(ua), np.asarray(ub)
        assert abs(da - db) <= 1e-8 * max(1.0, abs(da)) and np.all(np.abs(ua - ub) <= 1e-8 * np.maximum(1.0, np.abs(ua)))
    assert a.converged and b.converged


def test_planner_kernels_choice_and_fallback_without_compiler(built, tmp_path, monkeypatch):
    folder, _, _ = built["harmonic_on_plane"]
    chosen = planner_kernels(folder, "auto")
    assert chosen.backend == "c" and chosen.module.compiled() and "compiled C" in chosen.message
    assert planner_kernels(folder, "numpy").backend == "numpy"
    plain = tmp_path / "plain"  # a folder generated without c
    write_tree_atomic(plain, generate(EXAMPLES / "chained_form.yaml", ("numpy",)).files)
    chosen = planner_kernels(plain, "auto")
    assert chosen.backend == "numpy" and "no c output" in chosen.message and "--backend numpy,casadi,c" in chosen.message
    with pytest.raises(KernelChoiceError, match="no c output"):
        planner_kernels(plain, "c")
    # no compiler and a fresh cache: the numpy kernels, said once in the message, no warning
    monkeypatch.setenv("CC", "/bin/false")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "fresh-cache"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chosen = planner_kernels(folder, "auto")
    assert chosen.backend == "numpy" and not hasattr(chosen.module, "point")
    assert chosen.message.startswith("kernels: numpy (the C library did not build")
    with pytest.raises(KernelChoiceError, match="--kernels c: the C library did not build"):
        planner_kernels(folder, "c")
    assert not list((tmp_path / "fresh-cache").rglob("*.so"))
    # the planners run on what was chosen
    x0, xf = np.array([0, 0, -np.pi / 4, np.pi / 4, 0]), np.array([2, 1, np.pi / 4, -np.pi / 4, 0])
    assert plan_triangular(chosen.module, x0, xf).final_error < 1e-8


def test_cli_prints_the_choice_once_and_falls_back(built, env, tmp_path):
    root = built["root"]
    spec = EXAMPLES / "harmonic_on_plane.yaml"
    common = ("plan", spec, "-o", root, "--from", "0,0,-pi/4,pi/4,0", "--to", "2,1,pi/4,-pi/4,0")
    ran = run_cli(*common, "--out", tmp_path / "c.json", env=subprocess_env(**env))
    assert ran.returncode == 0, ran.stderr
    assert ran.stderr.count("kernels: ") == 1 and "kernels: compiled C (" in ran.stderr
    broken = subprocess_env(XDG_CACHE_HOME=str(tmp_path / "cache"), CC="/bin/false")
    ran = run_cli(*common, "--out", tmp_path / "numpy.json", env=broken)
    assert ran.returncode == 0, ran.stderr
    assert ran.stderr.count("kernels: ") == 1 and "kernels: numpy (the C library did not build" in ran.stderr
    assert "RuntimeWarning" not in ran.stderr
    ran = run_cli(*common, "--out", tmp_path / "forced.json", "--kernels", "c", env=broken)
    assert ran.returncode == 1 and "nhgen: --kernels c: the C library did not build" in ran.stderr
    assert not (tmp_path / "forced.json").exists()
    ran = run_cli(*common, "--out", tmp_path / "quiet.json", "-q", env=subprocess_env(**env))
    assert ran.returncode == 0 and "kernels:" not in ran.stderr
