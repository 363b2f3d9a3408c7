"""The throw kind's timing-noise trials on the sweep layer, in this process: the noise stream's
definition, the same trial outcomes whatever the chunk size, each block's throws as the plain
simulation gives them, the progress counts, and `nhgen throw`'s sweep options. The trials on
a LocalCluster, with a worker killed, on --scheduler / $NHGEN_SCHEDULER and under Ctrl-C are
in tests/test_sweep_cluster.py.
"""

from __future__ import annotations

import io

import numpy as np
import pytest

from conftest import ROOT
from gen.planners import throw as T
from gen.runtime import load_kernels
from gen.sweep import BLOCK, ProgressLine, SweepOptions, draw_normal, make_chunks

EXAMPLE = ROOT / "examples" / "throw_ball.yaml"
GOLDEN = ROOT / "generated" / "throw_ball"
FIELDS = ("t_open", "t_release", "cause", "height", "miss", "hit")
N, SEED, SIGMA = 620, 3, 0.02  # 2 whole blocks and a short one; σ = 20 ms: hits and misses both


@pytest.fixture(scope="module")
def k():
    return load_kernels(GOLDEN)


@pytest.fixture(scope="module")
def rigid_open(k):
    return T.rigid_nominal(k, float(k.THROW["open"]))


def same_trials(a, b) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f), equal_nan=f in ("t_release", "height"))
               and getattr(a, f).dtype == getattr(b, f).dtype for f in FIELDS)


def test_noise_stream_is_defined_per_block():
    z = np.concatenate([draw_normal(c) for c in make_chunks(SEED, N, 500)])
    # the definition, written out: block b from SeedSequence(seed) child b (spawn_key (b,))
    parts = [np.random.default_rng(np.random.SeedSequence(SEED, spawn_key=(b,))).standard_normal(min(BLOCK, N - b * BLOCK))
             for b in range(-(-N // BLOCK))]
    assert np.array_equal(z, np.concatenate(parts))
    for size in (BLOCK, 750, 10_000):
        assert np.array_equal(np.concatenate([draw_normal(c) for c in make_chunks(SEED, N, size)]), z)
    assert abs(z.mean()) < 4 / np.sqrt(N) and abs(z.std() - 1) < 0.1  # N(0, 1), loosely


@pytest.fixture(scope="module")
def serial(k, rigid_open):
    return T.timing_trials(k, N, SEED, SIGMA, None, rigid_open, sweep=SweepOptions(serial=True, chunk_size=250))


def test_trials_do_not_depend_on_the_chunk_size(k, rigid_open, serial):
    noise, rolling, rigid = serial
    assert 0 < rolling.hit.sum() < N and 0 < rigid.hit.sum() < N  # σ = 20 ms: a mixed outcome
    for size in (500, 10_000):
        n2, r2, g2 = T.timing_trials(k, N, SEED, SIGMA, None, rigid_open, sweep=SweepOptions(serial=True, chunk_size=size))
        assert np.array_equal(n2, noise) and same_trials(r2, rolling) and same_trials(g2, rigid)


def test_each_block_is_the_plain_simulation_of_its_noise(k, rigid_open, serial):
    """Independently of the sweep: the noise is σ times the written-out block draws, and block
    b's outcomes are those of ``throws`` / ``rigid_throws`` called on that block's openings."""
    noise, rolling, rigid = serial
    last = k.THROW["duration"] * (1 - 1e-9)
    for b in range(-(-N // BLOCK)):
        rows = slice(b * BLOCK, min((b + 1) * BLOCK, N))
        z = np.random.default_rng(np.random.SeedSequence(SEED, spawn_key=(b,))).standard_normal(rows.stop - rows.start)
        assert np.array_equal(noise[rows], SIGMA * z)
        plain = T.throws(k, np.clip(k.THROW["open"] + SIGMA * z, 0.0, last))
        assert np.array_equal(rolling.t_open[rows], plain.rolled.t_open)
        assert np.array_equal(rolling.t_release[rows], plain.rolled.t_release, equal_nan=True)
        assert [T.CAUSES[c] for c in rolling.cause[rows]] == list(plain.rolled.cause)
        assert np.array_equal(rolling.hit[rows], plain.hit) and np.array_equal(rolling.miss[rows], plain.miss)
        stiff = T.rigid_throws(k, np.clip(rigid_open + SIGMA * z, 0.0, last))
        assert np.array_equal(rigid.hit[rows], stiff.hit)
        assert np.array_equal(rigid.height[rows], stiff.flight.position[:, 1], equal_nan=True)
    counts = rolling.causes()
    assert sum(counts.values()) == N and list(counts) == list(T.CAUSES)


def test_progress_hears_trials_and_hits(k, rigid_open, serial):
    heard = []
    _, rolling, _ = T.timing_trials(k, N, SEED, SIGMA, None, rigid_open, on_chunk=lambda d, h: heard.append((d, h)),
                                    sweep=SweepOptions(serial=True, chunk_size=250))
    # the running sums of the chunks' trials and hits, counted here from the result
    ends = [250, 500, N]
    assert heard == [(e, int(rolling.hit[:e].sum())) for e in ends]
    out = io.StringIO()
    line = ProgressLine(N, out, unit="trials", found="hits", clock=lambda: 0.0)
    line(*heard[-1])
    assert out.getvalue() == f"sweep: {N}/{N} trials (100.0 %), {heard[-1][1]} hits, ETA 0 s\n"


def test_no_trials_is_refused(k):
    with pytest.raises(ValueError, match="whole number >= 1"):
        T.timing_trials(k, 0, 0, SIGMA)


# ---------------------------------------------------------------- CLI options (argument checks only)

@pytest.mark.parametrize("args, message", [
    (("--serial", "--workers", "2"), "not allowed with argument"),
    (("--workers", "2", "--scheduler", "tcp://h:1"), "not allowed with argument"),
    (("--serial", "--scheduler", "tcp://h:1"), "not allowed with argument"),
    (("--workers", "0"), "--workers"),
    (("--chunk-size", "300"), "multiple of 250"),
    (("--scheduler", "tcp://h :1"), "scheduler address"),
])
def test_throw_sweep_options_are_checked(capsys, args, message):
    import cli

    with pytest.raises(SystemExit) as info:
        cli.build_parser().parse_args(["throw", str(EXAMPLE), *args])
    assert info.value.code == 2 and message in capsys.readouterr().err


def test_throw_sweep_options_reach_the_trials():
    import cli

    parse = cli.build_parser().parse_args
    assert cli._sweep_for(parse(["throw", str(EXAMPLE), "--workers", "3", "--chunk-size", "500"])) == \
        SweepOptions(workers=3, chunk_size=500)
    assert cli._sweep_for(parse(["throw", str(EXAMPLE), "--scheduler", "tcp://h:8786"])) == SweepOptions(scheduler="tcp://h:8786")
    assert cli._sweep_for(parse(["throw", str(EXAMPLE), "--serial"])) == SweepOptions(serial=True)
    assert cli._sweep_for(parse(["throw", str(EXAMPLE)])) == SweepOptions()  # $NHGEN_SCHEDULER, else local
