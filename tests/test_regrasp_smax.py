"""The certified S_max (issue 12, point 2; seed 004 eq. (16)): interval arithmetic over the
emitted ∂Ψ/∂λ kernel bounds the slope on every λ piece, so Algorithm 2 cannot step over a
violation.

References: sampled points of each interval operation (the true value must lie inside), the
derivative kernel itself on a dense λ grid (checked against finite differences of Ψ in
tests/test_regrasp.py), and a dense maximum of Ψ (gen.planners.skip.dense_max, no stepping).
The dense references run on the compiled C kernels when a compiler is present (the same
formulas; about a sixth of the numpy kernels' time on these grids), else on the numpy kernels.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from conftest import ROOT
from gen.planners.interval import Interval, interval_kernel
from gen.planners.skip import (PIECES, _certified_step, adaptive_check, certified_slope_bound, dense_max,
                               slope_bound)
from gen.runtime import load_kernels
from gen.spec import load_spec

EXAMPLE = ROOT / "examples" / "planar3r_regrasp.yaml"
GOLDEN = ROOT / "generated" / "planar3r_regrasp"


@pytest.fixture(scope="module")
def k():
    return load_kernels(GOLDEN)


@pytest.fixture(scope="module")
def dense_kernels(k, tmp_path_factory, c_build_cache):
    """The kernels that evaluate the 20 000-point reference grid of ∂Ψ/∂λ: the example's
    compiled C kernels when this machine has a C compiler (their nested entries evaluate σ's
    part once per σ; tests/test_c_backend.py holds them to the numpy kernels at 1e-13), else
    the numpy kernels themselves. The bound under test is always computed on the numpy ones."""
    import shutil
    import warnings

    from gen.emit import write_tree_atomic
    from gen.pipeline import generate

    if shutil.which((os.environ.get("CC") or "cc").split()[0]) is None:
        return k
    folder = tmp_path_factory.mktemp("smax_c") / GOLDEN.name
    write_tree_atomic(folder, generate(EXAMPLE, ("c",)).files)
    with pytest.MonkeyPatch.context() as mp, warnings.catch_warnings():
        mp.setenv("XDG_CACHE_HOME", str(c_build_cache))  # built (or found) there on import
        warnings.simplefilter("ignore", RuntimeWarning)  # a failed build: the numpy kernels below
        ck = load_kernels(folder, "c")
    return ck if ck.compiled() else k


@pytest.fixture(scope="module")
def box():
    r = load_spec(EXAMPLE).regrasp
    return np.array(r.lower), np.array(r.upper)


# ---------------------------------------------------------------- interval arithmetic

def random_intervals(rng, n, scale=3.0):
    a, b = rng.uniform(-scale, scale, (2, n))
    return np.minimum(a, b), np.maximum(a, b)


def inside(values, iv, rel=0.0):
    return np.all((values >= iv.lo - rel) & (values <= iv.hi + rel))


@pytest.mark.parametrize("op", ["add", "sub", "mul", "div", "pow2", "pow3", "powm2", "sqrt", "abs", "sin", "cos",
                                "atan2", "sign", "rsub", "rdiv", "tanh", "exp"])
def test_interval_operations_enclose_sampled_values(op):
    from gen.planners.interval import INTERVAL_NUMPY as inp

    rng = np.random.default_rng(sum(map(ord, op)))
    n = 400
    (alo, ahi), (blo, bhi) = random_intervals(rng, n), random_intervals(rng, n, 8.0)
    if op in ("sqrt",):
        alo, ahi = np.abs(alo), np.abs(alo) + np.abs(ahi)
    A, B = Interval(alo, ahi), Interval(blo, bhi)
    t = rng.uniform(0, 1, (200, 1))
    a, b = alo + t * (ahi - alo), blo + rng.uniform(0, 1, (200, 1)) * (bhi - blo)
    a = np.vstack([a, alo[None], ahi[None]])
    b = np.vstack([b, bhi[None], blo[None]])
    with np.errstate(all="ignore"):  # every case is evaluated; the point values may leave a domain
        cases = _cases(A, B, a, b, inp)
    iv, values = cases[op]
    with np.errstate(all="ignore"):
        finite = np.isfinite(values)
    lo = np.broadcast_to(iv.lo, values.shape)
    hi = np.broadcast_to(iv.hi, values.shape)
    assert np.all((values[finite] >= lo[finite]) & (values[finite] <= hi[finite]))


def _cases(A, B, a, b, inp):
    return {
        "add": (A + B, a + b), "sub": (A - B, a - b), "mul": (A * B, a * b), "rsub": (2.5 - A, 2.5 - a),
        "div": (A / B, a / b), "rdiv": (1.5 / B, 1.5 / b), "pow2": (A ** 2, a ** 2), "pow3": (A ** 3, a ** 3),
        "powm2": (B ** -2.0, b ** -2.0), "sqrt": (inp.sqrt(A), np.sqrt(a)), "abs": (abs(B), np.abs(b)),
        "sin": (inp.sin(B), np.sin(b)), "cos": (inp.cos(B), np.cos(b)),
        "atan2": (inp.arctan2(A, B), np.arctan2(a, b)), "sign": (inp.sign(A), np.sign(a)),
        "tanh": (inp.tanh(B), np.tanh(b)), "exp": (inp.exp(A), np.exp(a)),
    }


def test_an_unknown_function_is_refused_by_name():
    from gen.planners.interval import INTERVAL_NUMPY as inp

    with pytest.raises(AttributeError, match="no np.tan"):
        inp.tan


def test_cos_and_sin_find_their_extremes_inside_an_interval():
    from gen.planners.interval import INTERVAL_NUMPY as inp

    iv = inp.cos(Interval(np.array([-0.1, 3.0, 0.2]), np.array([0.1, 3.3, 0.3])))
    assert iv.hi[0] == 1.0 and iv.lo[1] == -1.0          # 0 and π inside
    assert math.cos(0.3) >= iv.lo[2] and iv.hi[2] >= math.cos(0.2) and iv.hi[2] < 0.99
    iv = inp.sin(Interval(np.array([1.5]), np.array([1.7])))
    assert iv.hi[0] == 1.0


def test_the_interval_kernel_encloses_the_point_kernel(k, box):
    """dpsi_dlam on intervals of λ encloses the point kernel at λ inside them."""
    rng = np.random.default_rng(11)
    sigma = rng.uniform(*box, (30, box[0].size))
    f = interval_kernel(k, "dpsi_dlam")
    lo = rng.uniform(0, 0.95, 30)
    hi = lo + 0.05
    rows = f((lo[None], hi[None]), (sigma.T, sigma.T), tuple(k.PARAMS.values()))
    lam = lo[:, None] + np.linspace(0, 1, 50)[None, :] * (hi - lo)[:, None]
    d = k.dpsi_dlam(lam[..., None], sigma[:, None, :])            # (30, 50, n_c)
    for i, r in enumerate(rows):
        vals = d[..., i]
        ok = np.isfinite(vals)
        assert np.all(vals[ok] >= np.broadcast_to(r.lo[:, None], vals.shape)[ok])
        assert np.all(vals[ok] <= np.broadcast_to(r.hi[:, None], vals.shape)[ok])


# ---------------------------------------------------------------- the step

def test_a_certified_step_never_passes_a_zero_of_a_slope_bounded_function():
    """For ψ(λ) = ψ0 + ∫ s with |s| ≤ S piecewise, ψ stays < 0 within the step when it
    climbs at the bound everywhere (the worst case)."""
    rng = np.random.default_rng(12)
    M = 64
    bounds = rng.uniform(0.1, 50.0, (500, M))
    lam = rng.uniform(0, 1, 500)
    budget = rng.uniform(1e-3, 2.0, 500)
    new = _certified_step(lam, budget, bounds)
    assert np.all(new > lam) and np.all(new <= 1.0)
    grid = np.linspace(0, 1, 200_001)
    piece = np.minimum((grid * M).astype(int), M - 1)
    for i in range(500):
        a, b = lam[i], new[i]
        inside_ = (grid >= a) & (grid <= b)
        climb = np.sum(bounds[i, piece[inside_]]) * (grid[1] - grid[0])
        assert climb <= budget[i] * (1 + 1e-3) + bounds[i].max() * 2 * (grid[1] - grid[0])


# ---------------------------------------------------------------- the bound and Algorithm 2

@pytest.mark.slow
def test_certified_bound_is_never_exceeded_on_a_20000_point_grid(k, dense_kernels, box):
    """10³ random σ of the example's box: |∂Ψ_i/∂λ| on 20 000 uniform λ never exceeds the bound
    of the piece that λ lies in (for the λ on a piece edge, of either piece). The bound comes
    from the numpy kernels; the grid is evaluated on ``dense_kernels`` (compiled when built)."""
    rng = np.random.default_rng(13)
    sigma = rng.uniform(*box, (1000, box[0].size))
    bounds = certified_slope_bound(k, sigma)                       # (1000, PIECES)
    lam = np.linspace(0.0, 1.0, 20_000)
    left = np.minimum((lam * PIECES).astype(int), PIECES - 1)
    right = np.minimum(np.ceil(lam * PIECES).astype(int), PIECES - 1)  # an edge belongs to both
    worst = 0.0
    for start in range(0, 1000, 25):
        block = sigma[start:start + 25]
        d = np.abs(dense_kernels.dpsi_dlam(lam[None, :, None], block[:, None, :])).max(axis=-1)   # (25, 20000)
        b = np.maximum(bounds[start:start + 25][:, left], bounds[start:start + 25][:, right])
        ok = np.isfinite(d)
        assert np.all(d[ok] <= b[ok])
        worst = max(worst, float(np.max(d[ok] / b[ok])))
    assert worst < 1.0
    # the heuristic is not a bound: it is 1.5 × a grid maximum (reported, not asserted tight)
    grid = slope_bound(k, sigma[:50])
    assert np.all(np.isfinite(grid))


@pytest.mark.slow
def test_algorithm_2_with_the_certified_bound_never_accepts_a_violation(k, dense_kernels, box):
    """Algorithm 2 on the numpy kernels against the dense maximum of Ψ on ``dense_kernels``."""
    rng = np.random.default_rng(14)
    sigma = rng.uniform(*box, (600, box[0].size))
    check = adaptive_check(k, sigma, smax="certified")
    assert check.feasible.sum() >= 5 and check.gave_up == 0
    dense = dense_max(dense_kernels, sigma, points=20_000)
    assert np.all(dense[check.feasible] <= 0.0)
    # and it rejects what the dense grid rejects (up to samples within the margin ε_p)
    assert not np.any(check.feasible & (dense > 0))
    differ = check.feasible != (dense <= 0)
    assert np.all(dense[differ] > -5e-3)
