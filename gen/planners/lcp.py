"""Linear complementarity problems of frictional contact (Robotics 2010, chapter A, eqs. (44)–(52); numpy only).

Two layers:

* the standard LCP ``w = M z + q, z ≥ 0, w ≥ 0, zᵀw = 0`` (``M`` (n, n), ``q`` (n,)):
  :func:`lemke` (complementary pivoting with the covering vector ``d``, the tableau pivoted
  exactly — in floating point or, with ``exact=True``, in rationals — and the leaving
  variable chosen by the lexicographic minimum ratio, so no basis repeats) and :func:`pgs`
  (projected Gauss–Seidel, for matrices with a positive diagonal);
* the contact problem of one time step (:func:`solve_contacts`), ``v = K F + b`` with
  ``v = (v_n1…v_nm, v_t1…v_tm)`` (normal, then tangential relative velocities at the end of
  the step, eq. (49)), ``F = (F_n1…F_nm, F_t1…F_tm)`` and friction coefficients ``μ`` (m,):

      F_n ≥ 0, v_n ≥ 0, F_n v_n = 0                      (50)–(52)
      μ F_n − |F_t| ≥ 0, and v_t = 0 unless |F_t| = μ F_n, F_t v_t ≤ 0   (45), Coulomb.

  Lemke solves it as the LCP of ``z = (F_n, F⁺, F⁻, λ)`` with ``F_t = F⁺ − F⁻`` (the cone
  split into its two edges; ``λ`` the sliding speed, the slack of the cone)::

      w_n  =  K_nn F_n + K_nt (F⁺ − F⁻) + b_n          ⊥ F_n
      w⁺   =  K_tn F_n + K_tt (F⁺ − F⁻) + b_t + λ      ⊥ F⁺
      w⁻   = −K_tn F_n − K_tt (F⁺ − F⁻) − b_t + λ      ⊥ F⁻
      w_λ  =  μ F_n − F⁺ − F⁻                          ⊥ λ

  PGS sweeps the contacts: ``F_n ← max(0, F_n − v_n/K_nn)``, then
  ``F_t ← clip(F_t − v_t/K_tt, −μF_n, μF_n)``; its fixed points are the same solutions.

Every solver returns a result with a ``status`` (``"solved"`` or the reason it has no answer:
``"ray"`` — Lemke's secondary ray, no solution reachable; ``"max_pivots"``,
``"no_convergence"``, ``"painleve"``, ``"inaccurate"``, ``"bad_input"``) and ``reason`` in
words; a failed result carries no solution (``None``), never a wrong one.
:meth:`ContactSolution.require` raises :class:`LCPError` instead.

Painlevé-type instances: a contact whose normal compliance under sliding,
``K_nn − μ |K_nt|``, is not positive (the friction force of a sliding contact pulls it into
the surface as fast as the normal force pushes it out, or faster) lets the step problem have
several solutions, or none, for some b; both solvers refuse such an instance (``"painleve"``)
before solving rather than return one answer of several.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

STICK, SLIP_POS, SLIP_NEG, APART = "stick", "slip+", "slip-", "apart"
MODES = (STICK, SLIP_POS, SLIP_NEG, APART)
SOLVED = "solved"


class LCPError(RuntimeError):
    """A complementarity problem without an answer; ``status`` and ``reason`` say why."""

    def __init__(self, status: str, reason: str):
        super().__init__(f"{status}: {reason}")
        self.status, self.reason = status, reason


@dataclass(frozen=True)
class LCPResult:
    """``z``, ``w`` (n,) when ``status == "solved"`` (else None); ``pivots`` or sweeps done."""

    z: np.ndarray | None
    w: np.ndarray | None
    status: str
    reason: str
    iterations: int

    @property
    def ok(self) -> bool:
        return self.status == SOLVED


def lcp_residual(M, q, z) -> float:
    """``max(−min z, −min w, max |z_i w_i|)`` with ``w = M z + q``: 0 at a solution."""
    z = np.asarray(z, float)
    w = np.asarray(M, float) @ z + np.asarray(q, float)
    return float(max(0.0, -z.min(initial=0.0), -w.min(initial=0.0), np.abs(z * w).max(initial=0.0)))


# -- Lemke ---------------------------------------------------------------------------------

def _lexmin(rows: np.ndarray, tol) -> int:
    """Index of the lexicographically smallest row (entries within ``tol`` count as equal)."""
    if rows.dtype != object:  # floats: one vectorised pass settles it unless the first column ties
        first = rows[:, 0]
        least = first.min()
        ties = np.flatnonzero(first <= least + tol * (1 + abs(least)))
        if len(ties) == 1:
            return int(ties[0])
    candidates = np.arange(rows.shape[0])
    for k in range(rows.shape[1]):
        column = rows[candidates, k]
        least = min(column)
        keep = [i for i, v in zip(candidates, column) if v <= least + tol * (1 + abs(least))]
        candidates = np.array(keep)
        if len(candidates) == 1:
            break
    return int(candidates[0])


def lemke(M, q, d=None, *, exact: bool = False, max_pivots: int | None = None, tol: float = 1e-12,
          check_tol: float = 1e-9) -> LCPResult:
    """Lemke's complementary pivoting for ``w = M z + q`` (``M`` (n, n), ``q`` (n,)).

    ``d`` (n,) > 0: the covering vector (default ones). The tableau ``[I, −M, −d | q]`` is
    pivoted by Gauss–Jordan steps; the entering variable is the complement of the one that
    left, the leaving row the lexicographic minimum of ``(rhs_i, (B⁻¹)_i) / col_i`` over the
    rows with ``col_i > 0``, preferring the artificial variable ``z0`` when it ties (which
    ends the run). ``exact``: pivot in rationals (the floats' exact values; ``tol`` becomes 0).
    A column without a positive entry is the secondary ray: ``status "ray"``. A float
    solution whose residual exceeds ``check_tol`` (scaled by ``1 + max|q|``) is reported
    ``"inaccurate"``.
    """
    M = np.asarray(M, float)
    q = np.asarray(q, float)
    n = q.shape[0]
    if M.shape != (n, n) or not (np.isfinite(M).all() and np.isfinite(q).all()):
        return LCPResult(None, None, "bad_input", f"M must be finite ({n}, {n}) and q finite ({n},); "
                         f"got M {M.shape}", 0)
    d = np.ones(n) if d is None else np.asarray(d, float)
    if d.shape != (n,) or not (d > 0).all():
        return LCPResult(None, None, "bad_input", "the covering vector d must be positive, shape (n,)", 0)
    if n == 0 or (q >= 0).all():
        return LCPResult(np.zeros(n), q.copy(), SOLVED, "q ≥ 0: z = 0", 0)
    max_pivots = max_pivots or 50 * (n + 1) ** 2
    if exact:
        tol = 0
        to = np.vectorize(Fraction, otypes=[object])
        T = np.concatenate([to(np.eye(n)), to(-M), to(-d)[:, None], to(q)[:, None]], axis=1)
    else:
        T = np.concatenate([np.eye(n), -M, -d[:, None], q[:, None]], axis=1)
    rhs, z0 = 2 * n + 1, 2 * n
    basis = list(range(n))  # variable index in basis per row: w_i = i, z_i = n + i, z0 = 2n

    def pivot(r, c):
        T[r] = T[r] / T[r, c]
        factors = T[:, c].copy()
        factors[r] = 0
        T[:] = T - np.outer(factors, T[r])  # Gauss–Jordan: eliminate column c from every other row
        left = basis[r]
        basis[r] = c
        return left

    # First pivot: z0 enters at the row of the lexicographically least (q_i, e_i) / d_i.
    scaled = np.concatenate([T[:, rhs:rhs + 1], T[:, :n]], axis=1) / (d if not exact else to(d))[:, None]
    r = _lexmin(scaled, tol)
    left = pivot(r, z0)
    for count in range(1, max_pivots + 1):
        entering = left + n if left < n else left - n  # the complement of the variable that left
        column = T[:, entering]
        rows = [i for i in range(n) if column[i] > tol]
        if not rows:
            return LCPResult(None, None, "ray", f"secondary ray after {count} pivots: column of "
                             f"{_name(entering, n)} has no positive entry (no solution reachable; the "
                             "LCP may be infeasible, e.g. a Painlevé-type contact problem)", count)
        ratios = np.concatenate([T[rows, rhs:rhs + 1], T[rows, :n]], axis=1) / column[rows][:, None]
        first = ratios[:, 0]
        least = min(first)
        z0_rows = [k for k, i in enumerate(rows) if basis[i] == z0 and first[k] <= least + tol * (1 + abs(least))]
        k = z0_rows[0] if z0_rows else _lexmin(ratios, tol)
        left = pivot(rows[k], entering)
        if left == z0:
            z = np.zeros(n)
            for i, var in enumerate(basis):
                if n <= var < 2 * n:
                    z[var - n] = float(T[i, rhs])
            z = np.maximum(z, 0.0)  # entries of -1e-17: rounding of a basic variable at zero
            w = M @ z + q
            residual = lcp_residual(M, q, z)
            if residual > check_tol * (1 + np.abs(q).max()):
                return LCPResult(None, None, "inaccurate", f"complementarity residual {residual:.3g} after "
                                 f"{count + 1} pivots (ill-conditioned M?)", count + 1)
            return LCPResult(z, w, SOLVED, f"{count + 1} pivots", count + 1)
    return LCPResult(None, None, "max_pivots", f"no solution after {max_pivots} pivots", max_pivots)


def _name(var: int, n: int) -> str:
    return f"w{var + 1}" if var < n else (f"z{var - n + 1}" if var < 2 * n else "z0")


# -- projected Gauss–Seidel -------------------------------------------------------------------

def pgs(M, q, *, tol: float = 1e-13, max_sweeps: int = 10_000, z0=None) -> LCPResult:
    """Projected Gauss–Seidel for ``w = M z + q``: ``z_i ← max(0, z_i − w_i / M_ii)`` per row.

    Converges for symmetric positive definite ``M`` and for strictly diagonally dominant ones
    (positive diagonal); ``"no_convergence"`` after ``max_sweeps`` sweeps whose last change
    exceeded ``tol (1 + max|z|)``.
    """
    M = np.asarray(M, float)
    q = np.asarray(q, float)
    n = q.shape[0]
    diag = np.diag(M)
    if (diag <= 0).any():
        return LCPResult(None, None, "bad_input", "projected Gauss–Seidel needs a positive diagonal of M", 0)
    z = np.zeros(n) if z0 is None else np.maximum(np.asarray(z0, float), 0.0)
    for sweep in range(1, max_sweeps + 1):
        change = 0.0
        for i in range(n):
            new = max(0.0, z[i] - (M[i] @ z + q[i]) / diag[i])
            change = max(change, abs(new - z[i]))
            z[i] = new
        if change <= tol * (1 + np.abs(z).max()):
            return LCPResult(z, M @ z + q, SOLVED, f"{sweep} sweeps", sweep)
    return LCPResult(None, None, "no_convergence", f"no convergence in {max_sweeps} sweeps "
                     f"(last change {change:.3g})", max_sweeps)


# -- the contact problem of a time step --------------------------------------------------------

@dataclass(frozen=True)
class ContactSolution:
    """One step's contact forces and velocities (m contacts), or the reason there are none.

    ``F_n``, ``F_t``, ``v_n``, ``v_t`` (m,) and ``modes`` (m strings of :data:`MODES`) when
    ``status == "solved"`` (else None); ``residual``: the complementarity residual of the
    friction LCP (:func:`friction_lcp`) at the answer; ``iterations``: pivots or sweeps.
    """

    F_n: np.ndarray | None
    F_t: np.ndarray | None
    v_n: np.ndarray | None
    v_t: np.ndarray | None
    modes: tuple | None
    status: str
    reason: str
    iterations: int
    residual: float
    method: str

    @property
    def ok(self) -> bool:
        return self.status == SOLVED

    @property
    def F(self) -> np.ndarray:
        return np.concatenate([self.F_n, self.F_t])

    def require(self) -> "ContactSolution":
        if not self.ok:
            raise LCPError(self.status, self.reason)
        return self


def friction_lcp(K, b, mu):
    """``(M, q)`` of the friction LCP in ``z = (F_n, F⁺, F⁻, λ)`` (4m,), from ``K`` (2m, 2m),
    ``b`` (2m,), ``μ`` (m,) (module docstring)."""
    K = np.asarray(K, float)
    b = np.asarray(b, float)
    m = len(mu)
    M = np.zeros((4 * m, 4 * m))
    M[:2 * m, :2 * m] = K                    # rows (n, +), columns (F_n, F⁺)
    M[:2 * m, 2 * m:3 * m] = -K[:, m:]       # columns F⁻
    M[2 * m:3 * m, :3 * m] = -M[m:2 * m, :3 * m]
    E = np.eye(m)
    M[m:3 * m, 3 * m:] = np.vstack([E, E])   # + λ in the rows of F⁺ and F⁻
    M[3 * m:, :m] = np.diag(mu)
    M[3 * m:, m:2 * m] = M[3 * m:, 2 * m:3 * m] = -E
    q = np.concatenate([b[:m], b[m:], -b[m:], np.zeros(m)])
    return M, q


def friction_residual(K, b, mu, F, lcp=None) -> float:
    """The friction LCP's residual at ``F = (F_n, F_t)``, with ``F⁺ = max(F_t, 0)``,
    ``F⁻ = max(−F_t, 0)``, ``λ = |v_t|``; ``lcp``: its ``(M, q)`` if already built."""
    m = len(mu)
    F = np.asarray(F, float)
    v = np.asarray(K, float) @ F + np.asarray(b, float)
    Ft = F[m:]
    z = np.concatenate([F[:m], np.maximum(Ft, 0), np.maximum(-Ft, 0), np.abs(v[m:])])
    M, q = friction_lcp(K, b, mu) if lcp is None else lcp
    return lcp_residual(M, q, z)


def painleve_contacts(K, mu) -> list[int]:
    """Contacts ``i`` with ``K_nn,ii − μ_i |K_nt,ii| ≤ 0`` (module docstring: Painlevé-type)."""
    K = np.asarray(K, float)
    m = len(mu)
    return [i for i in range(m) if K[i, i] - mu[i] * abs(K[i, m + i]) <= 0]


def contact_modes(F_n, v_n, v_t, *, force_tol=1e-9, speed_tol=1e-9):
    """Eq. (44): per contact ``apart`` (``F_n ≤ force_tol``), else ``slip+``/``slip−`` by the
    sign of ``v_t`` beyond ``speed_tol``, else ``stick``."""
    modes = []
    for fn, vt in zip(F_n, v_t):
        if fn <= force_tol:
            modes.append(APART)
        elif vt > speed_tol:
            modes.append(SLIP_POS)
        elif vt < -speed_tol:
            modes.append(SLIP_NEG)
        else:
            modes.append(STICK)
    return tuple(modes)


def _failed(status, reason, iterations, method) -> ContactSolution:
    return ContactSolution(None, None, None, None, None, status, reason, iterations, float("nan"), method)


def solve_contacts(K, b, mu, method: str = "lemke", *, check_tol: float = 1e-9, **options) -> ContactSolution:
    """Solve one step's contact problem ``v = K F + b`` (module docstring) with ``method``
    ``"lemke"`` or ``"pgs"``; ``options`` go to the solver (``exact``, ``max_pivots`` /
    ``tol``, ``max_sweeps``). Shapes: ``K`` (2m, 2m), ``b`` (2m,), ``mu`` (m,) ≥ 0."""
    K = np.asarray(K, float)
    b = np.asarray(b, float)
    mu = np.asarray(mu, float).reshape(-1)
    m = mu.shape[0]
    if K.shape != (2 * m, 2 * m) or b.shape != (2 * m,):
        return _failed("bad_input", f"K must be ({2 * m}, {2 * m}) and b ({2 * m},) for {m} contacts; got "
                       f"{K.shape} and {b.shape}", 0, method)
    if not (np.isfinite(K).all() and np.isfinite(b).all() and np.isfinite(mu).all()) or (mu < 0).any():
        return _failed("bad_input", "K, b and mu must be finite, mu ≥ 0", 0, method)
    if m == 0:
        return ContactSolution(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), (), SOLVED, "no contacts",
                               0, 0.0, method)
    bad = painleve_contacts(K, mu)
    if bad:
        i = bad[0]
        return _failed("painleve", f"contact {i + 1}: K_nn − μ|K_nt| = {K[i, i]:.6g} − {mu[i]:g}·"
                       f"{abs(K[i, m + i]):.6g} ≤ 0, so the step problem can have several solutions or none "
                       "(Painlevé-type)", 0, method)
    lcp = None
    if method == "lemke":
        lcp = M, q = friction_lcp(K, b, mu)
        result = lemke(M, q, check_tol=check_tol, **options)
        if not result.ok:
            return _failed(result.status, result.reason, result.iterations, method)
        F = np.concatenate([result.z[:m], result.z[m:2 * m] - result.z[2 * m:3 * m]])
        iterations = result.iterations
    elif method == "pgs":
        F, status, reason, iterations = _friction_pgs(K, b, mu, **options)
        if status != SOLVED:
            return _failed(status, reason, iterations, method)
    else:
        raise ValueError(f"method must be 'lemke' or 'pgs', got {method!r}")
    v = K @ F + b
    residual = friction_residual(K, b, mu, F, lcp)
    if residual > check_tol * (1 + np.abs(b).max()):
        return _failed("inaccurate", f"friction LCP residual {residual:.3g}", iterations, method)
    scale = 1 + np.abs(b).max()
    modes = contact_modes(F[:m], v[:m], v[m:], force_tol=1e-9 * (1 + np.abs(F).max()), speed_tol=1e-9 * scale)
    return ContactSolution(F[:m], F[m:], v[:m], v[m:], modes, SOLVED, f"{iterations} "
                           + ("pivots" if method == "lemke" else "sweeps"), iterations, residual, method)


def _friction_pgs(K, b, mu, *, tol: float = 1e-14, max_sweeps: int = 20_000, F0=None):
    """Projected Gauss–Seidel on the contact problem: ``(F, status, reason, sweeps)``."""
    m = len(mu)
    diag = np.diag(K)
    if (diag[:m] <= 0).any() or (diag[m:][mu > 0] <= 0).any():
        return None, "bad_input", "projected Gauss–Seidel needs positive diagonal entries of K", 0
    F = np.zeros(2 * m) if F0 is None else np.array(F0, float)
    change = np.inf
    for sweep in range(1, max_sweeps + 1):
        change = 0.0
        for i in range(m):
            new = max(0.0, F[i] - (K[i] @ F + b[i]) / diag[i])
            change = max(change, abs(new - F[i]))
            F[i] = new
            j = m + i
            if mu[i] > 0:
                bound = mu[i] * F[i]
                new = min(bound, max(-bound, F[j] - (K[j] @ F + b[j]) / diag[j]))
            else:
                new = 0.0
            change = max(change, abs(new - F[j]))
            F[j] = new
        if change <= tol * (1 + np.abs(F).max()):
            return F, SOLVED, "", sweep
    return None, "no_convergence", f"no convergence in {max_sweeps} sweeps (last change {change:.3g})", max_sweeps
