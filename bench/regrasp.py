"""Regrasp feasibility checks per second: `python bench/regrasp.py [--quick]`.

The regrasp3 module of tests/test_regrasp.py (planar 3-R arm, default RegraspTask: the
example's) is built, rendered (numpy + casadi) into a temporary folder and loaded. N samples
σ are drawn uniformly in the test's box Σ (the example's); a *check* is one σ evaluated on T
uniform λ points in [0, 1] (all constraints — 80 since the physical ones and the stop phase
— of the three phases) and decided by ``max Ψ ≤ 0`` (NaN = infeasible).

- (a) numpy batched: the generated ``psi`` kernel with σ (B, 1, k) against λ (1, T, 1), in
  blocks of ``--block`` samples (bounds the (B, T, 43) temporaries, as skip.CHUNK does);
- (b) CasADi baseline: a Python loop over the samples, one call per sample of
  ``psi.map(T)`` (serial map: all T points in one call; σ and p broadcast), plus the
  DM → numpy conversion and the max; (b') the same point by point (T calls per sample, on
  the first 20 samples only) is printed for reference, not used in the ratio;
- (c) SKIP's ``adaptive_check`` (Algorithm 2, eps_p = 1e-3) on the same samples with the
  heuristic S_max (``smax="grid"``: 1.5 × ``dpsi_dlam``'s maximum on 257 λ): total and
  stepping only (S_max precomputed); (c2) the same with the certified S_max
  (``smax="certified"``: interval arithmetic on ``dpsi_dlam``, 256 λ pieces): total and
  stepping only; and how tight each bound is: its ratio to the largest |∂Ψ/∂λ| on 20 000 λ.

With ``--compiled`` (issue 16, point 9) also, on one thread:

- (d) the compiled C backend (``--backend c``, built with the system compiler): its batched
  ``psi`` called as (a), ``threads=1`` (σ (B, 1, k) against λ (1, T, 1): the nested entry,
  which evaluates what depends on σ and p only once per sample), in blocks of ``--c-block``
  samples (default 25: a call's (25, T, 80) result, 4 MB, stays in the caches; at (a)'s 250
  it is 41 MB of fresh pages to fault in and write to memory, which at ~0.2 µs a point of
  kernel time is a fifth of a check's time); (d250) the same at (a)'s block; and SKIP's
  ``adaptive_check`` on it (d'); (d-flat) for reference, the same kernel's flat entry on σ
  and λ given per point ((B, T, k) and (B, T, 1), prepared before timing): every point
  evaluates everything;
- (e) CasADi's *compiled* Ψ: ``compile_c`` (CasADi's C code generator, ``cc -O3``) of ``psi``,
  ``.map(T)``, called once per sample through ``Function.buffer()`` (no DM conversion; σ
  rebound per sample) — the strongest per-sample CasADi baseline.

(a), (b), (d) and (e) are checked to agree (max |diff| < 1e-9 on all N × T × 43 values, NaN
in the same places) before anything is timed. Times are best of k.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

import casadi as ca  # noqa: E402

from gen.dynamics import Link, planar_arm  # noqa: E402
from gen.emit import render_files, render_module, write_tree_atomic  # noqa: E402
from gen.planners.skip import adaptive_check, certified_slope_bound, slope_bound  # noqa: E402
from gen.regrasp import RegraspTask, regrasp_module, regrasp_motion  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402

# the arm, task and box Σ of tests/test_regrasp.py
LINKS = [Link(0.40, 2.0, 0.20, 0.030, 0.05), Link(0.35, 1.5, 0.17, 0.020, 0.05),
         Link(0.15, 0.5, 0.07, 0.002, 0.02)]
LOWER = np.array([-1.0, 0.3, -1.2, 0.3, -2.0, -3.0, -3.0, -3.0, -3.0, -3.0, -3.0, 0.4, 0.25, 0.2])
UPPER = np.array([0.5, 2.2, 0.5, 2.2, 2.0, 3.0, 1.0, 3.0, 3.0, 3.0, 3.0, 1.0, 0.5, 0.5])
EPS_P = 1e-3


CLOCK = time.perf_counter  # --clock cpu: time.thread_time


def best_of(fn, repeats):
    best, result = float("inf"), None
    for _ in range(repeats):
        began = CLOCK()
        result = fn()
        best = min(best, CLOCK() - began)
    return best, result


def build(root: Path, compiled=False):
    began = time.perf_counter()
    module = regrasp_module("regrasp3", regrasp_motion(planar_arm(LINKS), RegraspTask()))
    files = {"numpy_kernels.py": render_module(module, "numpy"),
             "casadi_kernels.py": render_module(module, "casadi")}
    if compiled:
        files.update(render_files(module, "c"))
    write_tree_atomic(root / "regrasp3", files)
    k, kc = load_kernels(root / "regrasp3"), load_kernels(root / "regrasp3", "casadi")
    return k, kc, time.perf_counter() - began


class OneThread:
    """The compiled module with every kernel on one thread (``threads=1``)."""

    def __init__(self, module):
        self.module = module
        self.psi = lambda lam, sigma, p=None: module.psi(lam, sigma, p, threads=1)
        self.dpsi_dlam = lambda lam, sigma, p=None: module.dpsi_dlam(lam, sigma, p, threads=1)
        self.CONSTRAINTS = module.CONSTRAINTS


def casadi_buffer_checks(f_map_ext, sigma, lam_row, p, values=False):
    """Per sample, one call of the compiled, mapped Ψ through ``Function.buffer()``: the
    (43, T) column-major result is a (T, 43) C-order array; σ is rebound per sample."""
    buf, evaluate = f_map_ext.buffer()
    lam_c = np.ascontiguousarray(lam_row, dtype=float)
    p_c = np.ascontiguousarray(p, dtype=float)
    out = np.empty((lam_row.size, f_map_ext.size1_out(0)))
    buf.set_arg(0, memoryview(lam_c))
    buf.set_arg(2, memoryview(p_c))
    buf.set_res(0, memoryview(out))
    rows = np.ascontiguousarray(sigma, dtype=float)
    ok = np.empty(len(sigma), dtype=bool)
    kept = np.empty((len(sigma),) + out.shape) if values else None
    with np.errstate(invalid="ignore"):
        for i in range(len(rows)):
            buf.set_arg(1, memoryview(rows[i]))
            evaluate()
            ok[i] = np.all(out <= 0.0)
            if values:
                kept[i] = out
    return kept if values else ok


def _flat_timed(k, blocks, p, n):
    """As numpy_checks, on blocks with σ and λ given per point (flat_blocks, prepared before timing)."""
    ok = np.empty(n, dtype=bool)
    for s, lam_b, sigma_b in blocks:
        v = k.psi(lam_b, sigma_b, p)
        with np.errstate(invalid="ignore"):
            ok[s:s + len(sigma_b)] = np.all(v <= 0.0, axis=(1, 2))
    return ok


def numpy_values(k, sigma, lam, p, block):
    """Ψ (N, T, n_c) from the batched kernel."""
    out = np.empty((len(sigma), lam.size, len(k.CONSTRAINTS)))
    for s in range(0, len(sigma), block):
        out[s:s + block] = k.psi(lam[None, :, None], sigma[s:s + block, None, :], p)
    return out


def flat_blocks(sigma, lam, block):
    """(start, λ (b, T, 1), σ (b, T, k)) per block of samples, contiguous."""
    out = []
    for s in range(0, len(sigma), block):
        b = len(sigma[s:s + block])
        out.append((s, np.ascontiguousarray(np.broadcast_to(lam[None, :, None], (b, lam.size, 1))),
                    np.ascontiguousarray(np.broadcast_to(sigma[s:s + block, None, :], (b, lam.size, sigma.shape[1])))))
    return out


def numpy_checks(k, sigma, lam, p, block):
    """(N,) bool: max over T points and constraints ≤ 0, NaN infeasible."""
    ok = np.empty(len(sigma), dtype=bool)
    for s in range(0, len(sigma), block):
        v = k.psi(lam[None, :, None], sigma[s:s + block, None, :], p)
        with np.errstate(invalid="ignore"):
            ok[s:s + block] = np.all(v <= 0.0, axis=(1, 2))  # NaN <= 0 is False
    return ok


def casadi_values(f_map, sigma, lam_row, p):
    """Ψ (N, T, n_c), one mapped call per sample."""
    return np.stack([np.asarray(f_map(lam_row, s, p)).T for s in sigma])


def casadi_checks(f_map, sigma, lam_row, p):
    ok = np.empty(len(sigma), dtype=bool)
    with np.errstate(invalid="ignore"):
        for i, s in enumerate(sigma):
            ok[i] = np.all(np.asarray(f_map(lam_row, s, p)) <= 0.0)
    return ok


def casadi_point_checks(f, sigma, lam, p):
    """Point by point: T CasADi calls per sample (slower form, for reference only)."""
    ok = np.empty(len(sigma), dtype=bool)
    with np.errstate(invalid="ignore"):
        for i, s in enumerate(sigma):
            ok[i] = all(np.all(np.asarray(f(l, s, p)) <= 0.0) for l in lam)
    return ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 200, best of 2")
    ap.add_argument("-n", type=int, default=None, help="samples N [1000; quick 200]")
    ap.add_argument("-t", type=int, default=257, help="uniform λ points T [257]")
    ap.add_argument("--block", type=int, default=250, help="samples per numpy kernel call [250]")
    ap.add_argument("--c-block", type=int, default=25,
                    help="samples per compiled-kernel call in (d) [25: its (25, T, n_c) result stays in cache]")
    ap.add_argument("--repeats", type=int, default=None, help="best of k [5; quick 2]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--compiled", action="store_true",
                    help="also (d) the compiled C backend and (e) CasADi's compiled psi through buffer()")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall time, or this thread's CPU time (every row runs on this one thread, "
                         "so on a loaded machine cpu is the steadier measure) [wall]")
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.thread_time if args.clock == "cpu" else time.perf_counter
    N = args.n or (200 if args.quick else 1000)
    T = args.t
    reps = args.repeats or (2 if args.quick else 5)

    load_start = os.getloadavg()
    scratch = tempfile.TemporaryDirectory()  # removed at the end: CasADi's compiled psi lives in it
    tmp = scratch.name
    k, kc, t_build = build(Path(tmp), args.compiled)
    if args.compiled:
        began = time.perf_counter()
        k_c = load_kernels(Path(tmp) / "regrasp3", "c")
        k_c.build()
        k1 = OneThread(k_c)
        f_ext = kc.compile_c(Path(tmp) / "casadi_c", names=("psi",))["psi"]
        f_ext_map = f_ext.map("psi_map", "serial", T, [1, 2], [])  # σ and p shared by the T points
        t_compile = time.perf_counter() - began
    p = np.array([k.PARAMS[name] for name in k.PARAMS])
    sigma = np.random.default_rng(args.seed).uniform(LOWER, UPPER, (N, LOWER.size))
    lam = np.linspace(0.0, 1.0, T)
    lam_row = lam[None, :]
    f_map = kc.psi.map(T)  # serial map: one call evaluates all T points
    n_c = len(k.CONSTRAINTS)
    print(f"regrasp3: {n_c} constraints, k = {LOWER.size}; N = {N} samples x T = {T} points; "
          f"build+render+load {t_build:.1f} s; numpy block {args.block}, compiled block {args.c_block if args.compiled else '-'}; best of {reps}, {args.clock} clock")

    # ---- validation (a) vs (b), before any timing
    a = numpy_values(k, sigma, lam, p, args.block)
    b = casadi_values(f_map, sigma, lam_row, p)
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    if not np.array_equal(nan_a, nan_b):
        raise SystemExit(f"NaN pattern differs: {int((nan_a != nan_b).sum())} values")
    both = ~nan_a
    diff = float(np.max(np.abs(a[both] - b[both]))) if both.any() else 0.0
    rel = float(np.max(np.abs(a[both] - b[both]) / np.maximum(1.0, np.abs(a[both])))) if both.any() else 0.0
    print(f"validation: max |numpy - casadi| = {diff:.2e} (relative {rel:.2e}) over {both.sum()} values, "
          f"{nan_a.sum()} NaN in both")
    if not diff < 1e-9:
        raise SystemExit(f"numpy and casadi disagree: max |diff| = {diff:.3e} >= 1e-9")
    if args.compiled:
        for name, other in (("compiled C backend", numpy_values(k1, sigma, lam, p, args.block)),
                            ("CasADi compiled psi via buffer()",
                             casadi_buffer_checks(f_ext_map, sigma, lam_row, p, values=True))):
            if not np.array_equal(nan_a, np.isnan(other)):
                raise SystemExit(f"{name}: NaN pattern differs from numpy")
            d = float(np.max(np.abs(a[both] - other[both]))) if both.any() else 0.0
            print(f"validation: max |numpy - {name}| = {d:.2e}; C library and CasADi build {t_compile:.1f} s")
            if not d < 1e-9:
                raise SystemExit(f"numpy and {name} disagree: max |diff| = {d:.3e} >= 1e-9")
    with np.errstate(invalid="ignore"):
        dense_ok = np.all(a <= 0.0, axis=(1, 2))
    del a, b

    # ---- timing
    t_np, ok_np = best_of(lambda: numpy_checks(k, sigma, lam, p, args.block), reps)
    t_ca, ok_ca = best_of(lambda: casadi_checks(f_map, sigma, lam_row, p), max(1, min(reps, 3)))
    assert np.array_equal(ok_np, dense_ok) and np.array_equal(ok_ca, dense_ok)
    t_skip, check = best_of(lambda: adaptive_check(k, sigma, p, EPS_P, smax="grid"), max(1, min(reps, 3)))
    s_max = slope_bound(k, sigma, p)
    t_step, check2 = best_of(lambda: adaptive_check(k, sigma, p, EPS_P, s_max=s_max), max(1, min(reps, 3)))
    assert np.array_equal(check.feasible, check2.feasible)
    t_cert, check_cert = best_of(lambda: adaptive_check(k, sigma, p, EPS_P, smax="certified"), max(1, min(reps, 3)))
    bounds = certified_slope_bound(k, sigma, p)
    t_cstep, check_cert2 = best_of(lambda: adaptive_check(k, sigma, p, EPS_P, s_max=bounds), max(1, min(reps, 3)))
    assert np.array_equal(check_cert.feasible, check_cert2.feasible)
    # tightness: each bound against the largest slope on 20 000 λ (first 100 samples)
    n_t = min(N, 100)
    dense_slopes = np.array([np.abs(k.dpsi_dlam(np.linspace(0, 1, 20_000)[:, None], s, p)).max() for s in sigma[:n_t]])
    fin = np.isfinite(dense_slopes)
    tight_grid = np.median(s_max[:n_t][fin] / dense_slopes[fin])
    tight_cert = np.median(bounds[:n_t].max(axis=1)[fin] / dense_slopes[fin])
    n_pt = min(N, 20)
    t_pt, ok_pt = best_of(lambda: casadi_point_checks(kc.psi, sigma[:n_pt], lam, p), 1)
    assert np.array_equal(ok_pt, dense_ok[:n_pt])

    rows = [("(a) numpy batched psi, N x T", t_np, f"{ok_np.sum()} feasible"),
            ("(b) casadi psi.map(T), loop over N", t_ca, f"{ok_ca.sum()} feasible"),
            ("(c) SKIP adaptive_check (with S_max)", t_skip,
             f"{check.feasible.sum()} feasible, {check.evaluations} psi pts, mean {check.steps.mean():.0f} steps"),
            ("(c') adaptive_check, S_max given", t_step, "stepping only"),
            ("(c2) adaptive_check, certified S_max", t_cert,
             f"{check_cert.feasible.sum()} feasible, {check_cert.evaluations} psi pts, "
             f"mean {check_cert.steps.mean():.0f} steps"),
            ("(c2') certified, bounds given", t_cstep, "stepping only"),
            ("(b') casadi point by point (reference)", t_pt * N / n_pt, f"first {n_pt} samples, scaled to N")]
    if args.compiled:
        t_c, ok_c = best_of(lambda: numpy_checks(k1, sigma, lam, p, args.c_block), reps)
        t_c250, ok_c250 = best_of(lambda: numpy_checks(k1, sigma, lam, p, args.block), reps)
        blocks = flat_blocks(sigma, lam, args.c_block)
        t_flat, ok_flat = best_of(lambda: _flat_timed(k1, blocks, p, len(sigma)), reps)
        t_buf, ok_buf = best_of(lambda: casadi_buffer_checks(f_ext_map, sigma, lam_row, p), max(1, min(reps, 3)))
        t_cskip, check_c = best_of(lambda: adaptive_check(k1, sigma, p, EPS_P, smax="grid"), max(1, min(reps, 3)))
        assert (np.array_equal(ok_c, dense_ok) and np.array_equal(ok_c250, dense_ok)
                and np.array_equal(ok_buf, dense_ok) and np.array_equal(ok_flat, dense_ok))
        rows += [(f"(d) compiled C backend psi, block {args.c_block}, 1 thread", t_c, f"{ok_c.sum()} feasible"),
                 (f"(d{args.block}) the same, block {args.block}", t_c250,
                  f"result {args.block * T * n_c * 8 / 1e6:.0f} MB a call, fresh pages"),
                 ("(d-flat) its flat entry, sigma per point", t_flat, "reference: no per-sample hoisting"),
                 ("(d') SKIP adaptive_check on (d)", t_cskip,
                  f"{check_c.feasible.sum()} feasible (numpy: {check.feasible.sum()})"),
                 ("(e) casadi compiled psi.map(T), buffer()", t_buf, f"{ok_buf.sum()} feasible")]
    print(f"\n{'method':40s} {'time [s]':>9s} {'checks/s':>10s} {'us/check':>9s}  notes")
    for name, secs, note in rows:
        print(f"{name:40s} {secs:9.4f} {N / secs:10.0f} {1e6 * secs / N:9.1f}  {note}")
    ratio = t_ca / t_np
    print(f"\nratio (a)/(b) checks/s = {ratio:.1f}x  (target >= 50x: {'met' if ratio >= 50 else 'NOT met'})")
    print(f"ratio (c)/(b) = {t_ca / t_skip:.1f}x; (c')/(b) = {t_ca / t_step:.1f}x; "
          f"(a)/(b') = {t_pt * N / n_pt / t_np:.0f}x")
    # the adaptive check keeps a margin eps_p, so it may reject a few samples the dense grid accepts
    acc_not_dense = int(np.sum(check.feasible & ~dense_ok))
    dense_not_acc = int(np.sum(~check.feasible & dense_ok))
    print(f"SKIP vs dense T-grid decisions: {acc_not_dense} accepted-but-dense-infeasible, "
          f"{dense_not_acc} dense-feasible-but-rejected (margin eps_p = {EPS_P}), gave up {check.gave_up}")
    print(f"certified vs dense T-grid: {int(np.sum(check_cert.feasible & ~dense_ok))} accepted-but-dense-infeasible, "
          f"{int(np.sum(~check_cert.feasible & dense_ok))} dense-feasible-but-rejected, gave up {check_cert.gave_up}; "
          f"(c2)/(c) time = {t_cert / t_skip:.2f}x")
    print(f"S_max tightness (median over {n_t} samples, bound / max |dPsi/dlam| on 20000 lambda): "
          f"grid {tight_grid:.2f} (below 1 = not a bound), certified (largest piece) {tight_cert:.2f}")
    if args.compiled:
        r_b, r_e = t_ca / t_c, t_buf / t_c
        print(f"compiled Psi checks: (d)/(b) = {r_b:.1f}x (target >= 50x: {'met' if r_b >= 50 else 'NOT met'}); "
              f"(d)/(e) = {r_e:.1f}x (target >= 5x: {'met' if r_e >= 5 else 'NOT met'}); "
              f"(d)/(a) = {t_np / t_c:.1f}x; SKIP (d')/(c) = {t_skip / t_cskip:.1f}x; "
              f"hoisting (d-flat)/(d) = {t_flat / t_c:.1f}x; at block {args.block}: (d{args.block})/(e) = "
              f"{t_buf / t_c250:.1f}x")
        print(f"C library: {k_c.BUILD_INFO.get('flags', '')}")
        print("1-min load average: start {:.2f}, end {:.2f}".format(load_start[0], os.getloadavg()[0]))
    print(f"casadi {ca.__version__}, numpy {np.__version__}")
    if args.compiled:
        del f_ext, f_ext_map  # CasADi removes its compiled files when they are released
    scratch.cleanup()


if __name__ == "__main__":
    main()
