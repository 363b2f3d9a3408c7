"""The reconstruction study: explore → dead-reckon → fit over noise levels, seeds, degrees N and λ,
run on the sweep layer (:mod:`gen.sweep`).

One *exploration* (a task) is a simulated exploration of the spec's true object at one noise
level σ with one seed (:func:`gen.reconstruct.explore.explore`, the expensive part: the
rolling is integrated on the generated kernels), dead-reckoned into body-frame points
(:func:`gen.reconstruct.reckon.dead_reckon`), then fitted at every (N, λ) of the grid
(:func:`gen.reconstruct.fit.fit`, cheap beside the rolling): the exploration is never repeated
per (N, λ). Every fit is measured against the true object (:func:`measure`).

Seeds: ``numpy.random.SeedSequence(seed).spawn(seeds)`` gives one child per seed index j; the
exploration seed of index j is the child's first 32-bit state word (:func:`exploration_seeds`),
used at *every* noise level, so the levels of one seed roll the same path (common random
numbers: for the first run exactly; a further run's inputs follow the noise draws, so with
``runs > 1`` the path of σ = 0 differs from that of σ > 0 from the second run on). The
integer is written into each result row: ``nhgen explore SPEC --seed <explore_seed> --noise σ
--steps … --dt … --runs …`` then ``nhgen reconstruct`` reproduce that row's data and fit.

Where the explorations run: :func:`run_study` maps :class:`StudyChunk` s (``chunk_size``
consecutive explorations each; default 1) with :func:`study_chunk` on a
:class:`gen.sweep.SweepOptions` sweep — this process, a LocalCluster, or an existing
scheduler. A chunk carries the kernels as :class:`gen.sweep.KernelRef` (their module folder)
and a few numbers; it sends back rows of numbers. Each result depends on its exploration's
inputs alone, and every chunk computes on one BLAS thread (:mod:`.blas`), so any mode and
any chunk size give bit-identical rows (tests/test_reconstruct_study.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .blas import one_thread
from .explore import explore
from .fit import FitError, fit
from .harmonics import _norm, design_matrix, indices
from .reckon import dead_reckon
from .rotate import _nodes

__all__ = ["StudyGrid", "Exploration", "StudyChunk", "Row", "exploration_seeds", "explorations", "true_coefficients",
           "sphere_rms", "measure", "study_chunk", "run_study", "Study"]


@dataclass(frozen=True)
class StudyGrid:
    """What a study sweeps and holds fixed.

    ``noises`` (σ ≥ 0, length units, as ``nhgen explore --noise``), ``seeds`` (explorations per
    noise level), ``seed`` (the master seed of the SeedSequence), ``degrees`` (N), ``lambdas``
    (λ ≥ 0 or "gcv"), ``steps`` and ``dt`` (samples and their interval, shared by the ``runs``
    grasps), ``runs`` (1 to 3, as ``nhgen explore --runs``), ``r`` (the penalty exponent)."""

    noises: tuple
    seeds: int
    degrees: tuple
    lambdas: tuple
    steps: int
    dt: float = 0.001
    runs: int = 1
    r: float = 1.0
    seed: int = 0

    def __post_init__(self):
        if not self.noises or any(not (math.isfinite(s) and s >= 0) for s in self.noises):
            raise ValueError(f"noise levels must be finite numbers >= 0; got {self.noises}")
        if not self.degrees or any(int(n) != n or n < 0 for n in self.degrees):
            raise ValueError(f"degrees must be whole numbers >= 0; got {self.degrees}")
        if not self.lambdas or any(lam != "gcv" and not (math.isfinite(lam) and lam >= 0) for lam in self.lambdas):
            raise ValueError(f"lambdas must be numbers >= 0 or 'gcv'; got {self.lambdas}")
        if int(self.seeds) != self.seeds or self.seeds < 1:
            raise ValueError(f"seeds must be a whole number >= 1; got {self.seeds}")
        if self.steps < 2 * self.runs:
            raise ValueError(f"steps must be >= 2 per run ({2 * self.runs} for {self.runs} run(s)); got {self.steps}")

    @property
    def tasks(self) -> int:
        return len(self.noises) * self.seeds

    def as_dict(self) -> dict:
        return {"noises": list(self.noises), "seeds": self.seeds, "seed": self.seed, "degrees": list(self.degrees),
                "lambdas": list(self.lambdas), "steps": self.steps, "dt": self.dt, "runs": self.runs, "r": self.r}


@dataclass(frozen=True)
class Exploration:
    """One task: ``index`` in the study's order (noise-major), the noise level ``noise``
    (its position ``noise_index``), the seed index ``seed_index`` and its ``explore_seed``."""

    index: int
    noise_index: int
    noise: float
    seed_index: int
    explore_seed: int


def exploration_seeds(seed: int, count: int) -> list[int]:
    """The exploration seed of each seed index: the first 32-bit word of child j of
    ``SeedSequence(seed).spawn(count)`` (an int, so one row can be rerun by ``nhgen explore``)."""
    return [int(child.generate_state(1, np.uint32)[0]) for child in np.random.SeedSequence(int(seed)).spawn(count)]


def explorations(grid: StudyGrid) -> list[Exploration]:
    """The study's tasks: for each noise level (in the given order), each seed index."""
    seeds = exploration_seeds(grid.seed, grid.seeds)
    return [Exploration(i * grid.seeds + j, i, float(sigma), j, seeds[j])
            for i, sigma in enumerate(grid.noises) for j in range(grid.seeds)]


def true_coefficients(shape: dict) -> dict:
    """``{(l, s): f}`` of a spec's (or an exploration header's) object shape in the orthonormal
    harmonics with its ``scale`` folded in — the basis the fit's coefficients are in."""
    scale, normalization = float(shape.get("scale", 1)), shape.get("normalization", "orthonormal")
    out = {}
    for l, s, f in shape["coefficients"]:
        l, s, f = int(l), int(s), float(f)
        if normalization == "unnormalized":  # Y_ls = U_ls · (orthonormal Y_ls) / U_ls
            f = f / (_norm(l, abs(s)) * (math.sqrt(2.0) if s else 1.0))
        elif normalization != "orthonormal":
            raise ValueError(f"unknown harmonic normalization {normalization!r}")
        out[l, s] = out.get((l, s), 0.0) + scale * f
    return out


def sphere_rms(fitted: dict, truth: dict) -> float:
    """The RMS over the whole sphere (the mean over the unit sphere's area) of the radius
    difference Σ (f̂_ls − f_ls) Y_ls, by the product rule of :mod:`.rotate` (Gauss–Legendre
    in sin v × equispaced u) for degree max(N, N_true): exact for the squared difference
    (degree ≤ 2 max), so this is the whole-sphere error without sampling noise."""
    degree = max(l for l, _ in list(fitted) + list(truth))
    u, v, w = _nodes(degree)
    f = np.array([fitted.get(ls, 0.0) - truth.get(ls, 0.0) for ls in indices(degree)])
    diff = design_matrix(u, v, degree) @ f
    return float(np.sqrt(np.sum(w * diff * diff) / (4 * np.pi)))


def measure(F, truth: dict) -> dict:
    """A fit's errors against the true coefficients ``truth`` {(l, s): f} (orthonormal):
    ``coef_max`` and ``coef_rms`` over the fitted coefficients and the true ones the fit lacks
    (a true coefficient above N counts with its whole value), ``sphere_rms``
    (:func:`sphere_rms`), ``residual_rms`` (on the data), ``lambda_used`` (GCV's λ when asked),
    ``dof`` (effective parameters)."""
    fitted = F.as_dict()
    union = sorted(set(fitted) | {ls for ls, f in truth.items() if f != 0.0})
    err = np.array([fitted.get(ls, 0.0) - truth.get(ls, 0.0) for ls in union])
    return {"coef_max": float(np.abs(err).max()), "coef_rms": float(np.sqrt(np.mean(err * err))),
            "sphere_rms": sphere_rms(fitted, truth), "residual_rms": float(F.rms_residual),
            "lambda_used": float(F.lam), "dof": float(F.dof)}


@dataclass(frozen=True)
class Row:
    """One fit of one exploration: the exploration's keys, N and the λ asked for (a number or
    "gcv"), the :func:`measure` numbers (empty when the fit failed), the exploration's size and
    coverage, and ``note`` (why the fit or the exploration failed; "" when it did not)."""

    noise: float
    seed_index: int
    explore_seed: int
    degree: int
    lam: object
    values: dict = field(default_factory=dict)
    points: int = 0
    coverage: float | None = None
    reckon_rms: float | None = None  # dead reckoning: RMS body-point error against the simulation's truth
    note: str = ""


@dataclass(frozen=True)
class StudyChunk:
    """One sweep task: ``explorations`` (consecutive tasks of the study) of the object whose
    kernels are ``kernels`` (a loaded module in this process, a :class:`gen.sweep.KernelRef` on
    a worker), with the further grasps ``turned`` ((Q as nested tuples, kernels) per run after
    the first), the ``truth`` {(l, s): f} (orthonormal) and the ``grid``."""

    kernels: object
    turned: tuple
    truth: tuple
    grid: StudyGrid
    explorations: tuple


def _load(kernels):
    """A loaded module: ``kernels`` itself, or the module a :class:`gen.sweep.KernelRef` names."""
    from ..sweep import KernelRef

    return kernels.load() if isinstance(kernels, KernelRef) else kernels


def _explore_and_fit(k, turned, truth: dict, grid: StudyGrid, task: Exploration) -> list[Row]:
    keys = dict(noise=task.noise, seed_index=task.seed_index, explore_seed=task.explore_seed)
    try:
        arrays, header = explore(k, grid.steps, task.noise, task.explore_seed, dt=grid.dt, regrasps=turned)
    except (RuntimeError, ValueError) as err:  # the rolling gave up (near the chart's pole)
        note = f"exploration failed: {err}"
        return [Row(degree=N, lam=lam, note=note, **keys) for N in grid.degrees for lam in grid.lambdas]
    points = dead_reckon(arrays, header)
    reckon = points.drift["body_point_rms"] if points.drift else None
    rows = []
    for N in grid.degrees:
        for lam in grid.lambdas:
            try:
                F = fit(points.u, points.v, points.rho, N, lam, grid.r)
            except FitError as err:  # e.g. the coverage cannot determine a coefficient at this N
                rows.append(Row(degree=N, lam=lam, points=len(points.rho), reckon_rms=reckon, note=str(err), **keys))
                continue
            rows.append(Row(degree=N, lam=lam, values=measure(F, truth), points=F.k,
                            coverage=F.coverage["fraction"], reckon_rms=reckon, **keys))
    return rows


def study_chunk(task: StudyChunk) -> list[list[Row]]:
    """The rows of each exploration of ``task`` (a list per exploration, in its order), computed
    on one BLAS thread (:func:`.blas.one_thread`: the rounding of a dask worker's, wherever the
    chunk runs)."""
    k = _load(task.kernels)
    turned = [(np.array(Q, dtype=float), _load(kr)) for Q, kr in task.turned]
    truth = dict(task.truth)
    with one_thread():
        return [_explore_and_fit(k, turned, truth, task.grid, e) for e in task.explorations]


@dataclass
class Study:
    """A study's result: the ``grid``, the ``rows`` (per exploration in the study's order, then
    N, then λ, in the grid's orders), ``where`` it ran and the number of ``chunks``."""

    grid: StudyGrid
    truth: dict
    rows: list
    where: str = "this process"
    chunks: int = 0


def _best(rows) -> float | None:
    values = [r.values["sphere_rms"] for r in rows if r.values]
    return min(values) if values else None


def run_study(k, truth: dict, grid: StudyGrid, *, turned=(), sweep=None, chunk_size: int = 1,
              on_task: Callable | None = None, say: Callable | None = None) -> Study:
    """Run the study of ``grid`` on the object of kernels ``k`` (one plane finger, a radial
    object: as ``nhgen explore``) whose true coefficients are ``truth`` {(l, s): f}
    (orthonormal: :func:`true_coefficients`); ``turned`` the further grasps [(Q, kernels)]
    (``runs − 1`` of them; :func:`gen.reconstruct.rotate.turned_kernels`). ``sweep`` a
    :class:`gen.sweep.SweepOptions` (None: this process), ``chunk_size`` explorations per task.
    ``on_task(done, best)`` hears the explorations done and the smallest whole-sphere RMS error
    so far (None before any fit succeeded); ``say`` where the sweep runs."""
    from ..sweep import SweepOptions, kernel_ref, open_sweep

    if len(turned) != grid.runs - 1:
        raise ValueError(f"{grid.runs} run(s) need {grid.runs - 1} turned grasp(s); got {len(turned)}")
    if int(chunk_size) != chunk_size or chunk_size < 1:
        raise ValueError(f"chunk size must be a whole number of explorations >= 1; got {chunk_size}")
    tasks = explorations(grid)
    groups = [tuple(tasks[i:i + chunk_size]) for i in range(0, len(tasks), chunk_size)]
    sweep = sweep or SweepOptions(serial=True)
    truth_items = tuple(sorted(truth.items()))
    state = {"done": 0, "best": None}

    def arrived(_i, result):
        for rows in result:
            state["done"] += 1
            best = _best(rows)
            if best is not None and (state["best"] is None or best < state["best"]):
                state["best"] = best
        if on_task:
            on_task(state["done"], state["best"])

    with open_sweep(sweep, len(groups), say) as runner:
        ref = (lambda m: m) if runner.in_process else kernel_ref
        turned_ = tuple((tuple(map(tuple, np.asarray(Q, float).tolist())), ref(kr)) for Q, kr in turned)
        chunks = [StudyChunk(ref(k), turned_, truth_items, grid, group) for group in groups]
        results = runner.map(study_chunk, chunks, on_result=arrived)
    rows = [row for result in results for per_exploration in result for row in per_exploration]
    return Study(grid, dict(truth), rows, runner.where, len(groups))
