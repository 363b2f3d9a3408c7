"""The CasADi module's numpy path (``evaluator``, through ``Function.buffer()``) and ``compile_c``.

Reference values: the generated numpy kernels (an independent backend, printed from the same
IR by another printer and evaluated by numpy) and CasADi's own DM call of the same Function.
"""

from __future__ import annotations

import inspect
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from gen.runtime import load_kernels

from conftest import GOLDEN_ROOT

NAMES = ("sphere_on_sphere", "harmonic_on_plane", "chained_form", "planar3r_regrasp")
RTOL = 1e-12  # numpy and CasADi round in different orders (the regrasp constraints cancel most)


def _modules(name):
    folder = GOLDEN_ROOT / name
    return load_kernels(folder, "casadi"), load_kernels(folder)


def _numpy(nk, kernel, *args):
    fn = getattr(nk, kernel)
    kw = {"check": False} if "check" in inspect.signature(fn).parameters else {}
    return fn(*args, **kw)


def _close(got, expected, what, tol=RTOL):
    assert got.shape == expected.shape, (what, got.shape, expected.shape)
    assert np.array_equal(np.isnan(got), np.isnan(expected)), what
    err = np.abs(got - expected) / np.maximum(1.0, np.abs(expected))
    assert np.nanmax(err, initial=0.0) <= tol, (what, np.nanmax(err))


def _arrays(ck, kernel, rng, batch):
    """Arguments of ``kernel`` except the parameters: uniform in (-1, 1), inside every chart
    (latitudes and elevations |.| < π/2); regrasp times (the last three σ entries: t_r, t_f, t_s)
    in (0.2, 1)."""
    f = getattr(ck, kernel)
    out = []
    for i in range(f.n_in()):
        if i == ck.LAYOUT[kernel][1]:
            continue
        a = rng.uniform(-1, 1, batch + (f.nnz_in(i),))
        if f.name_in(i) == "sigma":
            a[..., -3:] = rng.uniform(0.2, 1.0, batch + (3,))
            # elbows off sin q2 = 0 (the 3x3 Jacobian solves are singular there and any
            # two roundings of the blown-up rates differ), as the example's box keeps them
            for j, s in enumerate(ck.SIGMA):
                if s in ("q2_r", "q2_g"):
                    a[..., j] = rng.uniform(0.3, 2.2, batch)
        if f.name_in(i) == "lam":
            a = rng.uniform(0, 1, batch + (1,))
        out.append(a)
    return out


@pytest.mark.parametrize("name", NAMES)
def test_every_kernel_agrees_with_numpy_and_with_the_dm_path(name):
    ck, nk = _modules(name)
    rng = np.random.default_rng(6)
    for kernel in ck.KERNELS:
        ev = ck.evaluator(kernel)
        shape, param = ck.LAYOUT[kernel]
        args = _arrays(ck, kernel, rng, (37,))
        batch = ev(*args)
        assert batch.shape == (37,) + shape
        _close(batch, _numpy(nk, kernel, *args), f"{name}.{kernel} batch",
               tol=1e-11 if name == "planar3r_regrasp" else RTOL)
        # single points: buffer() and CasADi's DM call run the same virtual machine, so they agree exactly
        for i in (0, 5, 36):
            point = [a[i] for a in args]
            full = list(point)
            if param is not None:
                full.insert(param, np.array(list(ck.PARAMS.values())))
            dm = np.array(getattr(ck, kernel)(*full)).reshape(shape, order="F" if len(shape) == 2 else "C")
            _close(ev(*point), dm, f"{name}.{kernel} point vs DM", tol=0.0)
            _close(batch[i], dm, f"{name}.{kernel} batch point vs DM", tol=0.0)


def test_parameters_shared_inputs_broadcasting_and_layout():
    ck, nk = _modules("sphere_on_sphere")
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (50, 5))
    u = rng.uniform(-1, 1, (50, 2))
    p = np.array([1.0, 0.5]) * rng.uniform(0.5, 1.5, (50, 2))
    vf, rhs = ck.evaluator("vector_fields"), ck.evaluator(ck.rhs)
    _close(vf(x, p), nk.vector_fields(x, p, check=False), "batched p")
    _close(vf(x, p[3]), nk.vector_fields(x, p[3], check=False), "one p for the batch")
    _close(rhs(x, u[0]), nk.rhs(x, u[0], check=False), "one u for the batch")
    _close(rhs(x[0], u), nk.rhs(x[0], u, check=False), "one x for the batch")
    xs = x.reshape(5, 10, 5)
    _close(vf(xs), nk.vector_fields(xs, check=False), "(5, 10) batch")
    _close(vf(xs[:, :1], p.reshape(5, 10, 2)), nk.vector_fields(xs[:, :1], p.reshape(5, 10, 2), check=False),
           "broadcast (5, 1) x against (5, 10) p")
    _close(vf(np.asfortranarray(x)), nk.vector_fields(x, check=False), "non-contiguous x")
    _close(vf(x.astype(np.float32)), nk.vector_fields(x.astype(np.float32), check=False), "float32 x")
    assert vf(x).swapaxes(-1, -2).flags.c_contiguous  # CasADi's column-major blocks, not copied
    assert rhs(x, u).flags.c_contiguous
    assert vf(x[:0]).shape == (0, 5, 2)
    ck_r, nk_r = _modules("planar3r_regrasp")
    lam = np.linspace(0, 1, 9).reshape(1, 9, 1)
    sigma = _arrays(ck_r, "psi", rng, (4, 1))[1]
    _close(ck_r.evaluator("psi")(lam, sigma), nk_r.psi(lam, sigma), "σ (4, 1) × λ (1, 9)")


def test_bad_arguments_are_named():
    ck, _ = _modules("sphere_on_sphere")
    vf = ck.evaluator("vector_fields")
    with pytest.raises(ValueError, match="argument x must have last axis 5"):
        vf(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="argument p must have last axis 2"):
        vf(np.zeros(5), np.zeros(3))
    with pytest.raises(TypeError, match="takes the arguments x, p"):
        vf()
    with pytest.raises(ValueError, match="not a kernel of this module"):
        s = ck.ca.SX.sym("s")
        ck.evaluator(ck.ca.Function("other", [s], [2 * s]))


def test_concurrent_calls_from_threads():
    ck, nk = _modules("harmonic_on_plane")
    vf = ck.evaluator("vector_fields")
    rng = np.random.default_rng(2)
    xs = [rng.uniform(-1, 1, (n, 5)) for n in (300, 301, 300, 1, 302, 300, 301, 299)]
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda x: vf(x[0] if len(x) == 1 else x), xs * 5))
    for x, got in zip(xs * 5, results):
        _close(got, nk.vector_fields(x[0] if len(x) == 1 else x, check=False), "thread")


def test_compile_c_keeps_the_working_directory_and_runs_concurrently(tmp_path, monkeypatch):
    """Two threads compile into the same folder and a third into another, from a cwd that
    compile_c must neither use nor change; the externals agree with numpy through buffer()."""
    ck, nk = _modules("sphere_on_sphere")
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    seen = []
    done = threading.Event()

    def watch():  # the cwd as other threads see it while the compilations run
        while not done.is_set():
            seen.append(os.getcwd())
            done.wait(0.005)

    watcher = threading.Thread(target=watch)
    watcher.start()
    targets = [tmp_path / "same", tmp_path / "same", tmp_path / "other"]
    try:
        with ThreadPoolExecutor(3) as pool:
            compiled = list(pool.map(lambda d: ck.compile_c(d, ("vector_fields", "rhs"), ("-O1",)), targets))
    finally:
        done.set()
        watcher.join()
    assert os.getcwd() == str(cwd) and set(seen) == {str(cwd)}
    assert os.listdir(cwd) == []
    for d in {str(t) for t in targets}:
        names = os.listdir(d)
        assert "sphere_on_sphere_kernels.c" in names and any(n.endswith(".so") for n in names), names
        assert not [n for n in names if n.startswith(".compile_c-")], names
    x = np.random.default_rng(4).uniform(-1, 1, (20, 5))
    u = np.random.default_rng(5).uniform(-1, 1, (20, 2))
    for functions in compiled:
        _close(ck.evaluator(functions["vector_fields"])(x), nk.vector_fields(x, check=False), "compiled vf")
        _close(ck.evaluator(functions["rhs"])(x, u), nk.rhs(x, u, check=False), "compiled rhs")
