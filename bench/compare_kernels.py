"""Agreement of two generated regrasp folders, kernel by kernel, on random (λ, σ):
`python bench/compare_kernels.py OLD NEW --spec examples/X.yaml [--n 400] [--seed 0]`.

For when a change of the generator alters a regrasp module's source by design (another but
equal formula) and the kernels must still be the same functions: both folders' numpy kernels
are loaded, σ is drawn uniformly in the spec's SKIP box widened by 20 % on each side (every
entry, the fixed ones too, varied by ±10 % of their magnitude), λ uniformly in [−0.1, 1.1],
and the parameters are the defaults and, in a second pass, each default times U(0.8, 1.2).
Per kernel it prints the largest difference relative to the entry's scale (the largest
|old| of that entry over the sample, so an entry passing through 0 is not divided by ~0) and
the largest pointwise relative difference where |old| exceeds 1e-6 of that scale. Points
where either module gives a non-finite value are counted, and must be the same points.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from gen.runtime import load_kernels  # noqa: E402
from gen.spec import load_spec  # noqa: E402


def _samples(spec, n, rng):
    lo, hi = np.array(spec.lower, float), np.array(spec.upper, float)
    span = hi - lo
    fixed = span == 0
    lo, hi = lo - 0.2 * span, hi + 0.2 * span
    widen = 0.1 * np.maximum(np.abs(lo), 1e-3)
    lo[fixed] -= widen[fixed]
    hi[fixed] += widen[fixed]
    return lo + (hi - lo) * rng.random((n, lo.size)), rng.uniform(-0.1, 1.1, (n, 1))


def compare(old, new, sigma, lam, p):
    rows = []
    for name in old.KERNELS:
        f_old, f_new = getattr(old, name), getattr(new, name)
        args = (lam, sigma, p) if "lam" in f_old.__code__.co_varnames[:f_old.__code__.co_argcount] else (sigma, p)
        a = np.asarray(f_old(*args), float).reshape(len(sigma), -1)
        b = np.asarray(f_new(*args), float).reshape(len(sigma), -1)
        bad_a, bad_b = ~np.isfinite(a), ~np.isfinite(b)
        same_bad = bool(np.array_equal(bad_a, bad_b))
        ok = ~(bad_a | bad_b)
        scale = np.where(ok, np.abs(a), 0).max(axis=0)
        diff = np.where(ok, np.abs(b - a), 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            scaled = np.where(scale > 0, diff / scale, diff).max()
            big = ok & (np.abs(a) > 1e-6 * scale)
            pointwise = np.where(big, diff / np.abs(a), 0).max()
        rows.append((name, a.shape[1], float(scaled), float(pointwise), int(bad_a.sum()), same_bad))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--spec", required=True, help="the example whose box σ is drawn from")
    parser.add_argument("--n", type=int, default=400, help="random (λ, σ) points per pass")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    spec = load_spec(args.spec).regrasp
    old, new = load_kernels(args.old), load_kernels(args.new)
    rng = np.random.default_rng(args.seed)
    p0 = np.array(list(old.PARAMS.values()), float)
    assert list(old.PARAMS) == list(new.PARAMS) and list(old.KERNELS) == list(new.KERNELS)
    worst = 0.0
    for label, p in (("default p", p0), ("p × U(0.8, 1.2)", p0 * rng.uniform(0.8, 1.2, p0.size))):
        sigma, lam = _samples(spec, args.n, rng)
        print(f"{label}, {args.n} points:")
        print(f"  {'kernel':16s} {'entries':>7s} {'max |Δ|/scale':>14s} {'max |Δ|/|old|':>14s} {'non-finite':>10s}")
        for name, width, scaled, pointwise, bad, same in compare(old, new, sigma, lam, p):
            worst = max(worst, scaled)
            print(f"  {name:16s} {width:7d} {scaled:14.2e} {pointwise:14.2e} {bad:10d}"
                  + ("" if same else "  (non-finite at different points)"))
    print(f"largest difference relative to the entries' scale: {worst:.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
