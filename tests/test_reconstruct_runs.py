"""gen.reconstruct: exploration in several grasps (issue 13): the turned body's coefficients,
the data format's runs, dead reckoning run by run, coverage of the caps (docs/theory.md §8)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from gen.reconstruct.harmonics import indices, radius
from gen.reconstruct.rotate import axis_rotation, rotated_coefficients

ROOT = Path(__file__).resolve().parents[1]
TRUE = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1}
SHAPE = {"coefficients": [(l, s, f) for (l, s), f in TRUE.items()]}


def _directions(n, seed):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1)[:, None]


def _chart(d):
    """(u, v) of unit directions d (..., 3), written here rather than taken from the code under test."""
    return np.arctan2(d[..., 1], d[..., 0]), np.arcsin(np.clip(d[..., 2], -1, 1))


def _random_rotation(seed):
    """A rotation from the QR of a Gaussian matrix (det fixed to +1): independent of axis_rotation."""
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


@pytest.mark.parametrize("normalization, scale", [("orthonormal", 1.0), ("unnormalized", 0.7)])
def test_turned_coefficients_give_the_radius_in_the_turned_direction(normalization, scale):
    """ρ_Q(d) = ρ(Qᵀ d), evaluated directly at 500 random directions, for a random body of
    degree 5 (every s) and a random rotation; and each degree's coefficient norm is kept
    (a rotation acts orthogonally on the degree-l harmonics)."""
    rng = np.random.default_rng(1)
    body = {ls: rng.normal(0, 0.1) for ls in indices(5)}
    body[0, 0] = 1.0
    Q = _random_rotation(2)
    g = rotated_coefficients(body, Q, normalization, scale)
    d = _directions(500, 3)
    u, v = _chart(d)
    ub, vb = _chart(d @ Q)  # rows Qᵀ d
    direct = scale * radius(body, ub, vb, normalization=normalization)
    assert np.max(np.abs(radius(g, u, v) - direct)) < 1e-12
    if normalization == "orthonormal":
        for l in range(6):
            before = sum(f * f for (m, _), f in body.items() if m == l)
            after = sum(f * f for (m, _), f in g.items() if m == l)
            assert abs(after - before) < 1e-13 * max(before, 1), l
    assert max(l for l, _ in g) == 5


def test_seed_object_turned_a_quarter_about_x_in_closed_form():
    """Turned 90° about x, z ↦ … the direction d reads ρ at Qᵀ d = (x, z, −y): Y_10 ∝ z becomes
    ∝ −y = −cos v sin u, i.e. −Y_1,−1; 3z² − 1 becomes 3y² − 1 = −½(3 sin² v − 1) − (3/2) cos² v cos 2u,
    i.e. −½ Y_20 − (√3/2) Y_22 (Y_20 = √(5/16π)(3t² − 1), Y_22 = √(15/16π) cos² v cos 2u)."""
    Q = axis_rotation("x", 90)
    assert np.array_equal(Q, [[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    g = rotated_coefficients(TRUE, Q)
    expected = {(0, 0): 1.0, (1, -1): -0.4, (2, 0): -0.05, (2, 2): -0.1 * math.sqrt(3) / 2}
    assert set(g) == set(expected)
    assert all(abs(g[ls] - f) < 1e-14 for ls, f in expected.items())
    # about z the seed's body of revolution is unchanged
    g = rotated_coefficients(TRUE, axis_rotation("z", 37))
    assert set(g) == set(TRUE) and all(abs(g[ls] - f) < 1e-14 for ls, f in TRUE.items())


def test_rotated_coefficients_refuse_a_reflection():
    with pytest.raises(ValueError, match="rotation"):
        rotated_coefficients(TRUE, np.diag([1.0, 1.0, -1.0]))


@pytest.fixture(scope="module")
def kernels():
    from gen.runtime import load_kernels

    return load_kernels(ROOT / "generated" / "harmonic_on_plane")


def _check_on_the_body(points, truth_points, tol):
    """The dead-reckoned points lie on the spec's body (its radius evaluated at their direction)
    and match the simulation's truth."""
    u, v = _chart(points / np.linalg.norm(points, axis=1)[:, None])
    assert np.max(np.abs(np.linalg.norm(points, axis=1) - radius(TRUE, u, v))) < tol
    assert np.max(np.linalg.norm(points - truth_points, axis=1)) < tol


def test_two_runs_bookkeeping_with_a_turn_that_keeps_the_body(kernels):
    """A turn about the body z axis leaves the seed's body of revolution as it is, so its run can
    roll on the same kernels: the two runs' samples, poles and frames are then checked without
    generating a turned object. Each run is reckoned from its own initial pose (that of the
    common frame: the turn appears in it), and every point lies on the body in that frame."""
    from gen.reconstruct.explore import explore
    from gen.reconstruct.reckon import dead_reckon

    Q = axis_rotation("z", 60)
    arrays, header = explore(kernels, 3001, 0.0, 4, dt=0.001, regrasps=[(Q, kernels)])
    runs = header["runs"]
    assert [(r["start"], r["stop"]) for r in runs] == [(0, 1501), (1501, 3001)]
    assert np.all(np.diff(arrays["t"]) > 0)
    # the second grasp starts at the same contact state, so the common frame is turned by Qᵀ
    R0, R1 = (np.asarray(r["initial_object_pose"]["R"]) for r in runs)
    assert np.allclose(R1, R0 @ Q, atol=1e-12)
    points = dead_reckon(arrays, header)
    _check_on_the_body(points.points, arrays["true_contact_body"], 1e-5)
    # reckoning across the regrasp (one run from the first pose) is wrong by the turn
    single = dict(header, runs=None)
    wrong = dead_reckon(arrays, single)
    assert np.max(np.linalg.norm(wrong.points[1501:] - arrays["true_contact_body"][1501:], axis=1)) > 0.1


def _write(path, arrays, header):
    with open(path, "wb") as fh:
        np.savez(fh, header=np.array(json.dumps(header)), **arrays)


def test_a_version_one_file_reads_as_one_run(kernels, tmp_path):
    from gen.reconstruct import data
    from gen.reconstruct.explore import explore
    from gen.reconstruct.reckon import dead_reckon

    arrays, header = explore(kernels, 400, 0.0, 5, dt=0.001)
    data.save(tmp_path / "v2.npz", arrays, header)
    _, new = data.load(tmp_path / "v2.npz")
    old = {key: value for key, value in json.loads(str(np.load(tmp_path / "v2.npz")["header"])).items() if key != "runs"}
    old["version"] = 1
    _write(tmp_path / "v1.npz", arrays, old)
    files, head = data.load(tmp_path / "v1.npz")
    assert [(r["start"], r["stop"]) for r in head["runs"]] == [(0, 400)]
    assert np.array_equal(dead_reckon(files, head).points, dead_reckon(files, new).points)


@pytest.mark.parametrize("edit, message", [
    (lambda runs: runs[1].update(start=5), r"runs\[1\] starts at sample 5; .* must start at 200"),
    (lambda runs: runs[1].update(stop=300), "runs end at sample 300, but the file has 400 samples"),
    (lambda runs: runs[0]["initial_object_pose"].update(R=[[1, 0, 0], [0, 1, 0], [0, 0, 2]]),
     r"runs\[0\].initial_object_pose.R is not a rotation"),
    (lambda runs: runs.clear(), "runs must be a non-empty list"),
])
def test_bad_runs_are_named(kernels, tmp_path, edit, message):
    from gen.reconstruct import data
    from gen.reconstruct.explore import explore

    arrays, header = explore(kernels, 400, 0.0, 5, dt=0.001, regrasps=[(axis_rotation("z", 90), kernels)])
    data.save(tmp_path / "d.npz", arrays, header)
    head = json.loads(str(np.load(tmp_path / "d.npz")["header"]))
    edit(head["runs"])
    _write(tmp_path / "d.npz", arrays, head)
    with pytest.raises(data.DataError, match=message):
        data.load(tmp_path / "d.npz")


@pytest.mark.parametrize("argv, message", [
    (["--runs", "4"], "argument --runs: invalid choice"),
    (["--runs", "3", "--steps", "5"], "--steps 5 is fewer than 2 samples for each of the 3 runs"),
])
def test_explore_refuses_bad_runs(tmp_path, argv, message):
    from conftest import run_cli

    result = run_cli("explore", ROOT / "examples" / "harmonic_on_plane.yaml", "--out", tmp_path / "d.npz", *argv,
                     cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "d.npz").exists()


@pytest.mark.parametrize("example", ["planar3r_regrasp", "sphere_on_sphere"])
def test_explore_refuses_a_spec_it_cannot_roll(tmp_path, example):
    """A spec with no object (a regrasp arm) or with the wrong surfaces is refused by name,
    not by a traceback."""
    from conftest import run_cli

    spec = ROOT / "examples" / f"{example}.yaml"
    result = run_cli("explore", spec, "--out", tmp_path / "d.npz", cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert f"{spec}: explore needs a radial_harmonics object and one plane finger" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "d.npz").exists()


@pytest.fixture(scope="module")
def turned(tmp_path_factory):
    """The seed's object turned 90° about its body x axis (the CLI's run 2), generated (~10 s)."""
    from gen.reconstruct.rotate import turned_kernels

    Q = axis_rotation("x", 90)
    return Q, turned_kernels(SHAPE, Q, "turned_x", tmp_path_factory.mktemp("turned"))


@pytest.mark.slow  # the fixture generates the turned object (~10 s)
def test_turned_spec_reads_back_the_turned_coefficients(turned):
    """The generated spec holds the closed-form coefficients of the quarter turn (above), and its
    kernels' surface is the original body's in the turned direction."""
    Q, k = turned
    x = np.column_stack([np.zeros((50, 2)), np.random.default_rng(8).uniform(-1.2, 1.2, (50, 2)), np.zeros(50)])
    b = k.position_object(x)  # points of the turned body in its own frame
    original = b @ Q  # rows Qᵀ b: back in the common frame
    d = original / np.linalg.norm(original, axis=1)[:, None]
    assert np.max(np.abs(np.linalg.norm(original, axis=1) - radius(TRUE, *_chart(d)))) < 1e-12


@pytest.mark.slow
def test_two_run_dead_reckoning_matches_the_truth_without_noise(kernels, turned):
    """Noise-free, two runs (the second grasp turned 90° about x): every dead-reckoned point is
    within 1e-5 of the simulation's body-frame truth, in the common frame, and on the body."""
    from gen.reconstruct.explore import explore
    from gen.reconstruct.reckon import dead_reckon

    arrays, header = explore(kernels, 10000, 0.0, 2, dt=0.001, regrasps=[turned])
    points = dead_reckon(arrays, header)
    assert points.drift["orientation_rad_max"] < 1e-5
    _check_on_the_body(points.points, arrays["true_contact_body"], 1e-5)


@pytest.mark.slow
def test_explore_runs_two_writes_two_runs_that_reconstruct(tmp_path):
    """`nhgen explore --runs 2`: the turned object's kernels are generated in a temporary folder
    (nothing is left beside the data file), the header records both runs with the second's turn,
    and `nhgen reconstruct` dead-reckons them onto the body (drift printed ≤ 1e-5 noise-free)."""
    from conftest import run_cli

    from gen.reconstruct import data

    result = run_cli("explore", ROOT / "examples" / "harmonic_on_plane.yaml", "-o", ROOT / "generated",
                     "--runs", "2", "--steps", "1001", "--dt", "0.001", "--seed", "3", "--out", tmp_path / "d.npz",
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "in 2 runs (501, 500 samples)" in result.stdout
    assert [p.name for p in tmp_path.iterdir()] == ["d.npz"]
    arrays, header = data.load(tmp_path / "d.npz")
    assert header["version"] == 2 and [(r["start"], r["stop"]) for r in header["runs"]] == [(0, 501), (501, 1001)]
    assert np.array_equal(header["runs"][1]["turn"], axis_rotation("x", 90))
    from gen.reconstruct.reckon import dead_reckon

    points = dead_reckon(arrays, header)
    _check_on_the_body(points.points, arrays["true_contact_body"], 1e-5)
    result = run_cli("reconstruct", tmp_path / "d.npz", "--degree", "2", "--lambda", "0", "--out", tmp_path / "o.yaml",
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "spec written to" in result.stdout
