"""The reconstruction study (`nhgen study`, gen/reconstruct/study.py) on the sweep layer.

In this process: the seeds' definition (SeedSequence.spawn, written out), the chunk size not
changing the rows, the whole-sphere error against Parseval's closed form, and three numeric
checks derived here from the true object and the noise model — at noise 0 the fit is exact
for N at or above the object's degree and no better than the unrepresented harmonics' energy
below it; with noise σ the RMS residual is the noise along the contact normal. The CLI's
option checks and a serial run of the command.

Slow tier (processes): serial = LocalCluster(n_workers=2, threads_per_worker=1) at two chunk
sizes, bit for bit; a worker SIGKILLed mid-study changes nothing; the command on its own
local cluster, on --scheduler and on $NHGEN_SCHEDULER gives the serial file's bytes and
leaves no process; Ctrl-C leaves no file and no process; and, on two grasps' coverage, the
error below the degree approaches the unrepresented energy.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from conftest import (ROOT, checked_local_cluster, marked_env, processes_with,
                      run_cli, subprocess_env, worker_killer)
from gen.reconstruct.study import (StudyGrid, exploration_seeds, explorations, run_study, sphere_rms,
                                   true_coefficients)
from gen.reconstruct.study_report import csv_text
from gen.runtime import load_kernels
from gen.sweep import SweepOptions

EXAMPLE = ROOT / "examples" / "harmonic_on_plane.yaml"
GOLDEN = ROOT / "generated" / "harmonic_on_plane"
TRUE = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1}  # the example's object (Bicchi et al. 1995), orthonormal, degree 2


@pytest.fixture(scope="module")
def k():
    return load_kernels(GOLDEN)


def same_rows(a, b) -> bool:
    return len(a.rows) == len(b.rows) and all(x == y for x, y in zip(a.rows, b.rows))


# ---------------------------------------------------------------- definitions


def test_exploration_seeds_are_spawned_from_the_master_seed():
    # the definition, written out: seed index j explores with the first 32-bit word of child j
    expected = [int(np.random.SeedSequence(7, spawn_key=(j,)).generate_state(1, np.uint32)[0]) for j in range(5)]
    assert exploration_seeds(7, 5) == expected
    assert exploration_seeds(7, 3) == expected[:3]  # more seeds extend the list, never reshuffle it
    assert len(set(expected)) == 5


def test_tasks_are_noise_major_and_share_their_seeds_across_noise_levels():
    grid = StudyGrid(noises=(0.0, 0.01, 0.003), seeds=2, degrees=(2,), lambdas=(0.0,), steps=10)
    tasks = explorations(grid)
    seeds = exploration_seeds(0, 2)
    assert [(t.index, t.noise, t.seed_index, t.explore_seed) for t in tasks] == [
        (0, 0.0, 0, seeds[0]), (1, 0.0, 1, seeds[1]), (2, 0.01, 0, seeds[0]), (3, 0.01, 1, seeds[1]),
        (4, 0.003, 0, seeds[0]), (5, 0.003, 1, seeds[1])]


def test_true_coefficients_fold_the_scale_and_the_normalisation():
    # closed forms: unnormalized Y_00 = 1 = √(4π) × orthonormal Y_00; Y_10 = sin v and Y_11 = cos v cos u
    # (no Condon-Shortley phase) are √(4π/3) × their orthonormal functions √(3/4π) sin v, √(3/4π) cos v cos u
    shape = {"normalization": "unnormalized", "scale": 2.0, "coefficients": [(0, 0, 1.0), (1, 0, 0.5), (1, 1, 0.25)]}
    got = true_coefficients(shape)
    assert got[0, 0] == pytest.approx(2.0 * math.sqrt(4 * math.pi))
    assert got[1, 0] == pytest.approx(2.0 * 0.5 * math.sqrt(4 * math.pi / 3))
    assert got[1, 1] == pytest.approx(2.0 * 0.25 * math.sqrt(4 * math.pi / 3))


def test_sphere_rms_is_parsevals_closed_form():
    """Orthonormal harmonics: the mean over the sphere of (Σ d_ls Y_ls)² is Σ d_ls² / 4π."""
    rng = np.random.default_rng(3)
    fitted = {(l, s): float(rng.normal()) for l in range(7) for s in range(-l, l + 1)}
    truth = {(l, s): float(rng.normal()) for l in range(10) for s in range(-l, l + 1) if rng.random() < 0.5}
    union = set(fitted) | set(truth)
    closed = math.sqrt(sum((fitted.get(ls, 0.0) - truth.get(ls, 0.0)) ** 2 for ls in union) / (4 * math.pi))
    assert sphere_rms(fitted, truth) == pytest.approx(closed, rel=1e-12)


# ---------------------------------------------------------------- numeric checks (one serial study)

STEPS, DT, SIGMA = 6000, 0.002, 0.003  # 12 s of rolling per exploration, one grasp


@pytest.fixture(scope="module")
def study(k):
    grid = StudyGrid(noises=(0.0, SIGMA), seeds=1, degrees=(1, 2, 3), lambdas=(0.0, "gcv"), steps=STEPS, dt=DT, seed=1)
    return run_study(k, TRUE, grid)


def rows_of(study, noise, degree, lam=0.0):
    return [r for r in study.rows if r.noise == noise and r.degree == degree and r.lam == lam]


def test_noise_free_fit_is_exact_at_and_above_the_objects_degree(study):
    """The data lie on the degree-2 surface up to the dead reckoning's error (~1e-5, second
    order in the sample interval), so every N ≥ 2 at λ = 0 recovers it."""
    for N in (2, 3):
        for row in rows_of(study, 0.0, N):
            assert row.values["coef_max"] < 2e-4 and row.values["sphere_rms"] < 1e-4, (N, row)
            assert row.values["residual_rms"] < 1e-5


def test_noise_free_fit_below_the_degree_leaves_at_least_the_missing_harmonics(study):
    """N = 1 cannot represent f_20 Y_20: the fit lives in degree ≤ 1, orthogonal to Y_20 over the
    sphere, so (Pythagoras) its whole-sphere error is at least |f_20|/√(4π), the energy of the
    unrepresented harmonic, whatever the coverage; the rolling's uneven coverage lets the
    degree ≤ 1 coefficients absorb part of Y_20 too, so the error stays within a few times it
    (on uniformly spread points it equals it: tests/test_reconstruct.py; on two grasps it comes
    close: the slow test below)."""
    missing = abs(TRUE[2, 0]) / math.sqrt(4 * math.pi)
    for row in rows_of(study, 0.0, 1):
        assert missing * (1 - 1e-9) <= row.values["sphere_rms"] < 4 * missing, row
        assert row.values["coef_max"] >= TRUE[2, 0]  # f_20's whole value is missing


def test_residual_is_the_noise_along_the_contact_normal(k, study):
    """The test's own expectation from the noise model (gen/reconstruct/explore.py): the finger
    plate is the world's z = 0 and the object's outward normal at the contact is −z, so a
    measured contact point off by e (world) lies (e · n)/(n · r̂) off the surface along the
    ray r̂ the fit compares radii on. Along z the point is off by the finger's position noise
    δp_z (σ) plus its orientation noise δθ (σ/10 per axis) times the lever arm: δθ_x y − δθ_y x
    for the contact (x, y) on the plate; the tangential noise slides along the surface and
    costs nothing to first order. So the residual variance is the mean of
    (σ² + (σ/10)² (x² + y²)) / (n · r̂)², less the share (N+1)²/k the fit's parameters absorb,
    with x, y and r̂ from the simulation's truth of the same exploration (rerun from the row's
    seed). The dead reckoning of the origin from the noisy points adds a random walk (~1 % here
    at dt = 0.002, growing like √dt): within 5 %."""
    from gen.reconstruct.explore import explore

    for N in (2, 3):
        for row in rows_of(study, SIGMA, N):
            arrays, _ = explore(k, STEPS, SIGMA, row.explore_seed, dt=DT)
            b = arrays["true_contact_body"]
            ray = np.einsum("kij,kj->ki", arrays["true_object_R"], b / np.linalg.norm(b, axis=1)[:, None])
            x, y = arrays["true_state"][:, 0], arrays["true_state"][:, 1]
            variance = (SIGMA ** 2 + (SIGMA / 10) ** 2 * (x ** 2 + y ** 2)) / ray[:, 2] ** 2
            expected = math.sqrt(np.mean(variance) * (1 - (N + 1) ** 2 / STEPS))
            assert abs(row.values["residual_rms"] / expected - 1) < 0.05, (N, row.values["residual_rms"], expected)


def test_gcv_rows_report_the_chosen_lambda(study):
    for row in study.rows:
        if row.lam == "gcv":
            assert 0 < row.values["lambda_used"] < 10  # GCV's search interval is 1e-9 … 10
        else:
            assert row.values["lambda_used"] == row.lam


def test_chunk_size_does_not_change_the_rows(k):
    grid = StudyGrid(noises=(0.0, SIGMA), seeds=2, degrees=(2, 3), lambdas=(0.0, 0.002), steps=1000, dt=DT, seed=4)
    one, three = run_study(k, TRUE, grid, chunk_size=1), run_study(k, TRUE, grid, chunk_size=3)
    assert (one.chunks, three.chunks) == (4, 2)
    assert same_rows(one, three) and csv_text(one) == csv_text(three)


def test_progress_hears_explorations_and_the_best_error(k):
    grid = StudyGrid(noises=(0.0, SIGMA), seeds=1, degrees=(2,), lambdas=(0.0,), steps=1500, dt=DT)
    heard = []
    result = run_study(k, TRUE, grid, on_task=lambda done, best: heard.append((done, best)))
    errors = [r.values["sphere_rms"] for r in result.rows]  # one fit per exploration
    assert heard == [(1, errors[0]), (2, min(errors))]


def test_a_fit_the_data_cannot_determine_is_a_row_with_its_reason(k):
    """400 samples cannot determine the 100 coefficients of N = 9 on one grasp's patch: that
    row keeps its keys, has no numbers and says why; the study goes on, and the best (N, λ)
    and the summary skip and count it."""
    from gen.reconstruct.study_report import best, summary_lines

    grid = StudyGrid(noises=(0.0,), seeds=1, degrees=(2, 9), lambdas=(0.0,), steps=400, dt=DT)
    result = run_study(k, TRUE, grid)
    ok, failed = result.rows
    assert ok.values and not ok.note
    assert failed.degree == 9 and failed.values == {} and failed.points == 400
    assert "degenerate coverage" in failed.note or "too few points" in failed.note
    assert ",,,,,,," in csv_text(result).splitlines()[2]  # the failed row's numbers are empty fields
    assert best(result)[0]["degree"] == 2 and best(result)[0]["sphere_rms"] == ok.values["sphere_rms"]
    assert summary_lines(result)[-1] == "1 of 2 fits failed (the table's note says why): degenerate coverage at N = 9"


# ---------------------------------------------------------------- the command line (in-process parsing)


@pytest.mark.parametrize("argv, message", [
    (["--degrees", "5,x"], "argument --degrees: 'x' in '5,x': expected a whole number"),
    (["--degrees", "5,5"], "argument --degrees: expected each value at most once"),
    (["--degrees", "41"], "argument --degrees: '41' in '41': expected a degree between 0 and 40"),
    (["--degrees", "2,,3"], "argument --degrees: expected a comma-separated list"),
    (["--lambdas", "0,-1"], "argument --lambdas: '-1' in '0,-1': expected a lambda >= 0 or 'gcv'"),
    (["--lambdas", "gcv,GCV"], "argument --lambdas: expected each value at most once"),
    (["--noise", "0,nan"], "argument --noise: 'nan' in '0,nan': expected a finite number"),
    (["--noise", "-0.1"], "expected a noise level >= 0"),
    (["--seeds", "0"], "argument --seeds: expected a whole number >= 1"),
    (["--chunk-size", "0"], "argument --chunk-size: expected a whole number >= 1"),
    (["--runs", "4"], "argument --runs: invalid choice"),
    (["--out", "study.txt"], "argument --out: expected a file name ending in .csv or .json"),
    (["--plot", "study.xyz"], "argument --plot: expected a file name ending in a format"),
    (["--serial", "--workers", "2"], "not allowed with argument"),
    (["--workers", "2", "--scheduler", "tcp://h:1"], "not allowed with argument"),
    (["--scheduler", "tcp://h :1"], "scheduler address"),
])
def test_bad_option_values_are_located_usage_errors(capsys, argv, message):
    import cli

    with pytest.raises(SystemExit) as info:
        cli.build_parser().parse_args(["study", str(EXAMPLE), *argv])
    assert info.value.code == 2
    assert message in capsys.readouterr().err


def test_options_reach_the_study():
    import cli

    parse = cli.build_parser().parse_args
    args = parse(["study", str(EXAMPLE), "--degrees", "3,1", "--lambdas", "0.5,gcv,0", "--noise", "0.01,0",
                  "--seeds", "3", "--chunk-size", "2"])
    assert (args.degrees, args.lambdas, args.noise, args.seeds, args.chunk_size) == ((3, 1), (0.5, "gcv", 0.0), (0.01, 0.0), 3, 2)
    assert cli._study_sweep(args) == SweepOptions()  # $NHGEN_SCHEDULER, else a local cluster
    assert cli._study_sweep(parse(["study", str(EXAMPLE), "--workers", "3"])) == SweepOptions(workers=3)
    assert cli._study_sweep(parse(["study", str(EXAMPLE), "--scheduler", "tcp://h:8786"])) == SweepOptions(scheduler="tcp://h:8786")
    assert cli._study_sweep(parse(["study", str(EXAMPLE), "--serial"])) == SweepOptions(serial=True)


@pytest.mark.slow  # a study of one exploration in a child process (~5 s)
def test_plot_without_matplotlib_keeps_the_table_and_says_so(tmp_path):
    """A Python where ``import matplotlib`` fails (a package in front of the real one that
    raises ImportError): the table is written, the message names the missing package, exit 1."""
    blocker = tmp_path / "blocked" / "matplotlib"
    blocker.mkdir(parents=True)
    (blocker / "__init__.py").write_text('raise ImportError("no matplotlib here")\n', encoding="utf-8")
    env = subprocess_env()
    env["PYTHONPATH"] = os.pathsep.join([str(blocker.parent), env["PYTHONPATH"]])
    result = run_cli("study", EXAMPLE, "--degrees", "2", "--lambdas", "0", "--noise", "0", "--seeds", "1",
                     "--steps", "400", "--serial", "--out", tmp_path / "s.csv", "--plot", tmp_path / "s.png", "-q",
                     cwd=tmp_path, env=env)
    assert result.returncode == 1, result.stderr
    assert result.stderr == "nhgen: --plot needs matplotlib, which is not installed; the study was written\n"
    assert (tmp_path / "s.csv").read_text(encoding="utf-8").count("\n") == 2  # header and the one fit
    assert not (tmp_path / "s.png").exists()


def test_refusals_write_nothing(tmp_path):
    spec = tmp_path / "object.yaml"
    spec.write_text(EXAMPLE.read_text(encoding="utf-8"), encoding="utf-8")
    result = run_cli("study", spec, "--steps", "3", "--runs", "2", "-o", ROOT / "generated", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert "--steps 3 is fewer than 2 samples for each of the 2 runs" in result.stderr
    result = run_cli("study", ROOT / "examples" / "planar3r_regrasp.yaml", "--out", "s.csv", cwd=tmp_path)
    assert result.returncode == 2 and "study needs a radial_harmonics object and one plane finger" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["object.yaml"]


ARGS = ("--degrees", "1,2", "--lambdas", "0,gcv", "--noise", "0,0.003", "--seeds", "2", "--steps", "1500",
        "--dt", "0.002", "--seed", "5", "-o", str(ROOT / "generated"))


def test_the_command_writes_the_table_and_prints_the_best_fit_per_noise_level(k, tmp_path):
    out, plot = tmp_path / "study.csv", tmp_path / "study.png"
    result = run_cli("study", EXAMPLE, *ARGS, "--serial", "--out", out, "--plot", plot, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    grid = StudyGrid(noises=(0.0, 0.003), seeds=2, degrees=(1, 2), lambdas=(0.0, "gcv"), steps=1500, dt=0.002, seed=5)
    here = run_study(k, TRUE, grid)
    assert out.read_text(encoding="utf-8") == csv_text(here)  # the command's table is the library's
    lines = result.stdout.splitlines()
    for sigma in ("0", "0.003"):  # the degree-2 object: N = 2 beats N = 1 at both levels
        assert any(line.startswith(f"  noise {sigma}: best N = 2, lambda = ") for line in lines), result.stdout
    assert f"study written to {out}" in lines and f"plot written to {plot}" in lines
    assert "study: 4/4 explorations (100.0 %), best whole-sphere RMS error" in result.stderr
    assert plot.stat().st_size > 10_000 and sorted(p.name for p in tmp_path.iterdir()) == ["study.csv", "study.png"]


def test_the_json_table_says_its_grid_and_truth(tmp_path):
    import json

    out = tmp_path / "study.json"
    result = run_cli("study", EXAMPLE, *ARGS, "--serial", "--out", out, "-q", cwd=tmp_path)
    assert result.returncode == 0 and result.stderr == "", result.stderr
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["schema"] == "nhgen.study/1" and data["spec"] == "harmonic_on_plane"
    assert data["truth"] == [[l, s, f] for (l, s), f in sorted(TRUE.items())]
    assert data["grid"]["lambdas"] == [0.0, "gcv"] and len(data["rows"]) == 2 * 2 * 2 * 2
    assert [b["degree"] for b in data["best"]] == [2, 2]


def test_a_row_is_reproduced_by_explore_and_reconstruct(k, tmp_path):
    """The row's explore_seed reruns its exploration: `nhgen explore` + `nhgen reconstruct` print
    the same largest coefficient error (to the 3 digits they print)."""
    grid = StudyGrid(noises=(0.003,), seeds=1, degrees=(2,), lambdas=(0.0,), steps=1500, dt=0.002, seed=9)
    row = run_study(k, TRUE, grid).rows[0]
    data = tmp_path / "data.npz"
    assert run_cli("explore", EXAMPLE, "--steps", "1500", "--dt", "0.002", "--noise", "0.003", "--seed", row.explore_seed,
                   "--out", data, "-q", "-o", ROOT / "generated", cwd=tmp_path).returncode == 0
    result = run_cli("reconstruct", data, "--degree", "2", "--lambda", "0", "--out", tmp_path / "o.yaml", "-q", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert f"max coefficient error {row.values['coef_max']:.3g}," in result.stdout


# ---------------------------------------------------------------- on dask.distributed (slow tier)


@pytest.fixture(scope="module")
def cluster():
    with checked_local_cluster(2) as c:
        yield c


# N = 6 on one grasp's data: 49 coefficients, where two BLAS threads would round differently
CLUSTER_GRID = StudyGrid(noises=(0.0, SIGMA), seeds=3, degrees=(2, 6), lambdas=(0.0, "gcv"), steps=3000, dt=DT, seed=2)


@pytest.fixture(scope="module")
def serial_study(k):
    return run_study(k, TRUE, CLUSTER_GRID)


@pytest.mark.slow
def test_cluster_study_is_bit_identical_to_serial(cluster, k, serial_study):
    for size in (1, 4):
        said = []
        r = run_study(k, TRUE, CLUSTER_GRID, chunk_size=size, say=said.append,
                      sweep=SweepOptions(scheduler=cluster.scheduler_address))
        assert said == [f"sweep: {-(-6 // size)} chunks on the scheduler at {cluster.scheduler_address} (2 workers)"]
        assert same_rows(r, serial_study) and csv_text(r) == csv_text(serial_study)


@pytest.mark.slow
def test_a_worker_killed_mid_study_changes_nothing(cluster, k, serial_study):
    import distributed

    control = distributed.Client(cluster)
    try:
        control.wait_for_workers(2, timeout=60)
        on_task, killed = worker_killer(control)
        r = run_study(k, TRUE, CLUSTER_GRID, on_task=on_task, sweep=SweepOptions(scheduler=cluster.scheduler_address))
        assert killed and killed[0][1] < CLUSTER_GRID.tasks  # killed after the first exploration, before the last
        assert killed[0][0] not in control.scheduler_info(n_workers=-1)["workers"]  # that worker is gone
        assert same_rows(r, serial_study)
        control.wait_for_workers(2, timeout=60)  # the nanny restarted it, for the tests that follow
    finally:
        control.close()


@pytest.fixture(scope="module")
def serial_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial-study") / "study.csv"
    result = run_cli("study", EXAMPLE, *ARGS, "--serial", "--out", out, "-q")
    assert result.returncode == 0 and result.stderr == "", result.stderr
    return out.read_bytes(), result.stdout


@pytest.mark.slow
def test_study_on_its_own_local_cluster_leaves_no_process(tmp_path, serial_file):
    out = tmp_path / "study.csv"
    mark, env = marked_env(NHGEN_SCHEDULER="tcp://127.0.0.1:1")  # --workers is explicit: it wins over this
    result = run_cli("study", EXAMPLE, *ARGS, "--workers", "2", "--out", out, env=env)
    assert result.returncode == 0, result.stderr
    assert "sweep: 4 chunks on a local cluster of 2 worker processes (1 thread each)" in result.stderr
    assert out.read_bytes() == serial_file[0]
    printed = [line for line in result.stdout.splitlines() if not line.startswith("study written to")]
    assert printed == [line for line in serial_file[1].splitlines() if not line.startswith("study written to")]
    assert processes_with(mark) == []


@pytest.mark.slow
@pytest.mark.parametrize("how", ["option", "environment"])
def test_study_on_a_scheduler(tmp_path, cluster, serial_file, how):
    out = tmp_path / "study.csv"
    address = cluster.scheduler_address
    if how == "option":
        result = run_cli("study", EXAMPLE, *ARGS, "--chunk-size", "3", "--scheduler", address, "--out", out)
    else:
        result = run_cli("study", EXAMPLE, *ARGS, "--chunk-size", "3", "--out", out,
                         env=subprocess_env(NHGEN_SCHEDULER=address))
    assert result.returncode == 0, result.stderr
    assert f"sweep: 2 chunks on the scheduler at {address} (2 workers)" in result.stderr
    assert out.read_bytes() == serial_file[0]


@pytest.mark.slow
def test_study_with_no_scheduler_fails_clearly(tmp_path):
    out = tmp_path / "study.csv"
    result = run_cli("study", EXAMPLE, *ARGS, "--out", out, "-q", env=subprocess_env(NHGEN_SCHEDULER="tcp://127.0.0.1:1"))
    assert result.returncode == 1, result.stderr
    assert "cannot reach the scheduler at tcp://127.0.0.1:1" in result.stderr and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_ctrl_c_mid_study_leaves_no_output_and_no_process(tmp_path):
    out, plot = tmp_path / "study.csv", tmp_path / "study.png"
    scratch = tmp_path.parent / f"{tmp_path.name}-tmp"  # the child's TMPDIR: where the turned kernels go
    scratch.mkdir()
    mark, env = marked_env(TMPDIR=str(scratch))
    child = subprocess.Popen([sys.executable, str(ROOT / "cli.py"), "study", str(EXAMPLE), "--runs", "2", "--steps", "20000",
                              "--seeds", "6", "--noise", "0.003", "--degrees", "2,4", "--workers", "2",
                              "-o", str(ROOT / "generated"), "--out", str(out), "--plot", str(plot)],
                             cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)  # its own process group, as a terminal's job
    said = []
    try:
        for line in child.stderr:  # wait until the first exploration has come back from the cluster
            said.append(line)
            if line.startswith("study: 1/6 explorations"):
                break
        os.killpg(child.pid, signal.SIGINT)  # Ctrl-C reaches the whole group, workers included
        _, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    assert child.returncode == 130, err
    assert "interrupted" in err
    assert list(tmp_path.iterdir()) == []  # no table, no plot, no temporary file
    work = [line for line in said if line.startswith("run 2: generating the kernels")]
    assert work and f"(numpy, in {scratch}{os.sep}nhgen-study-" in work[0], said  # they were generated there …
    assert not [p for p in scratch.iterdir() if p.name.startswith("nhgen-study-")]  # … and are gone
    assert processes_with(mark) == []


@pytest.mark.slow
def test_on_two_grasps_the_error_below_the_degree_approaches_the_missing_energy(k, tmp_path):
    """Two grasps (the second turned 90° about body x) spread the points over the whole sphere,
    so the degree ≤ 1 fit absorbs little of Y_20: its whole-sphere error is the missing energy
    |f_20|/√(4π) within 25 % on each of three seeds (measured 5–18 %; one grasp leaves up to
    2.6×), and never below it."""
    from gen.reconstruct.rotate import axis_rotation, turned_kernels

    Q = axis_rotation("x", 90)
    shape = {"coefficients": [(l, s, f) for (l, s), f in TRUE.items()]}
    turned = [(Q, turned_kernels(shape, Q, "turned_x", tmp_path))]
    grid = StudyGrid(noises=(0.0,), seeds=3, degrees=(1, 2), lambdas=(0.0,), steps=20000, dt=DT, runs=2)
    result = run_study(k, TRUE, grid, turned=turned)
    missing = abs(TRUE[2, 0]) / math.sqrt(4 * math.pi)
    for row in result.rows:
        if row.degree == 1:
            assert 1 - 1e-9 <= row.values["sphere_rms"] / missing < 1.25, row
        else:
            assert row.values["coef_max"] < 2e-4, row
