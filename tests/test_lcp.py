"""Lemke and projected Gauss–Seidel (gen.planners.lcp) on instances whose answers the tests know.

Well-posed random instances: a standard LCP with a strictly diagonally dominant M (positive
diagonal: a P-matrix, so exactly one solution), and friction problems with K = D + E,
symmetric, ρ = ‖D⁻¹E‖∞ and ρ (1 + max μ) < 1. For the latter the map
F_n ← max(0, −(EF + b)_n / D_n), F_t ← clip(−(EF + b)_t / D_t, ±μ F_n(new)) is a contraction
in the ∞-norm (Lipschitz constant ρ (1 + μ)), so the friction problem has exactly one
solution and two correct solvers must agree on it.
"""

import numpy as np
import pytest

from gen.planners.lcp import (APART, SLIP_NEG, SLIP_POS, STICK, friction_lcp, lemke, lcp_residual, pgs,
                              solve_contacts)


def _dominant(rng, n, rho, symmetric):
    """D + E with positive diagonal D and row sums of |E| ≤ rho · D (E with zero diagonal)."""
    D = rng.uniform(0.5, 2.0, n)
    E = rng.normal(size=(n, n))
    if symmetric:
        E = E + E.T
    np.fill_diagonal(E, 0.0)
    if symmetric:
        # scale symmetrically: E_ij ← E_ij sqrt(D_i D_j) s, so that row sums ≤ rho D_i for s small enough
        E = E * np.sqrt(np.outer(D, D))
        s = rho / max(1e-12, max((np.abs(E[i]).sum() / D[i]) for i in range(n)))
        E = E * s
    else:
        E = E * (rho * D / np.maximum(np.abs(E).sum(axis=1), 1e-12))[:, None]
    return np.diag(D) + E


def test_standard_lcp_lemke_and_pgs_agree_on_p_matrix_instances():
    rng = np.random.default_rng(2024)
    for trial in range(500):
        n = int(rng.integers(1, 8))
        M = _dominant(rng, n, rng.uniform(0.0, 0.9), symmetric=bool(trial % 2))
        q = rng.normal(size=n) * rng.uniform(0.1, 10)
        a, b = lemke(M, q), pgs(M, q)
        assert a.ok and b.ok, (a.reason, b.reason)
        assert lcp_residual(M, q, a.z) <= 1e-10
        assert lcp_residual(M, q, b.z) <= 1e-10
        assert np.max(np.abs(a.z - b.z)) <= 1e-8 * (1 + np.abs(a.z).max())


def _friction_residual_by_hand(K, b, mu, F):
    """Complementarity of the contact problem, written out: F_n ⊥ v_n, |F_t| ≤ μ F_n, and
    v_t = 0 inside the cone, F_t = −μ F_n sign(v_t) when sliding."""
    m = len(mu)
    v = K @ F + b
    Fn, Ft, vn, vt = F[:m], F[m:], v[:m], v[m:]
    r = [max(0, -Fn.min()), max(0, -vn.min()), np.abs(Fn * vn).max(), max(0, (np.abs(Ft) - mu * Fn).max())]
    slack = mu * Fn - np.abs(Ft)
    r.append(np.abs(slack * vt).max())                   # sliding only on the cone's edge
    r.append(max(0.0, (Ft * vt).max()))                  # friction opposes sliding
    return max(r)


def test_friction_lemke_and_pgs_agree_on_a_thousand_well_posed_instances():
    rng = np.random.default_rng(3)
    for _ in range(1000):
        m = int(rng.integers(1, 5))
        mu = rng.uniform(0.0, 1.0, m)
        rho = rng.uniform(0.0, 0.95) / (1 + mu.max())
        K = _dominant(rng, 2 * m, rho, symmetric=True)
        b = rng.normal(size=2 * m) * 3
        a = solve_contacts(K, b, mu, "lemke")
        g = solve_contacts(K, b, mu, "pgs")
        assert a.ok and g.ok, (a.reason, g.reason)
        for s in (a, g):
            assert _friction_residual_by_hand(K, b, mu, s.F) <= 1e-10
            assert s.residual <= 1e-10
        assert np.max(np.abs(a.F - g.F)) <= 1e-8 * (1 + np.abs(a.F).max())
        assert a.modes == g.modes


@pytest.mark.parametrize("b, mode, F", [
    ((-1.0, 0.0), STICK, (1.0, 0.0)),            # pressed, no tangential drive: F_t = 0 inside the cone
    ((-1.0, 0.3), STICK, (1.0, -0.3)),           # |F_t| = 0.3 < μ F_n = 0.5: held
    ((-1.0, 5.0), SLIP_POS, (1.0, -0.5)),        # v_t = 5 − 0.5 > 0: slides forward, friction −μ F_n
    ((-1.0, -5.0), SLIP_NEG, (1.0, 0.5)),
    ((1.0, 7.0), APART, (0.0, 0.0)),             # separating: no force
])
def test_single_contact_modes_in_closed_form(b, mode, F):
    K, mu = np.eye(2), np.array([0.5])
    for method in ("lemke", "pgs"):
        s = solve_contacts(K, np.array(b), mu, method).require()
        assert s.modes == (mode,)
        np.testing.assert_allclose(s.F, F, atol=1e-12)


def test_painleve_instance_is_reported_not_solved():
    """K_nn = 1, K_nt = 3, μ = 0.6: sliding makes the normal compliance 1 − 1.8 < 0. With
    b = (1, 10) both "apart" (F = 0) and a sliding contact F = (1.25, −0.75) solve the step
    (checked here by hand), so no answer is the answer."""
    K, b, mu = np.array([[1.0, 3.0], [3.0, 10.0]]), np.array([1.0, 10.0]), np.array([0.6])
    for F in (np.zeros(2), np.array([1.25, -0.75])):
        assert _friction_residual_by_hand(K, b, mu, F) <= 1e-12
    for method in ("lemke", "pgs"):
        s = solve_contacts(K, b, mu, method)
        assert s.status == "painleve" and not s.ok and s.F_n is None
        assert "Painlevé" in s.reason
        with pytest.raises(Exception, match="painleve"):
            s.require()


def test_infeasible_lcp_ends_on_the_ray():
    # w = −z − 1 ≥ 0 has no solution with z ≥ 0.
    r = lemke(np.array([[-1.0]]), np.array([-1.0]))
    assert r.status == "ray" and r.z is None
    # w1 = z2 − 1, w2 = −z1 − 1: the second row can never be satisfied.
    r = lemke(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([-1.0, -1.0]))
    assert r.status == "ray"


def test_pgs_reports_no_convergence():
    # z1 ≥ 2 z2 + 1 and z2 ≥ 2 z1 + 1 cannot both hold: no solution, and the sweeps grow (1, 3, 7, …)
    M = np.array([[1.0, -2.0], [-2.0, 1.0]])
    r = pgs(M, np.array([-1.0, -1.0]), max_sweeps=50)
    assert r.status == "no_convergence" and r.z is None
    assert lemke(M, np.array([-1.0, -1.0])).status == "ray"


def test_exact_pivoting_matches_floats_and_handles_degenerate_ties():
    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(1, 5))
        M = _dominant(rng, n, 0.7, symmetric=False)
        q = rng.normal(size=n)
        a, e = lemke(M, q), lemke(M, q, exact=True)
        assert a.ok and e.ok
        np.testing.assert_allclose(a.z, e.z, atol=1e-12)
    # Degenerate: every ratio ties at the first pivot and later ones; the lexicographic rule
    # still terminates with a solution (z = (1, 1, 1)/3 for M = I + 1 1ᵀ... checked by hand).
    M = np.eye(3) + np.ones((3, 3))
    q = -np.ones(3)
    for exact in (False, True):
        r = lemke(M, q, exact=exact)
        assert r.ok
        np.testing.assert_allclose(r.z, np.full(3, 0.25), atol=1e-14)  # (I + 11ᵀ) z = 1: z = 1/4


def test_friction_lcp_blocks():
    K = np.arange(16.0).reshape(4, 4)
    M, q = friction_lcp(K, np.arange(4.0), np.array([0.1, 0.2]))
    assert M.shape == (8, 8) and q.tolist() == [0, 1, 2, 3, -2, -3, 0, 0]
    np.testing.assert_array_equal(M[6:, :2], np.diag([0.1, 0.2]))
    np.testing.assert_array_equal(M[2:4, 6:], np.eye(2))


def test_contact_problem_in_rationals_matches_floats():
    rng = np.random.default_rng(5)
    for _ in range(20):
        m = int(rng.integers(1, 3))
        mu = rng.uniform(0.1, 0.8, m)
        K = _dominant(rng, 2 * m, 0.4 / (1 + mu.max()), symmetric=True)
        b = rng.normal(size=2 * m)
        a, e = solve_contacts(K, b, mu), solve_contacts(K, b, mu, exact=True)
        assert a.ok and e.ok and a.modes == e.modes
        np.testing.assert_allclose(e.F, a.F, atol=1e-12)
