"""Reconstruction fit time: `python bench/reconstruct.py [--quick]`.

k points on the object of Bicchi et al. (1995) (f_00 = 1, f_10 = 0.4, f_20 = 0.1, radius noise σ = 0.003), spread
over the sphere, fitted at N = 9 (100 coefficients), λ = 0.002, r = 1, in the same run by
(w = √(kλ/4π), D = diag([l(l+1)]^{r/2}): the fit's scaling, docs/theory.md §8):

- `gen.reconstruct.fit.fit`: the design matrix built in 20 000-row chunks, each folded into the
  running triangle of [A | y] by Householder QR (LAPACK dtpqrt), the 100 × 100 stacked
  [R; w D] solved by SVD, plus what `fit` does besides (the rank check, the covariance, the
  coverage) — the whole function a user calls;
- `fit_core`: only the stacked lstsq solve [A; w D] f ≈ [y; 0] on the whole design matrix
  (no checks, no covariance; what `fit` did before the chunked QR);
- the baseline: the plain normal-equations solve (AᵀA + w²D²) f = Aᵀy with `np.linalg.solve`
  (what a user would write first; its condition number is the square of the stacked one's).

The design matrix is built once for the two bare solves (its cost is printed apart, and as
`fit()` builds it, in chunks); `fit()` builds its own, so it is compared with design + normal
solve; the three solutions are compared (max |Δf|). "fit on BLAS threads": the same fit
without `fit()`'s pinning to one BLAS thread (as many threads as OpenBLAS starts here). Times are best of k repetitions; ratios
> 1 mean slower than the baseline.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from gen.reconstruct.fit import CHUNK, _fit, fit, penalty_root, penalty_weight  # noqa: E402
from gen.reconstruct.harmonics import design_matrix, indices, radius  # noqa: E402

TRUE = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1}
DEGREE, LAM, R = 9, 0.002, 1.0


def best(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - began)
    return min(times), out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="k = 1e4 and 1e5 only")
    args = parser.parse_args(argv)
    sizes = (10_000, 100_000) if args.quick else (10_000, 1_000_000)
    print(f"{'k':>9s} {'design A':>9s} {'in chunks':>9s} {'normal solve':>12s} {'lstsq solve':>11s} {'fit()':>8s} "
          f"{'lstsq/normal':>12s} {'fit()/(chunks+normal)':>21s} {'max |Δf|':>9s} {'fit on BLAS threads':>19s}   (seconds)")
    for k in sizes:
        rng = np.random.default_rng(k)
        u, v = rng.uniform(-np.pi, np.pi, k), np.arcsin(rng.uniform(-1, 1, k))
        rho = radius(TRUE, u, v) + rng.normal(0, 0.003, k)
        repeats = 3 if k <= 100_000 else 2
        t_design, A = best(lambda: design_matrix(u, v, DEGREE), repeats)
        t_chunks, _ = best(lambda: [design_matrix(u[i:i + CHUNK], v[i:i + CHUNK], DEGREE) for i in range(0, k, CHUNK)],
                           repeats)
        Dh = penalty_root(indices(DEGREE), R)
        w = penalty_weight(k, LAM)

        def core():
            S = np.vstack([A, w * np.diag(Dh)])
            return np.linalg.lstsq(S, np.concatenate([rho, np.zeros(len(Dh))]), rcond=None)[0]

        def normal():
            return np.linalg.solve(A.T @ A + w * w * np.diag(Dh ** 2), A.T @ rho)

        t_fit, F = best(lambda: fit(u, v, rho, DEGREE, LAM, R), repeats)
        # the same fit on the process's BLAS threads (what fit() did before it pinned one)
        t_threads, F_threads = best(lambda: _fit(u, v, rho, DEGREE, LAM, R, False), repeats)
        t_core, f_core = best(core, repeats)
        t_normal, f_normal = best(normal, repeats)
        diff = max(np.max(np.abs(F.coefficients - f_normal)), np.max(np.abs(f_core - f_normal)))
        print(f"{k:9d} {t_design:9.3f} {t_chunks:9.3f} {t_normal:12.4f} {t_core:11.3f} {t_fit:8.3f} "
              f"{t_core / t_normal:12.1f} {t_fit / (t_chunks + t_normal):21.1f} {diff:9.1e} {t_threads:19.3f}")
        assert np.max(np.abs(F_threads.coefficients - F.coefficients)) < 1e-12


if __name__ == "__main__":
    main()
