"""Closing the loop of Bicchi et al. (1995): explore → reconstruct (zonal) → plan on the estimate
→ execute on the true object → replan (gen.planners.execute, `nhgen plan --execute-on`)."""

import json
from pathlib import Path

import numpy as np
import pytest

import cli
from gen.reconstruct.fit import fit
from gen.reconstruct.harmonics import radius

ROOT = Path(__file__).resolve().parents[1]
TRUE = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1}
X0 = np.array([0, 0, -np.pi / 4, np.pi / 4, 0])  # seed 000's example, STATE = (x_f, y_f, u_o, v_o, psi)
XF = np.array([2, 1, np.pi / 4, -np.pi / 4, 0])
FROM, TO = "x_f=0,y_f=0,u_o=-pi/4,v_o=pi/4,psi=0", "x_f=2,y_f=1,u_o=pi/4,v_o=-pi/4,psi=0"


def _spec(name, coefficients):
    co = ", ".join(f"f_{l}_{s}: {f!r}" for (l, s), f in sorted(coefficients.items()))
    return (f"name: {name}\nobject:\n  surface: radial_harmonics\n  normalization: orthonormal\n"
            f"  coefficients: {{{co}}}\nfingers:\n  - {{name: f, surface: plane, contact: soft_finger}}\n"
            "inputs: finger_relative_to_object\nlie: {depth: 3}\n")


def test_zonal_fit_keeps_only_s_zero_and_recovers_a_body_of_revolution():
    rng = np.random.default_rng(4)
    u, v = rng.uniform(-np.pi, np.pi, 3000), np.arcsin(rng.uniform(-1, 1, 3000))
    truth = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1, (3, 0): -0.02}
    F = fit(u, v, radius(truth, u, v), degree=4, lam=0, zonal=True)
    assert F.index == [(l, 0) for l in range(5)]
    assert max(abs(F.as_dict()[ls] - truth.get(ls, 0.0)) for ls in F.index) < 1e-10
    # on a surface that is not of revolution the zonal fit is the best zonal approximation:
    # its coefficients are the azimuthal average's (f_1_1 cos u averages out), not f_1_1's
    tilted = {**truth, (1, 1): 0.05}
    Fz = fit(u, v, radius(tilted, u, v), degree=4, lam=0, zonal=True)
    assert (1, 1) not in Fz.as_dict()
    assert abs(Fz.as_dict()[(1, 0)] - 0.4) < 0.01


@pytest.fixture(scope="module")
def loop(tmp_path_factory, c_build_cache):
    """Explore the true object (README's run: 40 s of rolling, σ = 0.003 = 1 % of the radius),
    fit a zonal N = 4 estimate (GCV), generate it and the object halfway to the truth.

    The estimate and the true object are generated with the compiled C backend too, and built
    into the run's C cache (``c_build_cache``), so that ``nhgen plan --execute-on`` plans and
    executes on compiled kernels, as it does for a user whose folders hold them (without a C
    compiler it falls back to the numpy kernels, the same plans to round-off). The in-process
    checks here load the numpy kernels."""
    import warnings

    from gen.reconstruct.explore import explore
    from gen.reconstruct.reckon import dead_reckon
    from gen.runtime import load_kernels

    tmp = tmp_path_factory.mktemp("loop")
    true_k = load_kernels(ROOT / "generated" / "harmonic_on_plane")
    arrays, header = explore(true_k, 40000, 0.003, 1, dt=0.001)
    header["initial_object_pose"] = {k: np.asarray(v) for k, v in header["initial_object_pose"].items()}
    points = dead_reckon(arrays, header)
    F = fit(points.u, points.v, points.rho, 4, "gcv", zonal=True)
    est = F.as_dict()
    half = {ls: 0.5 * (est.get(ls, 0.0) + TRUE.get(ls, 0.0)) for ls in set(est) | set(TRUE)}
    for name, co in (("estimate", est), ("halfway", half)):
        (tmp / f"{name}.yaml").write_text(_spec(name, co))
    gen = str(tmp / "gen")
    assert cli.main(["generate", str(tmp / "halfway.yaml"), "-o", gen, "-q", "--backend", "numpy"]) == 0
    truth = str(ROOT / "examples" / "harmonic_on_plane.yaml")
    assert cli.main(["generate", str(tmp / "estimate.yaml"), truth, "-o", gen, "-q", "--backend", "numpy,c"]) == 0
    with pytest.MonkeyPatch.context() as mp, warnings.catch_warnings():
        mp.setenv("XDG_CACHE_HOME", str(c_build_cache))
        warnings.simplefilter("ignore", RuntimeWarning)  # no compiler: the plan falls back to numpy
        for name in ("estimate", "harmonic_on_plane"):
            load_kernels(tmp / "gen" / name, "c")  # builds the library (or finds it) now
    return {"tmp": tmp, "true": true_k, "est": load_kernels(tmp / "gen" / "estimate"),
            "half": load_kernels(tmp / "gen" / "halfway"), "fit": F}


@pytest.mark.slow
def test_first_plan_misses_by_what_the_estimates_error_predicts(loop):
    """The miss is first order in the model error: executed on the object halfway between the
    estimate and the truth, the same plan misses by half as much (to 15 % of the miss; the
    second-order part is ~6 % here: the plan rolls ~60 rad over the poles, so a radius error
    of 7e-4 RMS becomes a miss of 0.33), and on the estimate itself it does not miss."""
    from gen.planners.execute import execute
    from gen.planners.registry import PLANNERS

    est, true_k, half = loop["est"], loop["true"], loop["half"]
    plan = PLANNERS["triangular"].plan(est, X0, XF, {"T": 1.0, "variant": "auto", "progress": None})
    assert plan.final_error < 1e-9
    miss = {}
    for name, k in (("est", est), ("half", half), ("true", true_k)):
        _, xs = execute(plan, k, est, X0)
        d = xs[-1] - XF
        d[[2, 4]] = (d[[2, 4]] + np.pi) % (2 * np.pi) - np.pi
        miss[name] = d
    full = np.max(np.abs(miss["true"]))
    assert np.max(np.abs(miss["est"])) < 1e-8
    assert full > 1e-3  # the estimate is measurably wrong: 1 % noise, N = 4
    assert np.max(np.abs(miss["half"] - 0.5 * miss["true"])) < 0.15 * 0.5 * full


@pytest.mark.slow
def test_replanning_on_the_estimate_reaches_the_goal_on_the_true_object(loop, capsys, monkeypatch, c_build_cache):
    monkeypatch.setenv("XDG_CACHE_HOME", str(c_build_cache))  # where the fixture built the C kernels
    out = loop["tmp"] / "loop.json"
    rc = cli.main(["plan", str(loop["tmp"] / "estimate.yaml"), "-o", str(loop["tmp"] / "gen"), "--from", FROM,
                   "--to", TO, "--execute-on", str(ROOT / "examples" / "harmonic_on_plane.yaml"),
                   "--out", str(out), "-q"])
    assert rc == 0, capsys.readouterr().err
    data = json.loads(out.read_text())
    rounds = data["execution"]["rounds"]
    errors = [r["error"] for r in rounds]
    assert data["execution"]["converged"] and errors[-1] < 1e-6 and len(rounds) <= 8
    assert all(b < 0.5 * a for a, b in zip(errors, errors[1:]))
    # plan.json's rounds are what the true object does: replaying the last round's inputs on
    # the true kernels reaches the recorded state
    from gen.planners.simulate import simulate

    last = rounds[-1]
    traj = simulate(loop["true"], np.array(last["from"]), list(zip(last["durations"], last["inputs"])))
    assert np.max(np.abs(traj.final - np.array(last["reached"]))) < 1e-9
    assert "below 1e-06 after" in capsys.readouterr().out


def test_execute_on_a_spec_with_another_state_exits_2(tmp_path, capsys):
    rc = cli.main(["plan", str(ROOT / "examples" / "harmonic_on_plane.yaml"), "-o", str(ROOT / "generated"),
                   "--method", "ls", "--from", "0,0,0,0,0", "--to", "0,0,0,0,0.01", "--out", str(tmp_path / "p.json"),
                   "--execute-on", str(ROOT / "examples" / "chained_form.yaml"), "-q"])
    assert rc == 2
    assert "differ" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["0", "-1e-6", "nan"])
def test_tol_must_be_positive(value, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["plan", "x.yaml", "--from", "0", "--to", "0", "--tol", value])
    assert exit_.value.code == 2
    assert "--tol" in capsys.readouterr().err


def test_nearest_goal_shifts_angles_by_whole_turns_only():
    from gen.planners.execute import nearest_goal
    from gen.runtime import load_kernels

    k = load_kernels(ROOT / "generated" / "harmonic_on_plane")
    x = np.array([0.0, 0.0, 3.0, 0.2, -3.0])
    g = nearest_goal(k, x, np.array([1.0, 2.0, -3.0, 0.3, 3.0]))
    assert np.allclose(g, [1.0, 2.0, -3.0 + 2 * np.pi, 0.3, 3.0 - 2 * np.pi])


def test_fit_plots_are_drawn(tmp_path):
    """`--plot` (surfaces + data + meridian errors) and `--grid` (fits over N, λ) write PNGs
    of the stated layout with something drawn in every panel."""
    mpimg = pytest.importorskip("matplotlib.image")
    from gen.reconstruct.plot import GRID_DEGREES, GRID_LAMBDAS, plot_fit, plot_grid

    rng = np.random.default_rng(5)
    u, v = rng.uniform(-np.pi, np.pi, 4000), np.arcsin(rng.uniform(-1, 1, 4000))
    rho = radius(TRUE, u, v) + rng.normal(0, 0.003, u.size)
    fits = {(N, lam): fit(u, v, rho, N, lam) for N in GRID_DEGREES for lam in GRID_LAMBDAS}
    points = (rho * np.array([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])).T
    plot_fit(tmp_path / "fit.png", fits[9, 2e-3], points, TRUE)
    plot_grid(tmp_path / "grid.png", fits, u, v, rho, TRUE)
    for name, (height, width) in (("fit.png", (572, 1705)), ("grid.png", (840, 1080))):
        image = mpimg.imread(tmp_path / name)
        assert image.shape[:2] == (height, width)
        rows, cols = len(GRID_DEGREES), len(GRID_LAMBDAS)
        if name == "grid.png":  # every panel has drawn pixels other than the background
            for i in range(rows):
                for j in range(cols):
                    cell = image[i * height // rows:(i + 1) * height // rows, j * width // cols:(j + 1) * width // cols, :3]
                    assert np.std(cell) > 0.05


def test_reconstruct_refuses_the_same_file_for_plot_and_grid(tmp_path, capsys):
    target = tmp_path / "both.png"
    rc = cli.main(["reconstruct", str(tmp_path / "data.npz"), "--out", str(tmp_path / "o.yaml"),
                   "--plot", str(target), "--grid", str(target), "-q"])
    assert rc == 2
    assert "--plot and --grid are the same file" in capsys.readouterr().err
