"""SKIP, the semi-stochastic kinodynamic planner (docs/theory.md §11; Sintov &
Shapiro 2014, Algorithms 1–3), over
generated constraint kernels (numpy only, no sympy).

    from gen.runtime import load_kernels
    from gen.planners.skip import skip
    k = load_kernels("generated/regrasp3")                  # psi, dpsi_dlam, goal_time, …
    result = skip(k, lower, upper, p_max=0.99, p_feasible=0.01, seed=0)
    result.sigma, result.cost, result.n_feasible, result.message

Works with any module whose numpy kernels ``psi(lam, sigma, p)`` and
``dpsi_dlam(lam, sigma, p)`` return ``(..., n_constraints)`` (feasible where every entry is
``≤ 0``) and broadcast ``lam`` (..., 1) against ``sigma`` (..., k).

**Algorithm 1** (:func:`feasibility_search`): ``N = ceil(log(1 − P_max)/log(1 − p_f))``
samples (:func:`sample_count`), where ``p_f`` is the caller's *stated lower bound* on the
fraction of the box Σ that is feasible: if at least that fraction is feasible, one of N
uniform samples lands in it with probability ``≥ P_max``. Samples are drawn uniformly in the
box from the sample stream of :mod:`gen.sweep.stream` (sample i from the
``SeedSequence(seed).spawn`` child of its block of ``gen.sweep.BLOCK`` samples), in chunks
(:class:`SkipChunk`, ``chunk_size`` samples, default 10⁴) that are drawn *and checked* by
:func:`check_chunk` — in this process, on a LocalCluster or on a dask.distributed scheduler
(``sweep=`` :class:`gen.sweep.SweepOptions`); the feasible set is the same, bit for bit, in
every case (tests/test_sweep.py, tests/test_sweep_cluster.py).

**Algorithm 2** (:func:`adaptive_check`): from ``λ = 0``, ``Ψ_λ = max_i Ψ_i(λ, σ)``; reject
when ``Ψ_λ > −ε_p`` (or Ψ is not finite); otherwise step ``Δλ = −Ψ_λ/S_max`` (the last step
is clamped to land on ``λ = 1``, which is checked too). If ``S_max`` bounds ``|∂Ψ_i/∂λ|`` on
[0, 1], no Ψ_i can reach 0 inside a step, so an accepted σ is feasible for all λ — and
keeps the margin ε_p at every checked λ. Two slope bounds (``smax``):

- ``"certified"`` (default; :func:`certified_slope_bound`): the paper's eq. (16) by
  enclosure — the emitted ``dpsi_dlam`` code run on intervals (:mod:`gen.planners.interval`)
  gives, per sample, a bound of ``max_i |∂Ψ_i/∂λ|`` on each of ``PIECES`` λ pieces that
  holds for *every* λ of the piece; a step (:func:`_certified_step`) uses the largest bound of
  the pieces it covers, so no Ψ_i can climb the margin ``−Ψ_λ`` inside it: an accepted σ is
  feasible for all λ ∈ [0, 1], not only on a grid.
- ``"grid"`` (:func:`slope_bound`): ``slope_safety × max |∂Ψ_i/∂λ|`` over a uniform grid of
  ``slope_grid`` λ values; the default factor 1.5 on a 257-point grid is a heuristic (the
  grid maximum misses the true one by ``≤ h²/8 · max|Ψ''|``). All
samples of a batch (a chunk) are stepped together: one kernel call per step for the whole
batch, so a chunk costs about (its slowest sample's steps) × (one call's fixed cost) plus
its points — small chunks pay the fixed cost more often. A sample still
unfinished after ``max_steps`` steps is rejected (counted in ``gave_up``).

**Algorithm 3** (:func:`local_optimization`): the feasible sample of least cost H, then
projected gradient descent in the box's normalised coordinates ``u = (σ − lower)/(upper −
lower)`` (so every axis is on the same scale), ``u ← clip(u − γ ∇_u H, 0, 1)``, with an
adaptive check of each new point; stop when the projected-gradient norm
``‖u − clip(u − ∇_u H, 0, 1)‖ < ε_g`` (``‖∇H‖`` away from the box's faces), when the check
fails (the paper returns the last feasible point; with ``backtrack > 0`` the step is first
halved up to that many times), or after ``max_iterations``. ∇H is a central finite
difference (one batched cost call per iteration). Costs: ``"time"`` (``goal_time`` kernel),
``"effort"`` (Simpson integral of the ``effort_density`` kernel over λ) or a callable
``H(sigma (B, k)) → (B,)``.

An empty feasible set is a result, not an exception: ``success=False`` and the message
``"no feasible point among N samples"``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from gen.sweep import Chunk, KernelRef, SweepOptions, draw_uniform, kernel_ref, make_chunks, open_sweep

__all__ = ["SkipOptions", "SkipResult", "CheckResult", "SearchResult", "SkipChunk", "ChunkOutcome", "sample_count",
           "sample_box", "slope_bound", "adaptive_check", "check_chunk", "feasibility_search", "local_optimization",
           "skip", "dense_max", "time_cost", "effort_cost"]

CHUNK = 256  # samples per dense (grid) evaluation: bounds the (chunk, grid, n_constraints) temporaries
PIECES = 256  # λ pieces of the certified slope bound (a power of 2: λ·PIECES is exact)
REFINE, REFINE_SPLIT = 2, 8  # unbounded pieces are split 8-fold, at most twice
WINDOW = 8  # pieces a certified step may look ahead
SMAX_KINDS = ("certified", "grid")
DEFAULT_SMAX = "certified"


@dataclass(frozen=True)
class SkipOptions:
    """Tunables of :func:`skip` (defaults in brackets).

    ``p_max`` [0.99] requested success probability; ``p_feasible`` [0.01] stated lower bound
    on the feasible fraction of Σ; ``n_samples`` [None] overrides N; ``eps_p`` [1e-3]
    constraint margin; ``smax`` ["certified"] or "grid" (module docstring); ``slope_grid``
    [257], ``slope_safety`` [1.5] for the grid S_max;
    ``max_steps`` [20000] adaptive steps per sample; ``eps_g`` [1e-3] gradient tolerance (in
    normalised coordinates); ``step`` [0.05] γ; ``backtrack`` [4] step halvings before the
    descent stops at a constraint (0: the paper's rule); ``max_iterations`` [200];
    ``fd_step`` [1e-6] finite-difference step in normalised coordinates.
    """

    p_max: float = 0.99
    p_feasible: float = 0.01
    n_samples: int | None = None
    eps_p: float = 1e-3
    slope_grid: int = 257
    slope_safety: float = 1.5
    smax: str = DEFAULT_SMAX
    max_steps: int = 20000
    eps_g: float = 1e-3
    step: float = 0.05
    backtrack: int = 4
    max_iterations: int = 200
    fd_step: float = 1e-6


@dataclass
class CheckResult:
    """Result of :func:`adaptive_check` on a batch of B samples.

    ``feasible`` (B,) bool; ``steps`` (B,) λ steps taken; ``s_max`` (B,) the slope bounds;
    ``evaluations`` Ψ evaluations (points); ``gave_up`` samples rejected for exceeding
    ``max_steps``; ``seconds`` wall time (slope bound included).
    """

    feasible: np.ndarray
    steps: np.ndarray
    s_max: np.ndarray
    evaluations: int
    gave_up: int
    seconds: float


@dataclass
class SkipResult:
    """Result of :func:`skip`.

    ``success``: a feasible σ was found; ``message`` says what happened. ``sigma``: σ* (k,)
    (None without success) and ``cost`` H(σ*); ``start``/``start_cost``: the best feasible
    sample before the descent. ``n_samples`` N; ``n_feasible`` M; ``feasible`` (M, k) and
    ``feasible_costs`` (M,); ``iterations`` descent steps accepted, ``stop`` why the descent
    ended (``"gradient"``, ``"constraint"``, ``"max_iterations"``); ``history`` (iterations + 1,
    k) the descent's points; ``stats``: timings (s), checks per second, Ψ evaluations, steps.
    """

    success: bool
    message: str
    sigma: np.ndarray | None
    cost: float | None
    start: np.ndarray | None
    start_cost: float | None
    n_samples: int
    n_feasible: int
    feasible: np.ndarray
    feasible_costs: np.ndarray
    iterations: int = 0
    stop: str = ""
    history: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    stats: dict = field(default_factory=dict)
    seed: int | None = None


# ------------------------------------------------------------------ Algorithm 1

def sample_count(p_max: float, p_feasible: float) -> int:
    """``N = ceil(log(1 − P_max)/log(1 − p_f))``: enough uniform samples to hit a feasible
    region of volume fraction ≥ p_f with probability ≥ P_max."""
    if not 0.0 < p_max < 1.0:
        raise ValueError(f"p_max must lie in (0, 1); got {p_max}")
    if not 0.0 < p_feasible < 1.0:
        raise ValueError(f"p_feasible must lie in (0, 1); got {p_feasible}")
    return max(1, math.ceil(math.log(1.0 - p_max) / math.log(1.0 - p_feasible) - 1e-12))


def _box(lower, upper):
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    if lower.shape != upper.shape or lower.ndim != 1:
        raise ValueError(f"lower and upper must be vectors of one length; got {lower.shape}, {upper.shape}")
    if np.any(~(upper >= lower)):
        bad = int(np.argwhere(~(upper >= lower))[0][0])
        raise ValueError(f"box axis {bad}: upper {upper[bad]} < lower {lower[bad]}")
    return lower, upper


def sample_box(lower, upper, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, k) points uniform in the box ``[lower, upper]``."""
    lower, upper = _box(lower, upper)
    return lower + (upper - lower) * rng.random((n, lower.size))


# ------------------------------------------------------------------ Algorithm 2

def slope_bound(kernels, sigma, p=None, grid: int = 257, safety: float = 1.5) -> np.ndarray:
    """Per-sample ``S_max = safety × max_{λ grid, i} |∂Ψ_i/∂λ|`` (B,) from ``kernels.dpsi_dlam``;
    ``inf`` where the derivative is not finite."""
    sigma = np.atleast_2d(np.asarray(sigma, float))
    lam = np.linspace(0.0, 1.0, grid)[None, :, None]
    out = np.empty(len(sigma))
    for start in range(0, len(sigma), CHUNK):
        block = sigma[start:start + CHUNK]
        d = np.abs(kernels.dpsi_dlam(lam, block[:, None, :], p))
        with np.errstate(invalid="ignore"):
            m = d.max(axis=(1, 2))
        m[~np.all(np.isfinite(d), axis=(1, 2))] = np.inf
        out[start:start + CHUNK] = m
    return safety * out


def _enclosure(f, sigma, lam_lo, lam_hi, params):
    """``max_i sup |∂Ψ_i/∂λ|`` over ``[lam_lo, lam_hi]`` (R,) at σ rows (R, k) by intervals."""
    out = np.empty(len(sigma))
    step = CHUNK * 16
    for s in range(0, len(sigma), step):
        sig = sigma[s:s + step].T
        rows = f((lam_lo[None, s:s + step], lam_hi[None, s:s + step]), (sig, sig), params)
        out[s:s + step] = np.max(np.stack([r.magnitude() for r in rows]), axis=0)
    return out


def _numpy_source(kernels):
    """The numpy module whose emitted code the interval evaluator runs: ``kernels`` itself, or
    the numpy module of the same folder (a compiled module's sibling)."""
    if hasattr(kernels, "_dpsi_dlam_block"):
        return kernels
    source = getattr(kernels, "__file__", None)
    if source is not None:
        from pathlib import Path

        from gen.runtime import load_kernels

        folder = Path(source).parent
        if (folder / "numpy_kernels.py").is_file():
            return load_kernels(folder, "numpy")
    raise ValueError("the certified S_max runs the numpy kernels' emitted dpsi_dlam on intervals, and "
                     f"{getattr(kernels, '__name__', kernels)!r} has none beside it; use smax='grid'")


def certified_slope_bound(kernels, sigma, p=None, pieces: int = PIECES, refine: int = REFINE) -> np.ndarray:
    """Per-sample, per-piece bounds ``S[b, m] ≥ max_i sup |∂Ψ_i/∂λ|`` over
    ``λ ∈ [m/pieces, (m+1)/pieces]`` (B, pieces): the emitted ``dpsi_dlam`` block run on
    intervals (:mod:`gen.planners.interval`; σ and p points, λ the piece), so the bound holds
    for every λ of the piece — the paper's eq. (16) solved by enclosure instead of search.

    A piece whose enclosure is unbounded (the interval of a distance reaching 0 under a
    square root's derivative, a division by an interval through 0) is split into
    ``REFINE_SPLIT`` sub-pieces, up to ``refine`` times; its bound is the largest of its
    sub-pieces' (still a bound for the whole piece). ``inf`` where that does not help."""
    from .interval import interval_kernel

    sigma = np.atleast_2d(np.asarray(sigma, float))
    B, k = sigma.shape
    f = interval_kernel(_numpy_source(kernels), "dpsi_dlam")
    params = tuple(kernels.PARAMS.values()) if p is None else tuple(float(v) for v in np.asarray(p, float))
    # rows: (sample, piece); each row's interval is [lo, lo + width]
    owner = np.arange(B * pieces)
    lo = np.tile(np.arange(pieces) / pieces, B)
    width = np.full(B * pieces, 1.0 / pieces)
    rows_sigma = np.repeat(sigma, pieces, axis=0)
    bound = _enclosure(f, rows_sigma, lo, np.minimum(lo + width, 1.0), params)
    best = bound.copy()
    for _ in range(refine):
        bad = ~np.isfinite(bound)
        if not np.any(bad):
            break
        split = REFINE_SPLIT
        owner_bad = np.repeat(owner[bad], split)
        width_bad = np.repeat(width[bad] / split, split)
        lo_bad = np.repeat(lo[bad], split) + np.tile(np.arange(split), int(bad.sum())) * width_bad
        sig_bad = np.repeat(rows_sigma[bad], split, axis=0)
        sub = _enclosure(f, sig_bad, lo_bad, np.minimum(lo_bad + width_bad, 1.0), params)
        # a refined piece's bound: the max over its sub-pieces (inf while any is unbounded)
        refined = np.full(B * pieces, -np.inf)
        np.maximum.at(refined, owner_bad, np.where(np.isfinite(sub), sub, np.inf))
        hit = np.unique(owner_bad)
        best[hit] = refined[hit]
        owner, lo, width, rows_sigma, bound = owner_bad, lo_bad, width_bad, sig_bad, sub
    return best.reshape(B, pieces)


def _certified_step(lam, budget, bounds, window: int = WINDOW):
    """The next λ: ``λ + Δλ`` (at most 1) such that no Ψ_i can climb ``budget`` within the step,
    for the piecewise-constant slope bound ``S`` (rows ``bounds`` (B, M), piece m covering
    ``[m/M, (m+1)/M]``). Looking ``window`` pieces ahead: with ``S_j`` the largest bound of
    pieces ``m0 … m0 + j`` (m0 the piece of λ) and ``e_j`` the end of piece ``m0 + j``,
    ``Δλ_j = min(budget/S_j, e_j − λ)`` keeps the step inside those pieces, where every slope
    is ≤ S_j; the step is the largest ``Δλ_j``. With one piece this is Algorithm 2's
    ``−Ψ_λ/S_max`` (clamped at λ = 1)."""
    B, M = bounds.shape
    m0 = np.minimum(np.floor(lam * M).astype(np.int64), M - 1)
    ahead = np.arange(min(window, M) + 1)
    idx = np.minimum(m0[:, None] + ahead[None, :], M - 1)
    S = np.maximum(np.maximum.accumulate(bounds[np.arange(B)[:, None], idx], axis=1), 1e-12)
    reach = np.minimum((m0[:, None] + ahead[None, :] + 1) / M, 1.0) - lam[:, None]
    step = np.minimum(budget[:, None] / S, reach).max(axis=1)
    return np.minimum(lam + step, 1.0)


def adaptive_check(kernels, sigma, p=None, eps_p: float = 1e-3, *, s_max=None, grid: int = 257,
                   safety: float = 1.5, max_steps: int = 20000, smax: str = DEFAULT_SMAX,
                   pieces: int = PIECES) -> CheckResult:
    """Algorithm 2 on a batch (B, k) (or one σ (k,)); see the module docstring. ``smax``:
    ``"grid"`` (the heuristic :func:`slope_bound`) or ``"certified"``
    (:func:`certified_slope_bound`, stepping by :func:`_certified_step`); ``s_max`` given
    (B,) or (B, pieces) overrides both."""
    t0 = time.perf_counter()
    sigma = np.atleast_2d(np.asarray(sigma, float))
    B = len(sigma)
    if smax not in SMAX_KINDS:
        raise ValueError(f"smax must be one of {SMAX_KINDS}; got {smax!r}")
    if s_max is None:
        s_max = (certified_slope_bound(kernels, sigma, p, pieces) if smax == "certified"
                 else slope_bound(kernels, sigma, p, grid, safety))
    s_max = np.asarray(s_max, float)
    bounds = s_max.reshape(B, -1)
    s_max = bounds.max(axis=1)
    lam = np.zeros(B)
    steps = np.zeros(B, dtype=np.int64)
    feasible = np.zeros(B, dtype=bool)
    active = np.isfinite(s_max)
    evaluations = gave_up = 0
    while np.any(active):
        idx = np.flatnonzero(active)
        values = kernels.psi(lam[idx, None], sigma[idx], p)
        evaluations += len(idx)
        with np.errstate(invalid="ignore"):
            psi_l = values.max(axis=-1)
        ok = np.isfinite(psi_l) & np.all(np.isfinite(values), axis=-1) & (psi_l <= -eps_p)
        active[idx[~ok]] = False
        good = idx[ok]
        done = lam[good] >= 1.0
        feasible[good[done]] = True
        active[good[done]] = False
        go = good[~done]
        lam[go] = _certified_step(lam[go], -psi_l[ok][~done], bounds[go])
        steps[go] += 1
        over = go[steps[go] > max_steps]
        gave_up += len(over)
        active[over] = False
    return CheckResult(feasible, steps, s_max, evaluations, gave_up, time.perf_counter() - t0)


@dataclass(frozen=True)
class SkipChunk:
    """One task of Algorithm 1: draw ``chunk``'s samples in the box and check them.

    ``kernels``: the loaded module (in this process) or a :class:`gen.sweep.KernelRef` (on a
    worker); ``lower``/``upper`` (k,), ``p`` (n_p,) or None; the check's tunables. Small by
    design: seeds and a few vectors, never samples.
    """

    kernels: object
    chunk: Chunk
    lower: np.ndarray
    upper: np.ndarray
    p: np.ndarray | None
    eps_p: float
    grid: int
    safety: float
    max_steps: int
    smax: str = DEFAULT_SMAX


@dataclass
class ChunkOutcome:
    """What a chunk sends back: ``index`` (M,) the feasible samples' global indices (sorted),
    ``feasible`` (M, k) those samples; ``count`` samples checked; ``evaluations``,
    ``gave_up``, ``steps_sum``, ``steps_max`` of its :class:`CheckResult`; ``seconds`` (wall) and
    ``cpu_seconds`` (the computing thread's CPU time) on the worker."""

    start: int
    count: int
    index: np.ndarray
    feasible: np.ndarray
    evaluations: int
    gave_up: int
    steps_sum: int
    steps_max: int
    seconds: float
    cpu_seconds: float


def check_chunk(task: SkipChunk) -> ChunkOutcome:
    """Algorithm 1 on one chunk: its samples (:func:`gen.sweep.draw_uniform`) through
    :func:`adaptive_check`. Every sample's decision depends on that sample only."""
    cpu = time.thread_time()
    kernels = task.kernels.load() if isinstance(task.kernels, KernelRef) else task.kernels
    samples = draw_uniform(task.chunk, task.lower, task.upper)
    check = adaptive_check(kernels, samples, task.p, task.eps_p, grid=task.grid, safety=task.safety,
                           max_steps=task.max_steps, smax=task.smax)
    local = np.flatnonzero(check.feasible)
    return ChunkOutcome(task.chunk.start, task.chunk.count, task.chunk.start + local, samples[local],
                        int(check.evaluations), int(check.gave_up), int(check.steps.sum()),
                        int(check.steps.max()) if len(samples) else 0, check.seconds, time.thread_time() - cpu)


@dataclass
class SearchResult:
    """Algorithm 1's outcome over all N samples: ``index`` (M,) and ``feasible`` (M, k) in
    sample order (Ω_f); ``evaluations``, ``gave_up``, ``mean_steps``, ``max_steps`` as in
    :class:`CheckResult`; ``seconds`` wall time; ``worker_seconds`` the chunks' own wall times
    and ``worker_cpu_seconds`` their CPU times;
    ``chunks`` and ``where`` (this process, a local cluster, a scheduler)."""

    n_samples: int
    index: np.ndarray
    feasible: np.ndarray
    evaluations: int
    gave_up: int
    mean_steps: float
    max_steps: int
    seconds: float
    worker_seconds: float
    worker_cpu_seconds: float
    chunks: int
    where: str


def feasibility_search(kernels, lower, upper, p=None, *, n_samples=None, p_max=0.99, p_feasible=0.01,
                       eps_p=1e-3, seed=0, grid=257, safety=1.5, max_steps=20000, smax=DEFAULT_SMAX,
                       sweep: SweepOptions | None = None,
                       on_chunk: Callable | None = None, say: Callable | None = None) -> SearchResult:
    """Algorithm 1 over N samples of the box (module docstring), chunked and mapped by
    :func:`gen.sweep.open_sweep` (``sweep`` None: in this process). ``on_chunk(done,
    feasible)`` hears the samples checked and the feasible count so far as chunks arrive;
    ``say`` where the sweep runs."""
    lower, upper = _box(lower, upper)
    n = int(n_samples) if n_samples is not None else sample_count(p_max, p_feasible)
    sweep = sweep or SweepOptions(serial=True)
    chunks = make_chunks(seed, n, sweep.chunk_size)
    p_arr = None if p is None else np.asarray(p, float)
    t0 = time.perf_counter()
    done = [0, 0]

    def arrived(_i, outcome):
        done[0] += outcome.count
        done[1] += len(outcome.index)
        if on_chunk:
            on_chunk(done[0], done[1])

    with open_sweep(sweep, len(chunks), say) as runner:
        ref = kernels if runner.in_process else kernel_ref(kernels)
        tasks = [SkipChunk(ref, c, lower, upper, p_arr, eps_p, grid, safety, max_steps, smax) for c in chunks]
        outcomes = runner.map(check_chunk, tasks, on_result=arrived)
        where = runner.where
    k = lower.size
    return SearchResult(
        n, np.concatenate([o.index for o in outcomes]) if outcomes else np.zeros(0, dtype=np.int64),
        np.concatenate([o.feasible for o in outcomes]) if outcomes else np.zeros((0, k)),
        sum(o.evaluations for o in outcomes), sum(o.gave_up for o in outcomes),
        sum(o.steps_sum for o in outcomes) / n if n else 0.0, max((o.steps_max for o in outcomes), default=0),
        time.perf_counter() - t0, sum(o.seconds for o in outcomes), sum(o.cpu_seconds for o in outcomes),
        len(chunks), where)


# ------------------------------------------------------------------ costs

def time_cost(kernels, p=None) -> Callable:
    """``H(σ)``: the time at rest ``t_g + t_s`` (``rest_time`` kernel) where the module has a
    stop phase, else ``t_g`` (``goal_time``)."""
    kernel = getattr(kernels, "rest_time", None) or kernels.goal_time
    return lambda sigma: kernel(sigma, p)[..., 0]


def effort_cost(kernels, p=None, points: int = 65) -> Callable:
    """``H(σ) = ∫_0^1 effort_density(λ, σ) dλ`` by Simpson's rule on ``points`` (odd) λ values."""
    if points < 3 or points % 2 == 0:
        raise ValueError("points must be odd and at least 3")
    lam = np.linspace(0.0, 1.0, points)
    w = np.ones(points)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    w /= 3.0 * (points - 1)

    def H(sigma):
        sigma = np.atleast_2d(sigma)
        out = np.empty(len(sigma))
        for start in range(0, len(sigma), CHUNK):
            dens = kernels.effort_density(lam[None, :, None], sigma[start:start + CHUNK, None, :], p)[..., 0]
            out[start:start + CHUNK] = dens @ w
        return out
    return H


def _cost_function(cost, kernels, p):
    if callable(cost):
        return cost
    if cost == "time":
        return time_cost(kernels, p)
    if cost == "effort":
        return effort_cost(kernels, p)
    raise ValueError(f"cost must be 'time', 'effort' or a callable H(sigma) -> (B,); got {cost!r}")


# ------------------------------------------------------------------ Algorithm 3

def local_optimization(kernels, start, cost: Callable, lower, upper, p=None, *, eps_g=1e-3, step=0.05,
                       backtrack=4, max_iterations=200, fd_step=1e-6, eps_p=1e-3, grid=257, safety=1.5,
                       max_steps=20000, smax=DEFAULT_SMAX):
    """Projected gradient descent of ``cost`` from the feasible ``start`` (Algorithm 3, lines 2–12).

    Returns ``(sigma*, H(sigma*), iterations, stop, history, checks)``.
    """
    lower, upper = _box(lower, upper)
    width = np.where(upper > lower, upper - lower, 1.0)
    fixed = upper <= lower
    u = (np.asarray(start, float) - lower) / width
    k = u.size
    eye = np.eye(k) * fd_step

    def sig(uu):
        return lower + np.clip(uu, 0.0, 1.0) * width

    def grad(uu):
        # central differences, one-sided at a face so every point stays in the box
        plus = np.clip(uu + eye, 0.0, 1.0)
        minus = np.clip(uu - eye, 0.0, 1.0)
        values = cost(np.vstack([sig(plus), sig(minus)]))
        span = (plus - minus).diagonal()
        g = (values[:k] - values[k:]) / np.where(span > 0, span, 1.0)
        g[fixed] = 0.0
        return g

    history = [sig(u)]
    h = float(cost(sig(u)[None])[0])
    checks = 0
    stop = "max_iterations"
    iterations = 0
    for _ in range(max_iterations):
        g = grad(u)
        projected = u - np.clip(u - g, 0.0, 1.0)
        if np.linalg.norm(projected) < eps_g:
            stop = "gradient"
            break
        gamma = step
        accepted = False
        for _attempt in range(backtrack + 1):
            trial = np.clip(u - gamma * g, 0.0, 1.0)
            check = adaptive_check(kernels, sig(trial), p, eps_p, grid=grid, safety=safety, max_steps=max_steps,
                                   smax=smax)
            checks += 1
            if check.feasible[0]:
                accepted = True
                break
            gamma /= 2.0
        if not accepted:
            stop = "constraint"
            break
        u = trial
        h = float(cost(sig(u)[None])[0])
        history.append(sig(u))
        iterations += 1
    return sig(u), h, iterations, stop, np.array(history), checks


# ------------------------------------------------------------------ SKIP

def skip(kernels, lower, upper, p=None, *, cost="time", seed: int = 0, options: SkipOptions | None = None,
         progress=None, sweep: SweepOptions | None = None, on_chunk: Callable | None = None,
         **overrides) -> SkipResult:
    """SKIP over the box ``[lower, upper]``: Algorithms 1, 2, 3 (module docstring).

    ``kernels``: a loaded numpy module with ``psi`` and ``dpsi_dlam`` (and ``goal_time`` /
    ``effort_density`` for the named costs); ``p``: the parameter vector (None: defaults);
    ``cost``: ``"time"``, ``"effort"`` or ``H(sigma (B, k)) → (B,)``; ``seed``: the sampler's
    seed (the result is a function of it, not of ``sweep``); ``options``/keyword
    ``overrides``: :class:`SkipOptions`; ``sweep``: where Algorithm 1's chunks run
    (:class:`gen.sweep.SweepOptions`; None: in this process, chunks of 10⁴); ``on_chunk(done,
    feasible)``: progress of Algorithm 1 (e.g. a :class:`gen.sweep.ProgressLine`).
    """
    opts = options or SkipOptions()
    if overrides:
        opts = SkipOptions(**{**opts.__dict__, **overrides})
    lower, upper = _box(lower, upper)
    H = _cost_function(cost, kernels, p)
    say = progress or (lambda message: None)
    say(f"feasibility search: {opts.n_samples} samples of the box" if opts.n_samples else
        f"feasibility search: N samples of the box (N from p_feasible = {opts.p_feasible:g})")
    t0 = time.perf_counter()
    search = feasibility_search(kernels, lower, upper, p, n_samples=opts.n_samples, p_max=opts.p_max,
                                p_feasible=opts.p_feasible, eps_p=opts.eps_p, seed=seed, grid=opts.slope_grid,
                                safety=opts.slope_safety, max_steps=opts.max_steps, smax=opts.smax, sweep=sweep,
                                on_chunk=on_chunk, say=say)
    t_search = time.perf_counter() - t0
    n = search.n_samples
    feasible = search.feasible
    stats = {"search_seconds": t_search, "checks_per_second": n / t_search if t_search > 0 else float("inf"),
             "psi_evaluations": search.evaluations, "mean_steps": search.mean_steps,
             "max_steps": search.max_steps, "gave_up": search.gave_up,
             "feasible_fraction": len(feasible) / n if n else 0.0, "chunks": search.chunks,
             "where": search.where, "worker_seconds": search.worker_seconds}
    if len(feasible) == 0:
        return SkipResult(False, f"no feasible point among {n} samples", None, None, None, None, n, 0,
                          feasible, np.zeros(0), stats=stats, seed=seed)
    costs = H(feasible)
    best = int(np.argmin(costs))
    say(f"{len(feasible)} of {n} samples feasible; local optimization from the best")
    t1 = time.perf_counter()
    sigma, h, iterations, stop, history, checks = local_optimization(
        kernels, feasible[best], H, lower, upper, p, eps_g=opts.eps_g, step=opts.step, backtrack=opts.backtrack,
        max_iterations=opts.max_iterations, fd_step=opts.fd_step, eps_p=opts.eps_p, grid=opts.slope_grid,
        safety=opts.slope_safety, max_steps=opts.max_steps, smax=opts.smax)
    stats.update(optimize_seconds=time.perf_counter() - t1, optimize_checks=checks,
                 total_seconds=time.perf_counter() - t0)
    message = (f"{len(feasible)} of {n} samples feasible; descent from H = {costs[best]:.6g} to {h:.6g} "
               f"in {iterations} steps, stopped by {stop}")
    return SkipResult(True, message, sigma, h, feasible[best].copy(), float(costs[best]), n, len(feasible),
                      feasible, costs, iterations, stop, history, stats, seed)


def dense_max(kernels, sigma, p=None, points: int = 10_000) -> np.ndarray:
    """``max_{λ, i} Ψ_i`` over ``points`` uniform λ in [0, 1], per sample (B,) — a check
    independent of the adaptive stepping (NaN counts as +inf)."""
    sigma = np.atleast_2d(np.asarray(sigma, float))
    lam = np.linspace(0.0, 1.0, points)[:, None]
    out = np.empty(len(sigma))
    for i, s in enumerate(sigma):
        values = kernels.psi(lam, s, p)
        out[i] = np.inf if not np.all(np.isfinite(values)) else values.max()
    return out
