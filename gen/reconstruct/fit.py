"""Regularised spherical-harmonic fit of a radius function (Bicchi et al. 1995, eq. (8)).

Minimises, with nhgen's orthonormal harmonics Y_ls (∫ Y_ls² dΩ = 1, the spec's normalisation),

    J(f) = (1/k) Σ_i (ρ_i − Σ_ls f_ls Y_ls(u_i, v_i))²  +  (λ/4π) Σ_ls [l(l+1)]^r f_ls²

over all (l, s) with l ≤ N (s ≠ 0 included; ``zonal=True`` keeps only s = 0, for an object
known to be a body of revolution about the body z axis — what the triangular planner needs).

Scaling (the paper's U_ls, hence its λ's scale, cannot be read): both terms are means over the
sphere. On data spread over the sphere the data term (1/k) Σ res² estimates (1/4π) ∫ res² dΩ,
and the penalty is λ (1/4π) ∫ ρ (−Δ)^r ρ dΩ = (λ/4π) Σ [l(l+1)]^r f_ls² (Y_ls are the
eigenfunctions of −Δ, eigenvalue l(l+1)). Equivalently J is the paper's formula exactly in
harmonics normalised to mean square 1 over the sphere (√(4π) Y_ls, the "4π-normalised"
convention of geodesy). So λ is dimensionless and does not depend on the basis normalisation,
and on uniformly covered data a degree-l coefficient is shrunk by the factor

    1 / (1 + λ [l(l+1)]^r)          (0.4 % for l = 1, 1.2 % for l = 2 at λ = 0.002, r = 1;
                                      9 % and 23 % at λ = 0.05).

Solve: k·J = ‖y − A f‖² + w² ‖D f‖² with w = √(kλ/4π) (:func:`penalty_weight`) and
D = diag([l(l+1)]^{r/2}), i.e. the stacked least-squares problem [A; w D] f ≈ [y; 0]. It is
reduced by a QR of [A | y] (Householder, folded in row blocks) to [R; w D] f ≈ [Qᵀy; 0],
M × M, and solved with ``np.linalg.lstsq`` (SVD) — never the normal equations
(AᵀA + w² D²)⁻¹Aᵀy, whose condition number is the square. Y_ls is nhgen's basis
(:mod:`gen.reconstruct.harmonics`). ``lam="gcv"`` chooses λ (in this scale) by generalised
cross-validation GCV(λ) = k ‖y − A f_λ‖² / (k − tr H_λ)², computed from the SVD of the
stacked (R; w D) after one QR of A.

Defaults: N = 9, λ = 0.002 (the paper's Fig. 4 values), r = 1 (not given there).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg.lapack import dtpqrt
from scipy.optimize import minimize_scalar

from .blas import one_thread
from .harmonics import design_matrix, indices

DEFAULT_DEGREE, DEFAULT_LAMBDA, DEFAULT_R = 9, 0.002, 1.0
RANK_TOL = 1e-9  # σ_min/σ_max of A below which a coefficient is "not determined by the data"
COVERAGE_BANDS, COVERAGE_SECTORS = 12, 24  # equal-area cells: bands in sin v × sectors in u
CHUNK = 20_000  # rows of the design matrix built at a time (20 000 × 100 doubles = 16 MB)
QR_BLOCK, QR_PANEL = 2_000, 32  # rows folded into the triangle per dtpqrt call; its reflector block size


class FitError(ValueError):
    """The data cannot determine the fit; the message names the problem."""


@dataclass
class Fit:
    degree: int
    lam: float
    r: float
    index: list
    coefficients: np.ndarray
    sigma: np.ndarray  # standard deviations of the coefficients
    rms_residual: float
    dof: float  # effective number of parameters, tr H
    k: int
    coverage: dict = field(default_factory=dict)
    gcv: dict | None = None
    zonal: bool = False  # only the s = 0 harmonics were fitted (index lists them)

    def as_dict(self) -> dict:
        return {(l, s): float(f) for (l, s), f in zip(self.index, self.coefficients)}

    def radius(self, u, v):
        shape = np.broadcast_shapes(np.shape(u), np.shape(v))
        u, v = np.broadcast_to(u, shape), np.broadcast_to(v, shape)
        A = design_matrix(u, v, self.degree)[:, _columns(self.degree, self.index)]
        return (A @ self.coefficients).reshape(shape)


def fitted_indices(degree: int, zonal: bool = False) -> list[tuple[int, int]]:
    """The (l, s) fitted: all of :func:`indices`, or only s = 0 when ``zonal``."""
    return [(l, s) for l, s in indices(degree) if not zonal or s == 0]


def _columns(degree: int, index) -> list[int]:
    """Positions of ``index`` among the columns of ``design_matrix(..., degree)``."""
    every = {ls: i for i, ls in enumerate(indices(degree))}
    return [every[ls] for ls in index]


def penalty_root(index, r: float) -> np.ndarray:
    """The diagonal of D = diag([l(l+1)]^{r/2}) for ``index``."""
    return np.array([(l * (l + 1.0)) ** (r / 2) for l, _ in index])


def penalty_weight(k: int, lam: float) -> float:
    """w = √(kλ/4π): k·J = ‖y − A f‖² + w²‖D f‖² for the objective J of this module (both
    terms means over the sphere; see the module docstring)."""
    return float(np.sqrt(k * lam / (4.0 * np.pi)))


def coverage(u, v) -> dict:
    """Which equal-area cells of the sphere hold data (bands of equal Δ sin v × sectors in u)."""
    band = np.clip(((np.sin(v) + 1) / 2 * COVERAGE_BANDS).astype(int), 0, COVERAGE_BANDS - 1)
    sector = np.clip(((np.mod(u + np.pi, 2 * np.pi)) / (2 * np.pi) * COVERAGE_SECTORS).astype(int),
                     0, COVERAGE_SECTORS - 1)
    hit = np.zeros((COVERAGE_BANDS, COVERAGE_SECTORS), bool)
    hit[band, sector] = True
    edges = np.degrees(np.arcsin(np.linspace(-1, 1, COVERAGE_BANDS + 1)))
    empty_bands = [f"v {edges[b]:+.0f}..{edges[b + 1]:+.0f} deg: {COVERAGE_SECTORS - hit[b].sum()}/{COVERAGE_SECTORS} cells empty"
                   for b in range(COVERAGE_BANDS) if not hit[b].all()]
    return {"fraction": float(hit.mean()), "cells": int(hit.size), "empty_cells": int((~hit).sum()),
            "v_range_deg": [float(np.degrees(np.min(v))), float(np.degrees(np.max(v)))],
            "untouched": empty_bands, "hit": hit}


def _check(u, v, rho, degree, count):
    u, v, rho = (np.asarray(a, dtype=float).ravel() for a in (u, v, rho))
    if not (u.shape == v.shape == rho.shape):
        raise FitError(f"u, v, rho must have the same length; got {u.size}, {v.size}, {rho.size}")
    for name, a in (("u", u), ("v", v), ("rho", rho)):
        bad = ~np.isfinite(a)
        if np.any(bad):
            raise FitError(f"point {int(np.argmax(bad))} has a non-finite {name} (NaN or inf)")
    if u.size < count:
        raise FitError(f"too few points: {u.size} for {count} coefficients (degree {degree}); "
                       f"need at least {count}, explore longer or lower --degree")
    if np.any(rho <= 0):
        raise FitError(f"point {int(np.argmax(rho <= 0))} has radius <= 0: the body frame's origin "
                       "must lie inside the object")
    return u, v, rho


def _undetermined(R, index) -> list:
    """Coefficients the data do not determine: the big entries of the numerical null space
    of the design matrix A (R of A's QR has A's singular values and right vectors)."""
    _, sv, Vt = np.linalg.svd(R, full_matrices=False)
    null = Vt[sv < RANK_TOL * sv[0]]
    if not len(null):
        return []
    weight = np.sqrt((null ** 2).sum(axis=0))
    return [f"f_{l}_{s}" for (l, s), w in zip(index, weight) if w > 0.3]


def _reduce(u, v, rho, degree, columns, chunk=CHUNK, block=QR_BLOCK):
    """``(R, z, rest)`` with A = QR (R upper triangular M × M), z = Qᵀy and rest = ‖y‖² − ‖z‖²,
    from the QR of [A | y] built ``chunk`` rows at a time: each ``block`` rows B are folded into
    the running (M+1) × (M+1) triangle T by the Householder QR of [T; B] that exploits T's
    triangle (LAPACK ``dtpqrt``, blocked reflectors). Memory O(chunk·M), never the k × M design
    matrix; Householder throughout, so as stable as one QR of the whole (only signs of R's rows
    may differ, and R, z carry the same ones)."""
    M = len(columns)
    T = np.zeros((M + 1, M + 1), order="F")
    nb = min(QR_PANEL, M + 1)
    for start in range(0, u.size, chunk):
        rows = slice(start, start + chunk)
        X = np.empty((len(rho[rows]), M + 1), order="F")  # dtpqrt works on column-major blocks
        A = design_matrix(u[rows], v[rows], degree)
        X[:, :M] = A if M == A.shape[1] else A[:, columns]  # all columns, in order, or the zonal ones
        X[:, M] = rho[rows]
        for first in range(0, len(X), block):
            B = np.asfortranarray(X[first:first + block])
            T, _, _, info = dtpqrt(0, nb, T, B, overwrite_a=1, overwrite_b=1)
            if info != 0:  # only an illegal argument can make it fail
                raise RuntimeError(f"LAPACK dtpqrt failed (info {info})")
    T = np.triu(T)
    return T[:M, :M], T[:M, M], float(T[M, M] ** 2)


def _solve(R, z, Dh, k, lam):
    """The minimiser of ‖z − R f‖² + w²‖D f‖², w = √(kλ/4π) (= of the stacked problem on A, y)."""
    S = np.vstack([R, penalty_weight(k, lam) * np.diag(Dh)]) if lam > 0 else R
    rhs = np.concatenate([z, np.zeros(len(Dh))]) if lam > 0 else z
    f, *_ = np.linalg.lstsq(S, rhs, rcond=None)
    return f, S


def _gcv(Q_y, R, yy, Dh, k):
    """GCV(λ) from one thin QR of A (A = QR): everything stays (M × M)."""
    def score(log_lam):
        lam = 10.0 ** log_lam
        S = np.vstack([R, penalty_weight(k, lam) * np.diag(Dh)])
        U, sv, Vt = np.linalg.svd(S, full_matrices=False)
        f = Vt.T @ ((U[:len(R)].T @ Q_y) / sv)
        trace = float((U[:len(R)] ** 2).sum())
        rss = float(np.sum((Q_y - R @ f) ** 2) + max(yy - Q_y @ Q_y, 0.0))
        return k * rss / (k - trace) ** 2
    grid = np.linspace(-9, 1, 41)
    values = [score(g) for g in grid]
    i = int(np.argmin(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = minimize_scalar(score, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3})
    return 10.0 ** best.x, {"lambda": 10.0 ** best.x, "score": float(best.fun),
                            "grid_log10_lambda": grid.tolist(), "grid_score": values}


def fit(u, v, rho, degree: int = DEFAULT_DEGREE, lam=DEFAULT_LAMBDA, r: float = DEFAULT_R,
        zonal: bool = False) -> Fit:
    """Fit ``ρ(u, v)`` (orthonormal nhgen harmonics, l ≤ degree; only s = 0 if ``zonal``);
    ``lam`` a number ≥ 0 or "gcv". Everything after one chunked QR of [A | y] works on the
    M × M triangle R (M coefficients), so k = 10⁶ points cost one pass over the data.

    The fit runs on one BLAS thread (:func:`.blas.one_thread`): its products and the QR folds
    of 2000-row blocks are too small for OpenBLAS's threads to pay (N = 9 with GCV, 10⁶ points:
    1.8 s on one thread against 3.3 s on two, and far worse when the other core is busy), and
    the rounding is then the same in this process as in a dask worker's (which has one)."""
    with one_thread():
        return _fit(u, v, rho, degree, lam, r, zonal)


def _fit(u, v, rho, degree, lam, r, zonal) -> Fit:
    index = fitted_indices(degree, zonal)
    u, v, rho = _check(u, v, rho, degree, len(index))
    k = u.size
    R, z, rest = _reduce(u, v, rho, degree, _columns(degree, index))
    missing = _undetermined(R, index)
    if missing:
        raise FitError("degenerate coverage: the data cannot determine " + ", ".join(missing[:12])
                       + (f" and {len(missing) - 12} more" if len(missing) > 12 else "")
                       + "; explore more of the sphere or lower --degree")
    Dh = penalty_root(index, r)
    gcv = None
    if lam == "gcv":
        lam, gcv = _gcv(z, R, float(z @ z) + rest, Dh, k)
    lam = float(lam)
    f, S = _solve(R, z, Dh, k, lam)
    rss = float(np.sum((z - R @ f) ** 2)) + rest  # ‖y − A f‖² = ‖z − R f‖² + ‖(I − QQᵀ) y‖²
    # covariance of the regularised estimate: H⁻¹ AᵀA H⁻¹ σ², H = SᵀS = AᵀA + w²D², via S's SVD
    _, sv, Vt = np.linalg.svd(S, full_matrices=False)
    Hinv_half = Vt.T / sv  # H⁻¹ = Hinv_half Hinv_halfᵀ
    RV = R @ Hinv_half  # AᵀA = RᵀR
    dof = float(np.sum(RV * RV))  # tr(A H⁻¹ Aᵀ)
    s2 = rss / max(k - dof, 1.0)
    B = Hinv_half @ (RV.T @ RV) @ Hinv_half.T
    sigma = np.sqrt(np.clip(np.diag(B) * s2, 0, None))
    return Fit(degree, lam, r, index, f, sigma, float(np.sqrt(rss / k)), dof, k, coverage(u, v), gcv, zonal)
