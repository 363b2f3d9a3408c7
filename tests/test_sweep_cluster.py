"""The sweep layer on dask.distributed: SKIP's Algorithm 1 and the throw kind's timing-noise
trials on a LocalCluster(n_workers=2, threads_per_worker=1) are bit-identical to the serial
run and to other chunk sizes, a worker killed mid-sweep changes nothing, task errors surface
clearly, and `nhgen regrasp` and `nhgen throw --trials` run on their own local cluster, on
--scheduler and on $NHGEN_SCHEDULER, and leave no process or partial output behind (Ctrl-C
included).

One cluster per module (starting one costs seconds); it is closed at the end and the test
checks that no worker process outlives it. Every test here starts processes and runs for
seconds to tens of seconds: the whole module is in the slow tier.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import distributed
import numpy as np
import pytest

from conftest import (ROOT, checked_local_cluster, marked_env, processes_with, run_cli,
                      sigint_for_children, subprocess_env, worker_killer)
from gen.planners.skip import SkipChunk, check_chunk, feasibility_search
from gen.runtime import load_kernels
from gen.spec import load_spec
from gen.sweep import SweepError, SweepOptions, kernel_ref, make_chunks, open_sweep

pytestmark = pytest.mark.slow

EXAMPLE = ROOT / "examples" / "planar3r_regrasp.yaml"
GOLDEN = ROOT / "generated" / "planar3r_regrasp"
BOX = load_spec(EXAMPLE).regrasp
LOWER, UPPER = np.asarray(BOX.lower, float), np.asarray(BOX.upper, float)
N, CAP, SEED = 1500, 300, 11  # samples, step cap (keeps chunks short; applied alike everywhere), seed


@pytest.fixture(scope="module")
def cluster():
    with checked_local_cluster(2) as c:
        yield c


@pytest.fixture(scope="module")
def kernels():
    return load_kernels(GOLDEN)


@pytest.fixture(scope="module")
def serial(kernels):
    return feasibility_search(kernels, LOWER, UPPER, n_samples=N, seed=SEED, max_steps=CAP,
                              sweep=SweepOptions(serial=True, chunk_size=250))


def same(a, b):
    return (np.array_equal(a.index, b.index) and np.array_equal(a.feasible, b.feasible)
            and a.evaluations == b.evaluations and a.gave_up == b.gave_up and a.max_steps == b.max_steps)


def test_cluster_search_is_bit_identical_to_serial(cluster, kernels, serial):
    assert 0 < len(serial.index) < N
    for size in (250, 500):
        r = feasibility_search(kernels, LOWER, UPPER, n_samples=N, seed=SEED, max_steps=CAP,
                               sweep=SweepOptions(scheduler=cluster.scheduler_address, chunk_size=size))
        assert r.where == f"the scheduler at {cluster.scheduler_address}" and r.chunks == N // size
        assert same(r, serial)


def test_a_task_error_says_what_went_wrong(cluster):
    ref = kernel_ref(load_kernels(GOLDEN))
    bad = type(ref)(ref.folder, ref.backend, ref.file, "0" * 64)  # not the file the workers find
    tasks = [SkipChunk(bad, c, LOWER, UPPER, None, 1e-3, 257, 1.5, CAP) for c in make_chunks(0, 500, 250)]
    with open_sweep(SweepOptions(scheduler=cluster.scheduler_address), len(tasks)) as sweep:
        with pytest.raises(SweepError, match="differs from the client's"):
            sweep.map(check_chunk, tasks)


def test_a_worker_killed_mid_sweep_changes_nothing(cluster, kernels, serial):
    control = distributed.Client(cluster)
    try:
        on_chunk, killed = worker_killer(control)
        r = feasibility_search(kernels, LOWER, UPPER, n_samples=N, seed=SEED, max_steps=CAP, on_chunk=on_chunk,
                               sweep=SweepOptions(scheduler=cluster.scheduler_address, chunk_size=250))
        assert killed and killed[0][1] < N  # killed after the first chunk, before the last
        assert killed[0][0] not in control.scheduler_info(n_workers=-1)["workers"]  # that worker is gone
        assert same(r, serial)
        control.wait_for_workers(2, timeout=60)  # the nanny restarted it, for the tests that follow
    finally:
        control.close()


# ---------------------------------------------------------------- the command

def plan_without_timings(path):
    data = json.loads(path.read_text(encoding="utf-8"))
    data.pop("timings")
    return data


ARGS = ("--seed", "2", "--samples", "500", "--chunk-size", "250")


@pytest.fixture(scope="module")
def serial_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "plan.json"
    result = run_cli("regrasp", EXAMPLE, *ARGS, "--serial", "--out", out, "-q")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # quiet: no progress line
    return plan_without_timings(out)


def test_regrasp_on_its_own_local_cluster_leaves_no_process(tmp_path, serial_plan):
    out = tmp_path / "plan.json"
    mark, env = marked_env(NHGEN_SCHEDULER="tcp://127.0.0.1:1")  # --workers is explicit: it wins over this
    result = run_cli("regrasp", EXAMPLE, *ARGS, "--workers", "2", "--out", out, env=env)
    assert result.returncode == 0, result.stderr
    assert "sweep: 2 chunks on a local cluster of 2 worker processes" in result.stderr
    assert "sweep: 500/500 samples (100.0 %)" in result.stderr
    assert plan_without_timings(out) == serial_plan
    assert processes_with(mark) == []


@pytest.mark.parametrize("how", ["option", "environment"])
def test_regrasp_on_a_scheduler(tmp_path, cluster, serial_plan, how):
    out = tmp_path / "plan.json"
    address = cluster.scheduler_address
    if how == "option":
        result = run_cli("regrasp", EXAMPLE, *ARGS, "--scheduler", address, "--out", out)
    else:
        result = run_cli("regrasp", EXAMPLE, *ARGS, "--out", out, env=subprocess_env(NHGEN_SCHEDULER=address))
    assert result.returncode == 0, result.stderr
    assert f"sweep: 2 chunks on the scheduler at {address} (2 workers)" in result.stderr
    assert plan_without_timings(out) == serial_plan


def test_ctrl_c_mid_sweep_leaves_no_output_and_no_process(tmp_path):
    out, plot = tmp_path / "plan.json", tmp_path / "toss.png"
    mark, env = marked_env()
    with sigint_for_children():  # Ctrl-C must reach it even when pytest runs in the background
        child = subprocess.Popen([sys.executable, str(ROOT / "cli.py"), "regrasp", str(EXAMPLE), "--samples", "20000",
                                  "--chunk-size", "250", "--workers", "2", "--out", str(out), "--plot", str(plot)],
                                 cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 start_new_session=True)  # its own process group, as a terminal's job
    try:
        for line in child.stderr:  # wait until the sweep runs on the cluster
            if line.startswith("sweep: ") and "/20000 samples" in line:
                break
        os.killpg(child.pid, signal.SIGINT)  # Ctrl-C reaches the whole group, workers included
        _, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    assert child.returncode == 130, err
    assert "interrupted" in err
    assert list(tmp_path.iterdir()) == []  # no plan, no plot, no temporary file
    assert processes_with(mark) == []


# ---------------------------------------------------------------- the throw kind's trials

THROW = ROOT / "examples" / "throw_ball.yaml"
THROW_GOLDEN = ROOT / "generated" / "throw_ball"
TRIALS, TRIAL_SEED, TRIAL_SIGMA = 1500, 5, 0.02  # 6 blocks; σ = 20 ms: hits and misses both
TRIAL_FIELDS = ("t_open", "t_release", "cause", "height", "miss", "hit")


@pytest.fixture(scope="module")
def throw_kernels():
    return load_kernels(THROW_GOLDEN)


@pytest.fixture(scope="module")
def throw_serial(throw_kernels):
    from gen.planners.throw import rigid_nominal, timing_trials

    rigid_open = rigid_nominal(throw_kernels, float(throw_kernels.THROW["open"]))
    return rigid_open, timing_trials(throw_kernels, TRIALS, TRIAL_SEED, TRIAL_SIGMA, None, rigid_open,
                                     sweep=SweepOptions(serial=True, chunk_size=250))


def same_trials(a, b):
    (na, ra, ga), (nb, rb, gb) = a, b
    return np.array_equal(na, nb) and all(
        np.array_equal(getattr(x, f), getattr(y, f), equal_nan=f in ("t_release", "height"))
        for x, y in ((ra, rb), (ga, gb)) for f in TRIAL_FIELDS)


def test_cluster_trials_are_bit_identical_to_serial(cluster, throw_kernels, throw_serial):
    from gen.planners.throw import timing_trials

    rigid_open, serial_trials = throw_serial
    assert 0 < serial_trials[1].hit.sum() < TRIALS
    for size in (250, 500):
        said = []
        r = timing_trials(throw_kernels, TRIALS, TRIAL_SEED, TRIAL_SIGMA, None, rigid_open, say=said.append,
                          sweep=SweepOptions(scheduler=cluster.scheduler_address, chunk_size=size))
        assert said == [f"sweep: {-(-TRIALS // size)} chunks on the scheduler at {cluster.scheduler_address} (2 workers)"]
        assert same_trials(r, serial_trials)


def test_a_worker_killed_mid_trials_changes_nothing(cluster, throw_kernels, throw_serial):
    from gen.planners.throw import timing_trials

    rigid_open, serial_trials = throw_serial
    control = distributed.Client(cluster)
    try:
        control.wait_for_workers(2, timeout=60)
        on_chunk, killed = worker_killer(control)
        r = timing_trials(throw_kernels, TRIALS, TRIAL_SEED, TRIAL_SIGMA, None, rigid_open, on_chunk=on_chunk,
                          sweep=SweepOptions(scheduler=cluster.scheduler_address, chunk_size=250))
        assert killed and killed[0][1] < TRIALS  # killed after the first chunk, before the last
        assert killed[0][0] not in control.scheduler_info(n_workers=-1)["workers"]  # that worker is gone
        assert same_trials(r, serial_trials)
        control.wait_for_workers(2, timeout=60)  # the nanny restarted it, for the tests that follow
    finally:
        control.close()


THROW_ARGS = ("--trials", "1000", "--seed", "4", "--timing-noise", "0.02", "--chunk-size", "250")


def throw_without_timings(path):
    data = json.loads(path.read_text(encoding="utf-8"))
    data.pop("timings")
    return data


@pytest.fixture(scope="module")
def serial_throw(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial-throw") / "throw.json"
    result = run_cli("throw", THROW, *THROW_ARGS, "--serial", "--out", out, "-q")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # quiet: no progress line
    data = throw_without_timings(out)
    assert data["trials"]["n"] == 1000 and 0 < data["trials"]["hits"] < 1000
    return data, result.stdout


def test_throw_on_its_own_local_cluster_leaves_no_process(tmp_path, serial_throw):
    out = tmp_path / "throw.json"
    mark, env = marked_env(NHGEN_SCHEDULER="tcp://127.0.0.1:1")  # --workers is explicit: it wins over this
    result = run_cli("throw", THROW, *THROW_ARGS, "--workers", "2", "--out", out, env=env)
    assert result.returncode == 0, result.stderr
    assert "sweep: 4 chunks on a local cluster of 2 worker processes" in result.stderr
    hits = serial_throw[0]["trials"]["hits"]
    assert f"sweep: 1000/1000 trials (100.0 %), {hits} hits, ETA 0 s" in result.stderr
    assert throw_without_timings(out) == serial_throw[0]
    printed = [line for line in result.stdout.splitlines() if not line.startswith("throw written to")]
    assert printed == [line for line in serial_throw[1].splitlines() if not line.startswith("throw written to")]
    assert processes_with(mark) == []


@pytest.mark.parametrize("how", ["option", "environment"])
def test_throw_on_a_scheduler(tmp_path, cluster, serial_throw, how):
    out = tmp_path / "throw.json"
    address = cluster.scheduler_address
    if how == "option":
        result = run_cli("throw", THROW, *THROW_ARGS, "--scheduler", address, "--out", out)
    else:
        result = run_cli("throw", THROW, *THROW_ARGS, "--out", out, env=subprocess_env(NHGEN_SCHEDULER=address))
    assert result.returncode == 0, result.stderr
    assert f"sweep: 4 chunks on the scheduler at {address} (2 workers)" in result.stderr
    assert throw_without_timings(out) == serial_throw[0]


def test_throw_with_no_scheduler_fails_clearly(tmp_path):
    out = tmp_path / "throw.json"
    result = run_cli("throw", THROW, *THROW_ARGS, "--out", out, "-q", env=subprocess_env(NHGEN_SCHEDULER="tcp://127.0.0.1:1"))
    assert result.returncode == 1, result.stderr
    assert "cannot reach the scheduler at tcp://127.0.0.1:1" in result.stderr and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_mid_trials_leaves_no_output_and_no_process(tmp_path):
    out, plot = tmp_path / "throw.json", tmp_path / "throw.png"
    mark, env = marked_env()
    with sigint_for_children():  # Ctrl-C must reach it even when pytest runs in the background
        child = subprocess.Popen([sys.executable, str(ROOT / "cli.py"), "throw", str(THROW), "--trials", "40000",
                                  "--chunk-size", "250", "--workers", "2", "--out", str(out), "--plot", str(plot)],
                                 cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 start_new_session=True)  # its own process group, as a terminal's job
    try:
        for line in child.stderr:  # wait until the trials run on the cluster
            if line.startswith("sweep: ") and "/40000 trials" in line:
                break
        os.killpg(child.pid, signal.SIGINT)  # Ctrl-C reaches the whole group, workers included
        _, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    assert child.returncode == 130, err
    assert "interrupted" in err
    assert list(tmp_path.iterdir()) == []  # no throw.json, no plot, no temporary file
    assert processes_with(mark) == []
