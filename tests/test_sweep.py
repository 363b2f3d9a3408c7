"""The sweep layer (gen/sweep) without a cluster: the seeded sample stream, the mode rules,
the progress line, kernel references, SKIP's chunked search in this process, and the
regrasp command's sweep options. The dask.distributed side is in tests/test_sweep_cluster.py.
"""

from __future__ import annotations

import hashlib
import io
import shutil

import numpy as np
import pytest

from conftest import ROOT
from gen.planners.skip import adaptive_check, feasibility_search
from gen.runtime import load_kernels
from gen.spec import load_spec
from gen.sweep import (BLOCK, KernelRef, ProgressLine, SweepOptions, draw_uniform, format_eta, kernel_ref,
                       make_chunks, resolve_mode)

EXAMPLE = ROOT / "examples" / "planar3r_regrasp.yaml"
GOLDEN = ROOT / "generated" / "planar3r_regrasp"
BOX = load_spec(EXAMPLE).regrasp
LOWER, UPPER = np.asarray(BOX.lower, float), np.asarray(BOX.upper, float)


def stream(seed, n, chunk_size, lower=LOWER, upper=UPPER):
    return np.concatenate([draw_uniform(c, lower, upper) for c in make_chunks(seed, n, chunk_size)])


# ---------------------------------------------------------------- the sample stream

def test_stream_is_defined_per_block_of_sample_indices():
    n, k = 1_130, LOWER.size  # 4 whole blocks and a short one
    x = stream(7, n, 500)
    # the definition, written out: block b from SeedSequence(seed) child b (spawn_key (b,))
    rows = []
    for b in range(-(-n // BLOCK)):
        m = min(BLOCK, n - b * BLOCK)
        rows.append(np.random.default_rng(np.random.SeedSequence(7, spawn_key=(b,))).random((m, k)))
    expected = LOWER + (UPPER - LOWER) * np.concatenate(rows)
    assert np.array_equal(x, expected)
    for size in (BLOCK, 750, 10_000):
        assert np.array_equal(stream(7, n, size), x)
    assert np.all(x >= LOWER) and np.all(x <= UPPER)
    assert not np.array_equal(stream(8, n, 500), x)
    # a longer sweep under the same seed starts with the same samples
    assert np.array_equal(stream(7, 2_000, 1_000)[:n], x)


def test_chunks_carry_seeds_and_counts_only():
    chunks = make_chunks(0, 25_000, 10_000)
    assert [(c.index, c.start, c.count) for c in chunks] == [(0, 0, 10_000), (1, 10_000, 10_000), (2, 20_000, 5_000)]
    assert [len(c.seeds) for c in chunks] == [40, 40, 20]
    assert all(isinstance(s, np.random.SeedSequence) for c in chunks for s in c.seeds)
    assert make_chunks(0, 0, 10_000) == []
    for bad in (0, 100, 300, 10_001):
        with pytest.raises(ValueError, match=f"multiple of {BLOCK}"):
            make_chunks(0, 1000, bad)


# ---------------------------------------------------------------- where a sweep runs

def test_mode_rules():
    env = {"NHGEN_SCHEDULER": "tcp://cluster:8786"}
    assert resolve_mode(SweepOptions(serial=True), 10, env) == ("serial", None)
    assert resolve_mode(SweepOptions(), 10, env) == ("scheduler", "tcp://cluster:8786")
    assert resolve_mode(SweepOptions(scheduler="tcp://other:1"), 10, env) == ("scheduler", "tcp://other:1")
    assert resolve_mode(SweepOptions(workers=3), 10, env) == ("local", 3)  # an explicit option wins
    assert resolve_mode(SweepOptions(workers=3), 2, {}) == ("local", 2)    # no idle workers
    assert resolve_mode(SweepOptions(), 1, {}) == ("serial", None)         # one chunk: no cluster
    assert resolve_mode(SweepOptions(), 1, env)[0] == "scheduler"          # … unless asked for
    mode, n = resolve_mode(SweepOptions(), 100, {})
    assert mode == "local" and n >= 1
    for bad in ({"serial": True, "workers": 2}, {"serial": True, "scheduler": "x:1"},
                {"workers": 2, "scheduler": "x:1"}, {"workers": 0}):
        with pytest.raises(ValueError):
            SweepOptions(**bad)


def test_progress_line_counts_and_eta():
    now = [0.0]
    out = io.StringIO()
    line = ProgressLine(1000, out, interval=5.0, clock=lambda: now[0])
    now[0] = 10.0
    line(250, 30)                      # 25 samples/s → 750 left in 30 s
    now[0] = 12.0
    line(500, 61)                      # within the interval: not written (not a terminal)
    now[0] = 20.0
    line(1000, 120)                    # the last chunk is always written
    assert out.getvalue().splitlines() == [
        "sweep: 250/1000 samples (25.0 %), 30 feasible, ETA 30 s",
        "sweep: 1000/1000 samples (100.0 %), 120 feasible, ETA 0 s"]
    assert format_eta(75) == "1 min 15 s" and format_eta(7300) == "2 h 1 min" and format_eta(float("inf")) == "?"


# ---------------------------------------------------------------- kernels by reference

def test_kernel_reference_names_the_folder_and_the_file(tmp_path):
    ref = kernel_ref(load_kernels(GOLDEN))
    assert ref.folder == str(GOLDEN.resolve()) and ref.backend == "numpy" and ref.file == "numpy_kernels.py"
    assert ref.sha256 == hashlib.sha256((GOLDEN / "numpy_kernels.py").read_bytes()).hexdigest()
    assert ref.load().SIGMA == load_kernels(GOLDEN).SIGMA
    copy = tmp_path / "planar3r_regrasp"
    shutil.copytree(GOLDEN, copy)
    (copy / "numpy_kernels.py").write_text((copy / "numpy_kernels.py").read_text() + "\n# changed\n")
    with pytest.raises(RuntimeError, match="differs from the client's"):
        KernelRef(str(copy), "numpy", "numpy_kernels.py", ref.sha256).load()
    with pytest.raises(RuntimeError, match="same path as the client"):
        KernelRef(str(tmp_path / "absent"), "numpy", "numpy_kernels.py", ref.sha256).load()


def test_a_compiled_module_is_built_and_kept_to_one_thread_on_a_worker(tmp_path):
    folder = tmp_path / "fake"
    folder.mkdir()
    (folder / "c_kernels.py").write_text(
        "KERNELS = ('psi',)\nBUILT = []\n"
        "def build():\n    BUILT.append(1)\n"
        "def psi(lam, sigma, p=None, *, threads=None):\n    return threads\n")
    module = load_kernels(folder, "c")
    ref = kernel_ref(module)
    assert ref.backend == "c"
    loaded = ref.load()
    assert loaded.psi(None, None) == 1 and loaded.BUILT == [1]  # built once, one thread per worker


# ---------------------------------------------------------------- SKIP's chunked search, here

def test_chunked_search_equals_one_unchunked_check():
    k = load_kernels(GOLDEN)
    n, cap = 600, 300  # the step cap keeps the test short; it is part of the check, so applied alike
    results = [feasibility_search(k, LOWER, UPPER, n_samples=n, seed=4, max_steps=cap,
                                  sweep=SweepOptions(serial=True, chunk_size=c)) for c in (250, 500)]
    # independently: all n samples of the stream in one adaptive_check call
    samples = stream(4, n, 10_000)
    whole = adaptive_check(k, samples, None, 1e-3, max_steps=cap)
    for r in results:
        assert r.where == "this process" and r.n_samples == n and r.gave_up == whole.gave_up
        assert np.array_equal(r.index, np.flatnonzero(whole.feasible))
        assert np.array_equal(r.feasible, samples[whole.feasible])
        assert r.evaluations == whole.evaluations and r.max_steps == int(whole.steps.max())
    assert 0 < len(results[0].index) < n
    assert [r.chunks for r in results] == [3, 2]


# ---------------------------------------------------------------- CLI options (argument checks only)

@pytest.mark.parametrize("args, message", [
    (("--serial", "--workers", "2"), "not allowed with argument"),
    (("--workers", "2", "--scheduler", "tcp://h:1"), "not allowed with argument"),
    (("--workers", "0"), "--workers"),
    (("--chunk-size", "300"), "multiple of 250"),
    (("--scheduler", "tcp://h :1"), "scheduler address"),
])
def test_regrasp_sweep_options_are_checked(capsys, args, message):
    import cli

    with pytest.raises(SystemExit) as info:
        cli.build_parser().parse_args(["regrasp", str(EXAMPLE), *args])
    assert info.value.code == 2 and message in capsys.readouterr().err


def test_regrasp_sweep_options_reach_the_planner():
    import cli

    args = cli.build_parser().parse_args(["regrasp", str(EXAMPLE), "--workers", "3", "--chunk-size", "500"])
    assert cli._sweep_for(args) == SweepOptions(workers=3, chunk_size=500)
    args = cli.build_parser().parse_args(["regrasp", str(EXAMPLE), "--scheduler", "tcp://h:8786"])
    assert cli._sweep_for(args) == SweepOptions(scheduler="tcp://h:8786")
    args = cli.build_parser().parse_args(["regrasp", str(EXAMPLE), "--serial"])
    assert cli._sweep_for(args) == SweepOptions(serial=True)
