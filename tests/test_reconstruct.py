"""gen.reconstruct: harmonics basis, fit, dead reckoning, exploration, CLI errors (docs/theory.md §8)."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.special import lpmv

from gen.reconstruct.fit import FitError, fit
from gen.reconstruct.harmonics import design_matrix, indices, radius

ROOT = Path(__file__).resolve().parents[1]
TRUE = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1}
RNG = np.random.default_rng(0)
U, V = RNG.uniform(-np.pi, np.pi, 40), RNG.uniform(-1.5, 1.5, 40)


def test_basis_matches_nhgen_sympy_definition():
    sympy = pytest.importorskip("sympy")
    from gen.geometry.harmonics import real_harmonic

    u, v = sympy.symbols("u v")
    for kind in ("orthonormal", "unnormalized"):
        X = design_matrix(U, V, 6, kind)
        for j, (l, s) in enumerate(indices(6)):
            f = sympy.lambdify((u, v), real_harmonic(l, s, u, v, kind), "numpy")
            ref = f(U, V) * np.ones_like(U)
            assert np.allclose(X[:, j], ref, rtol=1e-11, atol=1e-12), (kind, l, s)


def test_basis_matches_scipy_lpmv_without_condon_shortley_phase():
    X = design_matrix(U, V, 9)
    for j, (l, s) in enumerate(indices(9)):
        m = abs(s)
        p = (-1) ** m * lpmv(m, l, np.sin(V))  # scipy includes (−1)^m; nhgen does not
        norm = math.sqrt((2 - (m == 0)) * (2 * l + 1) / (4 * math.pi) * math.factorial(l - m) / math.factorial(l + m))
        ang = 1.0 if s == 0 else (np.cos(m * U) if s > 0 else np.sin(m * U))
        assert np.allclose(X[:, j], norm * ang * p, rtol=1e-10, atol=1e-12), (l, s)


def test_basis_closed_forms_up_to_degree_two():
    X = design_matrix(U, V, 2)
    c, t = np.cos(V), np.sin(V)
    pi = math.pi
    forms = {(0, 0): np.full_like(U, 0.5 / math.sqrt(pi)),
             (1, -1): math.sqrt(3 / (4 * pi)) * c * np.sin(U), (1, 0): math.sqrt(3 / (4 * pi)) * t,
             (1, 1): math.sqrt(3 / (4 * pi)) * c * np.cos(U),
             (2, 0): math.sqrt(5 / (16 * pi)) * (3 * t ** 2 - 1),
             (2, 1): math.sqrt(15 / (4 * pi)) * t * c * np.cos(U), (2, -1): math.sqrt(15 / (4 * pi)) * t * c * np.sin(U),
             (2, 2): math.sqrt(15 / (16 * pi)) * c ** 2 * np.cos(2 * U), (2, -2): math.sqrt(15 / (16 * pi)) * c ** 2 * np.sin(2 * U)}
    for j, ls in enumerate(indices(2)):
        assert np.allclose(X[:, j], forms[ls], atol=1e-14), ls


def _sphere_points(n, seed=1, vmax=1.0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, n), np.arcsin(rng.uniform(-vmax, vmax, n))


def test_noise_free_known_surface_recovered_to_1e_10():
    u, v = _sphere_points(2000)
    truth = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1, (3, -2): 0.05, (4, 3): -0.02}
    F = fit(u, v, radius(truth, u, v), degree=5, lam=0)
    assert max(abs(f - truth.get(ls, 0.0)) for ls, f in F.as_dict().items()) < 1e-10


def test_blockwise_qr_matches_one_householder_qr_of_the_whole():
    """The fit's triangle, folded block by block (chunks and blocks that do not divide k),
    equals numpy's QR of the whole [A | y] up to the signs of its rows, and the residual left
    outside it is numpy's least-squares residual."""
    from gen.reconstruct.fit import _reduce

    u, v = _sphere_points(7001, seed=4)
    rho = radius(TRUE, u, v) + np.random.default_rng(5).normal(0, 0.003, u.size)
    A = design_matrix(u, v, 6)
    R, z, rest = _reduce(u, v, rho, 6, list(range(A.shape[1])), chunk=3000, block=700)
    T = np.linalg.qr(np.column_stack([A, rho]), mode="r")
    ours = np.column_stack([R, z])
    sign = lambda M: M * np.sign(np.diag(M[:, :len(M)]))[:, None]
    assert np.max(np.abs(sign(ours) - sign(T[:-1]))) < 1e-12 * np.max(np.abs(T))
    _, residual, *_ = np.linalg.lstsq(A, rho, rcond=None)
    assert abs(rest - residual[0]) < 1e-10 * residual[0]


def test_bad_data_errors_name_the_problem():
    u, v = _sphere_points(50)
    with pytest.raises(FitError, match="too few points"):
        fit(u, v, radius(TRUE, u, v), degree=9, lam=0.002)
    u, v = _sphere_points(500)
    rho = radius(TRUE, u, v)
    rho[7] = np.nan
    with pytest.raises(FitError, match="non-finite rho"):
        fit(u, v, rho, degree=3, lam=0.002)
    with pytest.raises(FitError, match="degenerate coverage.*f_1_0"):  # all points on the equator
        fit(u, np.zeros_like(u), radius(TRUE, u, 0 * u), degree=3, lam=0.002)


def _equal_weight_design(azimuths=8):
    """Points on which the equal-weight mean is the sphere's mean, exactly, for every function
    of degree ≤ 5 in t = sin v and of trigonometric degree < ``azimuths`` in u: t at the nodes of
    5-point Chebyshev (equal-weight) quadrature on [−1, 1] (0, ±a, ±b with a² + b² = 5/6,
    a⁴ + b⁴ = 1/2, from matching the moments of t² and t⁴; odd moments vanish by symmetry),
    u equispaced. Products of two harmonics of degree ≤ 2 have degree ≤ 4 in t (with the
    (1 − t²)^m factor) and ≤ 4 in u, so there (1/k) Σ Y_a Y_b = δ_ab / 4π exactly."""
    root = math.sqrt(25 / 36 - 4 * 7 / 72)  # a², b² are the roots of x² − (5/6) x + 7/72
    a, b = math.sqrt((5 / 6 - root) / 2), math.sqrt((5 / 6 + root) / 2)
    t = np.array([0.0, a, -a, b, -b])
    assert abs(np.mean(t ** 2) - 1 / 3) < 1e-15 and abs(np.mean(t ** 4) - 1 / 5) < 1e-15  # ∫t^j dt / 2
    u = -np.pi + 0.3 + 2 * np.pi * np.arange(azimuths) / azimuths
    U, T = np.meshgrid(u, t)
    return U.ravel(), np.arcsin(T.ravel())


@pytest.mark.parametrize("lam, r", [(0.002, 1.0), (0.05, 1.0), (0.05, 2.0), (3.0, 0.5)])
def test_penalty_shrinks_degree_l_by_one_over_one_plus_lambda_l_l_plus_1_to_the_r(lam, r):
    """The objective (1/k) Σ res² + (λ/4π) Σ [l(l+1)]^r f² (both terms means over the sphere):
    where the data's mean is the sphere's mean, AᵀA/k = I/4π and the minimiser is
    f_ls = f_ls_true / (1 + λ [l(l+1)]^r) — whatever the basis normalisation, λ = 0.002 costs
    0.4 % at l = 1."""
    u, v = _equal_weight_design()
    truth = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1, (1, 1): 0.05, (1, -1): -0.03, (2, -2): 0.03, (2, 1): -0.02}
    F = fit(u, v, radius(truth, u, v), degree=2, lam=lam, r=r)
    for (l, s), f in F.as_dict().items():
        expected = truth.get((l, s), 0.0) / (1 + lam * (l * (l + 1.0)) ** r)
        assert abs(f - expected) < 1e-13, (l, s, f, expected)


def test_gcv_chooses_the_lambda_that_minimises_the_expected_error():
    """On data spread uniformly over the sphere (k points, noise σ) a coefficient's estimate is
    s_l (f + noise) with s_l = 1/(1 + λ l(l+1)) and noise variance 4πσ²/k, so the expected
    mean-square radial error is (1/4π) Σ_ls [(1 − s_l)² f_ls² + s_l² 4πσ²/k]; GCV, which does
    not know f or σ, must pick (in the fit's scale) about the λ that minimises it, computed here
    on a fine grid. The coefficient uncertainties then cover the errors."""
    u, v = _sphere_points(5000)
    k, sigma, N = u.size, 0.003, 9
    rng = np.random.default_rng(3)
    F = fit(u, v, radius(TRUE, u, v) + rng.normal(0, sigma, k), degree=N, lam="gcv")
    grid = np.logspace(-8, 0, 4001)
    risk = np.zeros_like(grid)
    for l, s in indices(N):
        shrink = 1 / (1 + grid * l * (l + 1))
        risk += (1 - shrink) ** 2 * TRUE.get((l, s), 0.0) ** 2 + shrink ** 2 * 4 * math.pi * sigma ** 2 / k
    best = grid[np.argmin(risk)]
    # to first order in λ the minimiser is (4πσ²/k) Σ_ls l(l+1) / Σ_ls f_ls² [l(l+1)]² ≈ 1.1e-4
    first_order = (4 * math.pi * sigma ** 2 / k * sum(l * (l + 1) for l, _ in indices(N))
                   / sum(f * f * (l * (l + 1)) ** 2 for (l, _), f in TRUE.items()))
    assert abs(best / first_order - 1) < 0.1, (best, first_order)
    assert abs(math.log(F.lam / best)) < math.log(1.5), (F.lam, best)
    err = np.array([F.as_dict()[ls] - TRUE.get(ls, 0.0) for ls in F.index])
    assert np.mean(np.abs(err) < 3 * F.sigma) > 0.9


def _sphere_rms(fn):
    """RMS of fn(u, v) over the sphere by a product rule exact for band-limited functions of
    degree ≤ 9 squared (degree 18): 10 Gauss–Legendre nodes in t = sin v, 24 equispaced u (> 18)."""
    t, w = np.polynomial.legendre.leggauss(10)
    u = 2 * np.pi * np.arange(24) / 24
    U, T = np.meshgrid(u, t)
    W = np.broadcast_to(w[:, None], U.shape) / (2 * len(u))  # weights summing to 1
    return float(np.sqrt(np.sum(W * fn(U, np.arcsin(T)) ** 2)))


def test_degree_seven_under_fits_an_object_with_degree_eight_and_nine_detail():
    """The object of Bicchi et al. (1995) has degree 2, so every N ≥ 2 contains it: N = 7 cannot under-fit it
    (the ordering of Fig. 4 is shown on it for λ in the exploration test). Here the object is
    the paper's plus small degree-8 and -9 terms, which N = 7 cannot represent: on uniform data
    (noise σ = 1 %, λ = 0.002) its fit leaves their whole RMS √((f_80² + f_9,-3²)/4π) as radial
    error (orthogonal harmonics), while N = 9 keeps them up to the shrinkage 1/(1 + λ l(l+1))
    (13 % and 15 % lost), plus the noise of 100 coefficients √(100·σ²/k) and the 0.4 % / 1.2 %
    rounding of f_10, f_20 — a closed-form prediction the N = 9 error meets to 15 %."""
    truth = {**TRUE, (8, 0): 0.03, (9, -3): 0.02}
    u, v = _sphere_points(20000, seed=6)
    k, sigma, lam = u.size, 0.003, 0.002
    rho = radius(truth, u, v) + np.random.default_rng(7).normal(0, sigma, k)
    error = {N: _sphere_rms(lambda U, V, F=fit(u, v, rho, N, lam): F.radius(U, V) - radius(truth, U, V))
             for N in (7, 9)}
    unrepresentable = math.sqrt((0.03 ** 2 + 0.02 ** 2) / (4 * math.pi))
    lost = {(l, s): f * lam * l * (l + 1) / (1 + lam * l * (l + 1)) for (l, s), f in truth.items()}
    predicted_9 = math.sqrt(sum(x * x for x in lost.values()) / (4 * math.pi) + 100 * sigma ** 2 / k)
    assert abs(error[7] / unrepresentable - 1) < 0.1, (error[7], unrepresentable)
    assert abs(error[9] / predicted_9 - 1) < 0.15, (error[9], predicted_9)
    assert error[7] > 4 * error[9]


@pytest.fixture(scope="module")
def kernels():
    from gen.runtime import load_kernels

    return load_kernels(ROOT / "generated" / "harmonic_on_plane")


def _reckon(kernels, steps, noise, seed, dt):
    from gen.reconstruct.explore import explore
    from gen.reconstruct.reckon import dead_reckon

    arrays, header = explore(kernels, steps, noise, seed, dt=dt)
    header["initial_object_pose"] = {k: np.asarray(v) for k, v in header["initial_object_pose"].items()}
    return arrays, dead_reckon(arrays, header)


def test_dead_reckoned_points_match_truth_without_noise(kernels):
    _, points = _reckon(kernels, 5000, 0.0, 2, 0.001)
    assert points.drift["body_point_max"] < 1e-5
    assert points.drift["orientation_rad_max"] < 1e-5


def test_origin_steps_are_heuns_rule_written_out():
    """The reckoned origin's affine steps equal Heun's predictor and corrector on
    ȯ = ċ₁ + ω × (o − c₁), written out here sample by sample on random data, and the
    orientation is the product of the midpoint exponentials."""
    from gen.reconstruct.geometry import expm_so3
    from gen.reconstruct.reckon import _integrate

    rng = np.random.default_rng(7)
    K = 2000
    t = np.cumsum(rng.uniform(0.0005, 0.0015, K))
    c, omega, cdot = (rng.normal(size=(K, 3)) for _ in range(3))
    p0 = np.array([0.1, -0.2, 0.3])
    R, o = _integrate(t, c, omega, cdot, np.eye(3), p0)
    o_ref, R_ref = p0.copy(), np.eye(3)
    for i in range(K - 1):
        h = t[i + 1] - t[i]
        k1 = cdot[i] + np.cross(omega[i], o_ref - c[i])
        k2 = cdot[i + 1] + np.cross(omega[i + 1], o_ref + h * k1 - c[i + 1])
        o_ref = o_ref + 0.5 * h * (k1 + k2)
        R_ref = expm_so3(0.5 * h * (omega[i] + omega[i + 1])) @ R_ref
        if i % 499 == 0 or i == K - 2:
            assert np.allclose(o[i + 1], o_ref, rtol=0, atol=1e-13), i
            assert np.allclose(R[i + 1], R_ref, rtol=0, atol=1e-13), i


def _fibonacci(n):
    """n nearly equally spaced unit directions (the Fibonacci lattice), (n, 3)."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + math.sqrt(5)) * i
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _cap_coverage(points, cap_deg=72.0, near_deg=5.0, n=20000):
    """Coverage of the polar caps |v| > cap_deg of the body frame by the data: over the
    Fibonacci directions in the caps, the share within near_deg of a data point's direction
    and the largest angle to the nearest one (the radius of the largest empty spherical cap
    centred there), by a k-d tree on the unit directions (chord 2 sin(angle/2))."""
    from scipy.spatial import cKDTree

    grid = _fibonacci(n)
    grid = grid[np.abs(grid[:, 2]) > math.sin(math.radians(cap_deg))]
    chord, _ = cKDTree(points / np.linalg.norm(points, axis=1)[:, None]).query(grid)
    angle = np.degrees(2 * np.arcsin(chord / 2))
    return float(np.mean(angle < near_deg)), float(angle.max())


@pytest.fixture(scope="module")
def turned_x(tmp_path_factory):
    """The seed's object turned 90° about its body x axis (nhgen explore's run 2), generated."""
    from gen.reconstruct.rotate import axis_rotation, turned_kernels

    Q = axis_rotation("x", 90)
    shape = {"coefficients": [(l, s, f) for (l, s), f in TRUE.items()]}
    return Q, turned_kernels(shape, Q, "turned_x", tmp_path_factory.mktemp("turned"))


@pytest.mark.slow
def test_exploration_of_the_papers_object_one_percent_noise(kernels, turned_x):
    """Bicchi et al. (1995), Fig. 4's λ ordering on the paper's object (f_00 = 1, f_10 = 0.4, f_20 = 0.1),
    explored with σ = 0.003 = 1 % of its mean radius (≈ 0.3) in two grasps (the second turned
    90° about the body x axis, so the first chart's poles lie on its equator): 60 000 samples,
    30 s of rolling each.

    One grasp never reaches the caps |v| > 72° (the chart's poles push it back): the caps are
    then extrapolated. Two grasps cover them: the share of the caps' Fibonacci directions within
    5° of a data point and the largest empty cap centred in them, against the first grasp alone.
    N = 9, λ = 0.002: every coefficient within 0.01 of the truth and the RMS radial error over
    the whole sphere (a quadrature exact for the band-limited error) no larger than the noise;
    GCV's λ meets both too. λ = 0.05 over-rounds measurably: on uniform coverage it would shrink
    f_10 by 9 % and f_20 by 23 % (1/(1 + λ l(l+1))), an RMS error of 0.012; here both
    coefficients lose more than the 0.01 tolerance and the error is several times λ = 0.002's
    and above the noise."""
    from gen.reconstruct.explore import explore
    from gen.reconstruct.reckon import dead_reckon

    arrays, header = explore(kernels, 60000, 0.003, 1, dt=0.001, regrasps=[turned_x])
    points = dead_reckon(arrays, header)
    first = slice(*(header["runs"][0][key] for key in ("start", "stop")))
    one_share, one_gap = _cap_coverage(points.points[first])
    two_share, two_gap = _cap_coverage(points.points)
    assert one_share < 0.5 and one_gap > 15, (one_share, one_gap)
    assert two_share > 0.9 and two_gap < 10, (two_share, two_gap)
    sigma = 0.003
    results = {}
    for lam in ("gcv", 0.002, 0.05):
        F = fit(points.u, points.v, points.rho, 9, lam)
        coefficients = F.as_dict()
        worst = max(abs(f - TRUE.get(ls, 0.0)) for ls, f in coefficients.items())
        rms = _sphere_rms(lambda U, V: F.radius(U, V) - radius(TRUE, U, V))
        results[lam] = (worst, rms, coefficients)
    for lam in ("gcv", 0.002):
        assert results[lam][0] < 0.01 and results[lam][1] <= sigma, (lam, results[lam][:2])
    heavy = results[0.05][2]
    assert heavy[1, 0] < TRUE[1, 0] - 0.01 and heavy[2, 0] < TRUE[2, 0] - 0.01  # rounded towards the mean radius
    assert results[0.05][1] > max(3 * results[0.002][1], sigma)


@pytest.mark.parametrize("argv, message", [
    (["--name", "a\nobject: {surface: plane}"], "argument --name: expected a spec name"),
    (["--name", "_x"], "argument --name: expected a spec name"),
    (["--out", "my object.yaml"], "the spec name from --out my object.yaml"),
    (["--r", "-1"], "argument --r: expected a penalty exponent r >= 0"),
])
def test_reconstruct_refuses_names_that_are_no_identifier(tmp_path, argv, message):
    from conftest import run_cli

    data = tmp_path / "data.npz"
    data.write_bytes(b"not read: the name is checked first")
    result = run_cli("reconstruct", data, *argv, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and "Traceback" not in result.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["data.npz"]  # nothing written


def test_spec_text_refuses_a_name_that_would_change_the_yaml():
    from gen.reconstruct.spec import spec_text

    with pytest.raises(ValueError, match="expected a spec name"):
        spec_text("a\nfingers: []", None, "data.npz")
