"""Simulating throws on the generated ``throw`` kernels (numpy, scipy; no sympy).

A throw has three phases (README, "Throwing"):

1. held: until the holding finger opens at ``t_open`` the ball sits at ``y = start`` in the hand;
2. rolling: the ball rolls between the two fingers, ``(ẏ, ÿ) = rhs(t, x)``, until the first of
   the events — the normal force N reaches 0 from above (``normal force``), the ball reaches the
   fingertips ``y = finger_length`` (``fingertip``) or rolls back to the palm ``y = 0`` (``palm``,
   a failed throw); ``at opening`` when N ≤ 0 already when the finger opens; ``end of motion``
   when none happens before the arm motion ends (a failed throw);
3. flight: free flight under gravity from the ball's world state at release until it crosses
   the net's plane ``x = distance``.

Many throws (one per opening time) are integrated together: each trial's ODE runs in its own
time ``τ = t − t_open,i`` from the same start, so the batch is one smooth system for DOP853
(``scipy.integrate.solve_ivp``); each trial's first event is then found on the dense output —
a sign change on the integrator's steps (each cut in :data:`SUBSTEPS`), refined on the
interpolant, all trials at once, by regula falsi (Illinois) with interleaved bisection until the
bracket is :data:`EVENT_XTOL` seconds wide.

The seeded timing-noise trials (:func:`timing_trials`) run on the sweep layer
(:mod:`gen.sweep`): in chunks of whole seed blocks (:class:`TrialChunk`, :func:`trial_chunk`),
in this process, on a LocalCluster or on a dask.distributed scheduler, with the same trial
outcomes bit for bit in every case (tests/test_throw_sweep.py, tests/test_sweep_cluster.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from gen.sweep import (Chunk, KernelRef, SweepOptions, block_slices, draw_normal, kernel_ref, make_chunks,
                       open_sweep)

SUBSTEPS = 8           # sign checks per integrator step on the dense output
EVENT_XTOL = 1e-13     # the refined bracket's width on an event time [s]
MAX_REFINE, BISECT_EVERY = 200, 4
CHUNK = 256            # trials integrated together (one DOP853 system)
MAX_EVALUATIONS = 50_000  # per integration; a throw takes ~1200
RTOL, ATOL = 1e-11, 1e-13
CAUSES = ("normal force", "fingertip", "palm", "at opening", "end of motion")
RELEASED = ("normal force", "fingertip", "at opening")  # the causes that throw the ball


@dataclass(frozen=True)
class RollingModel:
    """What the rolling phase integrates: ``rhs(t, x)`` → (…, 2) = (ẏ, ÿ) and
    ``normal(t, x)`` → (…,) the normal force N, both batched over leading axes
    (``t`` (…, 1), ``x`` (…, 2))."""

    rhs: object
    normal: object


def kernel_model(k, p=None) -> RollingModel:
    """The rolling model of a generated throw module along its arm motion. One throw's
    right-hand side (``x`` (1, 2)) goes through the kernel's one-point path (on a compiled
    module its bound C call), which skips the batching a batch of one would pay for."""

    def rhs(t, x):
        if x.shape == (1, 2) and np.shape(t) == (1, 1):
            return k.rhs(t[0], x[0], p)[None]
        return k.rhs(t, x, p)

    return RollingModel(rhs, lambda t, x: k.contact_forces(t, x, p)[..., 2])


def fixed_hand_model(k, hand, p=None) -> RollingModel:
    """The rolling model for a hand motion constant in hand components (``hand``, 12 values:
    a′, ω′, ω̇′, g′), by the generic ``ball_in_hand`` kernel."""
    hand = np.asarray(hand, float)

    def rhs(t, x):
        return np.stack([x[..., 1], k.ball_in_hand(x, hand, p)[..., 0]], axis=-1)

    return RollingModel(rhs, lambda t, x: k.ball_in_hand(x, hand, p)[..., 3])


@dataclass(frozen=True)
class Rolled:
    """Per trial (n,): ``t_release`` [s] (nan for ``end of motion``), ``cause`` (:data:`CAUSES`),
    ``x_release`` (n, 2) the ball's (y, ẏ) then; ``sol``: the batched dense output in τ, states
    (y_0, ẏ_0, y_1, …) (a tuple of them, one per :data:`CHUNK` trials, for more trials)."""

    t_open: np.ndarray
    t_release: np.ndarray
    cause: tuple
    x_release: np.ndarray
    sol: object = field(repr=False, default=None)


def _first_crossings(values, direction):
    """Index j of the first grid interval [τ_j, τ_j+1] where each trial's event function changes
    sign in ``direction`` (−1: from > 0 to ≤ 0; +1: from < 0 to ≥ 0); -1 where none.
    ``values`` (n, T); returns (n,)."""
    a, b = values[:, :-1], values[:, 1:]
    cross = (a > 0) & (b <= 0) if direction < 0 else (a < 0) & (b >= 0)
    return np.where(cross.any(axis=1), cross.argmax(axis=1), -1)


def _refine(g, lo, hi, g_lo, g_hi):
    """Roots of ``g`` in the brackets [lo, hi] (one per trial, ``g`` vectorised over trials:
    ``g(idx, τ)`` for trial indices ``idx``), to :data:`EVENT_XTOL`: the Illinois variant of
    regula falsi with a bisection every :data:`BISECT_EVERY` steps, so that the bracket at least
    halves that often (a vectorised stand-in for Brent's method)."""
    a, b, fa, fb = (np.array(v, float) for v in (lo, hi, g_lo, g_hi))
    kept = np.zeros(len(a), int)  # +1: a kept last step, -1: b kept last step
    for step in range(MAX_REFINE):
        open_ = np.flatnonzero((b - a > EVENT_XTOL) & (fb != 0) & (fa != 0))
        if not len(open_):
            break
        A, B, FA, FB = a[open_], b[open_], fa[open_], fb[open_]
        secant = (A * FB - B * FA) / np.where(FB != FA, FB - FA, 1.0)
        bisect = (step % BISECT_EVERY == BISECT_EVERY - 1) | (FB == FA) | ~np.isfinite(secant)
        c = np.clip(np.where(bisect, 0.5 * (A + B), secant), A, B)
        fc = g(open_, c)
        left = np.sign(fc) == np.sign(FA)          # the root is in [c, B]
        a[open_] = np.where(left, c, A)
        fa[open_] = np.where(left, fc, np.where(kept[open_] == 1, 0.5 * FA, FA))
        b[open_] = np.where(left, B, c)
        fb[open_] = np.where(left, np.where(kept[open_] == -1, 0.5 * FB, FB), fc)
        kept[open_] = np.where(left, -1, 1)
        exact = fc == 0
        a[open_[exact]] = b[open_[exact]] = c[exact]
    return np.where(fa == 0, a, np.where(fb == 0, b, 0.5 * (a + b)))


def _grid(sol, end):
    steps = np.asarray(sol.ts, float)
    fine = [np.linspace(a, b, SUBSTEPS, endpoint=False) for a, b in zip(steps[:-1], steps[1:])]
    return np.unique(np.concatenate(fine + [[end]]))


def _integrate(fun, y0, end):
    """DOP853 on [0, end] with dense output. A non-finite derivative, or more than
    :data:`MAX_EVALUATIONS` evaluations (steps shrinking towards a singularity of the motion),
    raises FloatingPointError: scipy's step control would loop on NaN errors or crawl."""
    from scipy.integrate import solve_ivp

    count = [0]

    def checked(tau, z):
        count[0] += 1
        if count[0] > MAX_EVALUATIONS:
            raise FloatingPointError(f"the integration needs more than {MAX_EVALUATIONS} evaluations by "
                                     f"{tau:.6g} s into the phase (is the motion singular there?)")
        out = fun(tau, z)
        if not np.all(np.isfinite(out)):
            raise FloatingPointError(f"the equations of motion are not finite {tau:.6g} s into the phase "
                                     "(a joint motion or parameter outside its domain?)")
        return out

    result = solve_ivp(checked, (0.0, end), y0, method="DOP853", rtol=RTOL, atol=ATOL, dense_output=True)
    if result.status != 0:
        raise RuntimeError(f"the integration failed: {result.message}")
    return result.sol


def _states(sol, size, idx, tau):
    """Trial ``idx[i]``'s state at its own τ[i] from a batched dense output of ``size`` states
    per trial: (len(idx), size)."""
    values = sol(np.asarray(tau, float))                      # (n·size, len(idx))
    n = values.shape[0] // size
    return values.reshape(n, size, len(idx))[idx, :, np.arange(len(idx))]


def _chunks(n):
    return [np.arange(i, min(i + CHUNK, n)) for i in range(0, n, CHUNK)]


def roll(model: RollingModel, t_open, start: float, t_end: float, finger_length: float, v0: float = 0.0) -> Rolled:
    """The rolling phase of one throw per entry of ``t_open`` (n,), from ``(y, ẏ) = (start, v0)``
    at t_open until its first event (module docstring), at the latest ``t_end``. Trials are
    integrated :data:`CHUNK` at a time."""
    t_open = np.atleast_1d(np.asarray(t_open, float))
    if not float(t_end - t_open.max()) > 0:
        raise ValueError(f"the hand opens at or after the end of the motion ({t_open.max():g} >= {t_end:g})")
    parts = [_roll_chunk(model, t_open[idx], start, t_end, finger_length, v0) for idx in _chunks(len(t_open))]
    sols = tuple(part[3] for part in parts)
    return Rolled(t_open, np.concatenate([part[0] for part in parts]), sum((part[1] for part in parts), ()),
                  np.concatenate([part[2] for part in parts]), sols[0] if len(sols) == 1 else sols)


def _roll_chunk(model, t_open, start, t_end, finger_length, v0):
    n = len(t_open)
    x0 = np.array([start, v0], float)
    horizon = float(t_end - t_open.min())

    def fun(tau, z):
        return model.rhs((t_open + tau)[:, None], z.reshape(n, 2)).reshape(-1)

    sol = _integrate(fun, np.tile(x0, n), horizon)
    tau = _grid(sol, horizon)
    X = sol(tau).reshape(n, 2, len(tau)).transpose(0, 2, 1)          # (n, T, 2)
    window = tau[None, :] <= (t_end - t_open)[:, None]               # each trial's own motion
    normal = np.where(window, model.normal((t_open[:, None] + tau[None, :])[..., None], X), np.nan)
    y = np.where(window, X[..., 0], np.nan)

    def normal_at(idx, s):
        return model.normal((t_open[idx] + s)[:, None], _states(sol, 2, idx, s))

    def offset(level):
        return lambda idx, s: _states(sol, 2, idx, s)[:, 0] - level

    best = np.full(n, np.inf)
    cause = np.full(n, CAUSES.index("end of motion"))
    for values, direction, name, g in ((normal, -1, "normal force", normal_at),
                                       (y - finger_length, +1, "fingertip", offset(finger_length)),
                                       (y, -1, "palm", offset(0.0))):
        j = _first_crossings(np.nan_to_num(values, nan=-direction * np.inf), direction)
        idx = np.flatnonzero(j >= 0)
        if not len(idx):
            continue
        lo, hi = tau[j[idx]], tau[j[idx] + 1]
        root = _refine(lambda k, s, g=g, idx=idx: g(idx[k], s), lo, hi, values[idx, j[idx]], values[idx, j[idx] + 1])
        better = root < best[idx]
        best[idx[better]] = root[better]
        cause[idx[better]] = CAUSES.index(name)
    at_once = normal[:, 0] <= 0
    best[at_once], cause[at_once] = 0.0, CAUSES.index("at opening")
    found = np.isfinite(best)
    t_release = np.where(found, t_open + np.where(found, best, 0.0), np.nan)
    x_rel = np.full((n, 2), np.nan)
    idx = np.flatnonzero(found)
    if len(idx):
        x_rel[idx] = _states(sol, 2, idx, best[idx])
    return t_release, tuple(CAUSES[c] for c in cause), x_rel, sol


@dataclass(frozen=True)
class Flight:
    """Per trial (n,): ``t`` the time of flight to the plane (nan: never reaches it),
    ``position`` (n, 3) where it crosses, ``velocity`` (n, 3) then."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray


def fly(position, velocity, gravity, plane_x: float) -> Flight:
    """Free flight of each ball from ``position``, ``velocity`` (n, 3) under ``gravity`` (3,)
    until it crosses the plane ``x = plane_x`` moving in +x (integrated with DOP853, the
    crossing found on the dense output like the release, :data:`CHUNK` trials at a time)."""
    position, velocity = np.atleast_2d(position).astype(float), np.atleast_2d(velocity).astype(float)
    gravity = np.asarray(gravity, float)
    n = len(position)
    out_t = np.full(n, np.nan)
    out_p = np.full((n, 3), np.nan)
    out_v = np.full((n, 3), np.nan)
    gap = plane_x - position[:, 0]
    going = np.flatnonzero((velocity[:, 0] > 0) & (gap >= 0) & np.isfinite(gap))
    for part in _chunks(len(going)):
        idx = going[part]
        t, state = _fly_chunk(position[idx], velocity[idx], gravity, plane_x)
        out_t[idx], out_p[idx], out_v[idx] = t, state[:, :3], state[:, 3:]
    return Flight(out_t, out_p, out_v)


def _fly_chunk(position, velocity, gravity, plane_x):
    m = len(position)
    gap = plane_x - position[:, 0]
    # A horizon long enough for every trial: the x motion is unforced unless gravity has an x part.
    vx, gx = velocity[:, 0], gravity[0]
    reach = gap / vx if gx == 0 else (np.sqrt(np.maximum(vx ** 2 + 2 * gx * gap, 0.0)) - vx) / gx
    horizon = float(np.max(np.where(np.isfinite(reach) & (reach > 0), reach, 0.0))) * 1.25 + 1e-3
    z0 = np.concatenate([position, velocity], axis=1).reshape(-1)

    def fun(tau, z):
        z = z.reshape(m, 6)
        return np.concatenate([z[:, 3:], np.broadcast_to(gravity, (m, 3))], axis=1).reshape(-1)

    sol = _integrate(fun, z0, horizon)
    tau = _grid(sol, horizon)
    xs = sol(tau).reshape(m, 6, len(tau))[:, 0, :] - plane_x
    j = _first_crossings(xs, +1)
    t = np.full(m, np.nan)
    state = np.full((m, 6), np.nan)
    idx = np.flatnonzero(j >= 0)
    if len(idx):
        root = _refine(lambda k, s: _states(sol, 6, idx[k], s)[:, 0] - plane_x, tau[j[idx]], tau[j[idx] + 1],
                       xs[idx, j[idx]], xs[idx, j[idx] + 1])
        t[idx], state[idx] = root, _states(sol, 6, idx, root)
    return t, state


@dataclass(frozen=True)
class Throws:
    """One entry per trial: the rolling phase, the release state in the world frame
    (``position``, ``velocity`` (n, 3), ``spin`` (n,)), the flight and whether the ball went
    through the net (``hit``) and how far from its centre it crossed the plane (``miss``)."""

    rolled: Rolled
    position: np.ndarray
    velocity: np.ndarray
    spin: np.ndarray
    flight: Flight
    miss: np.ndarray
    hit: np.ndarray


def _target(k):
    target = k.THROW["target"]
    return target["distance"], target["height"], target["radius"]


def _gravity(k, p):
    values = dict(zip(k.PARAMS, np.asarray(p, float) if p is not None else k.PARAMS.values()))
    return np.array([0.0, -values["g"], 0.0])


def _land(k, p, rolled, world):
    distance, height, radius = _target(k)
    flight = fly(world[:, :3], world[:, 3:6], _gravity(k, p), distance)
    miss = np.hypot(flight.position[:, 1] - height, flight.position[:, 2])
    miss = np.where(np.isfinite(miss), miss, np.inf)
    return Throws(rolled, world[:, :3], world[:, 3:6], world[:, 6], flight, miss, miss <= radius)


def throws(k, t_open, p=None) -> Throws:
    """Throws of the module ``k``'s arm motion with the hand opening at each of ``t_open`` (n,)."""
    c = k.THROW
    rolled = roll(kernel_model(k, p), t_open, c["start"], c["duration"], c["finger_length"])
    world = np.full((len(rolled.t_open), 7), np.nan)
    ok = np.array([cause in RELEASED for cause in rolled.cause])
    if ok.any():
        world[ok] = k.ball_world(rolled.t_release[ok, None], rolled.x_release[ok], p)
    return _land(k, p, rolled, world)


def rigid_throws(k, t_open, p=None) -> Throws:
    """The baseline without rolling: the ball leaves the hand at ``t_open`` with the hand's
    velocity at its start position (no rolling phase)."""
    c = k.THROW
    t_open = np.atleast_1d(np.asarray(t_open, float))
    x = np.broadcast_to(np.array([c["start"], 0.0]), (len(t_open), 2))
    rolled = Rolled(t_open, t_open.copy(), ("at opening",) * len(t_open), np.array(x))
    return _land(k, p, rolled, k.ball_world(t_open[:, None], x, p))


def rigid_nominal(k, near: float, p=None, samples: int = 600) -> float | None:
    """The opening time of the rigid baseline that sends the ball through the net's centre: the
    root of (crossing height − net height) nearest ``near`` among ``samples`` evenly spaced
    opening times, refined by Brent's method (to 1e-9 s); None if no opening time crosses it."""
    from scipy.optimize import brentq

    c = k.THROW
    height = c["target"]["height"]
    t = np.linspace(0.0, c["duration"], samples, endpoint=False)

    def heights(times):
        return rigid_throws(k, times, p).flight.position[:, 1] - height

    h = heights(t)
    sign = np.flatnonzero(np.isfinite(h[:-1]) & np.isfinite(h[1:]) & (np.sign(h[:-1]) != np.sign(h[1:])))
    if not len(sign):
        return None
    j = sign[np.argmin(np.abs(t[sign] - near))]
    return float(brentq(lambda s: float(heights(np.array([s]))[0]), t[j], t[j + 1], xtol=1e-9))


def limits(k, p=None, samples: int = 4001) -> dict:
    """The end effector's largest speed and acceleration over [0, duration] (on ``samples``
    evenly spaced times) against the spec's limits."""
    c = k.THROW
    t = np.linspace(0.0, c["duration"], samples)
    pose = k.hand_pose(t[:, None], p)
    speed = np.hypot(pose[:, 3], pose[:, 4])
    accel = np.hypot(pose[:, 5], pose[:, 6])
    lim = c["limits"]
    return {"max_speed": float(speed.max()), "t_max_speed": float(t[speed.argmax()]),
            "max_acceleration": float(accel.max()), "t_max_acceleration": float(t[accel.argmax()]),
            "speed_limit": lim["speed"], "acceleration_limit": lim["acceleration"],
            "within": bool(speed.max() <= lim["speed"] and accel.max() <= lim["acceleration"])}


# -- the timing-noise trials, on the sweep layer ----------------------------------------------

@dataclass(frozen=True)
class Trials:
    """Per trial (n,), in trial order: ``t_open``, ``t_release`` (nan: not released),
    ``cause`` (indices into :data:`CAUSES`), ``height`` where the ball crosses the net's plane
    (nan: it does not), ``miss`` (inf: it does not), ``hit``. What a sweep's chunk sends back of
    its :class:`Throws` (no dense outputs)."""

    t_open: np.ndarray
    t_release: np.ndarray
    cause: np.ndarray
    height: np.ndarray
    miss: np.ndarray
    hit: np.ndarray

    @classmethod
    def of(cls, throws_: Throws) -> "Trials":
        r = throws_.rolled
        return cls(r.t_open, r.t_release, np.array([CAUSES.index(c) for c in r.cause], np.int8),
                   throws_.flight.position[:, 1], throws_.miss, throws_.hit)

    @classmethod
    def joined(cls, parts) -> "Trials":
        return cls(*(np.concatenate([getattr(part, name) for part in parts]) for name in
                     ("t_open", "t_release", "cause", "height", "miss", "hit")))

    @property
    def hit_rate(self) -> float:
        return float(self.hit.mean()) if len(self.hit) else 0.0

    def causes(self) -> dict:
        """Trials per cause, in the order of :data:`CAUSES`."""
        counts = np.bincount(self.cause, minlength=len(CAUSES))
        return {name: int(counts[i]) for i, name in enumerate(CAUSES)}


@dataclass(frozen=True)
class TrialChunk:
    """One task of the timing-noise trials: the throws of ``chunk``'s trials.

    ``kernels``: the loaded module (in this process) or a :class:`gen.sweep.KernelRef` (on a
    worker); ``p`` (n_p,) or None; ``sigma`` the noise's standard deviation [s]; ``t_open``
    the nominal opening time of the rolling throws, ``rigid_open`` that of the rigid baseline
    (None: none). Seeds and a few numbers, never trials."""

    kernels: object
    chunk: Chunk
    p: np.ndarray | None
    sigma: float
    t_open: float
    rigid_open: float | None


@dataclass(frozen=True)
class TrialOutcome:
    """What a chunk sends back: its first trial ``start``, ``count``, the ``noise`` (count,)
    and the :class:`Trials` of the rolling throws and of the rigid baseline (or None)."""

    start: int
    count: int
    noise: np.ndarray
    rolling: Trials
    rigid: Trials | None


def trial_chunk(task: TrialChunk) -> TrialOutcome:
    """The throws of one chunk of trials: trial i opens at ``t_open + sigma·z_i`` (and the rigid
    baseline at ``rigid_open + sigma·z_i``), clipped to the motion, with ``z`` the chunk's
    :func:`gen.sweep.draw_normal`. Each seed block's throws are integrated as one batch
    (:func:`gen.sweep.block_slices`; a block is smaller than :data:`CHUNK`), so a trial's
    outcome depends on its block alone, not on the chunk size or on where the chunk runs."""
    k = task.kernels.load() if isinstance(task.kernels, KernelRef) else task.kernels
    noise = task.sigma * draw_normal(task.chunk)
    last = k.THROW["duration"] * (1 - 1e-9)
    rolling, rigid = [], []
    for rows in block_slices(task.chunk):
        rolling.append(Trials.of(throws(k, np.clip(task.t_open + noise[rows], 0.0, last), task.p)))
        if task.rigid_open is not None:
            rigid.append(Trials.of(rigid_throws(k, np.clip(task.rigid_open + noise[rows], 0.0, last), task.p)))
    return TrialOutcome(task.chunk.start, task.chunk.count, noise, Trials.joined(rolling),
                        Trials.joined(rigid) if task.rigid_open is not None else None)


def timing_trials(k, trials: int, seed: int, sigma: float, p=None, rigid_open: float | None = None, *,
                  sweep: SweepOptions | None = None, on_chunk: Callable | None = None,
                  say: Callable | None = None):
    """``(noise (trials,), rolling Trials, rigid Trials or None)``: each throw's opening time is
    its nominal time plus seeded Gaussian noise of standard deviation ``sigma`` [s], clipped to
    the motion — the spec's opening time for the rolling throws, ``rigid_open`` (see
    :func:`rigid_nominal`) for the rigid baseline, with the same noise. Trial i's noise is
    ``sigma·z_i`` with ``z`` the sweep stream's standard normals (:mod:`gen.sweep.stream`:
    block i // 250 from ``SeedSequence(seed).spawn`` child b), so the trials are the same
    whatever ``sweep`` (None: in this process; else :class:`gen.sweep.SweepOptions`: serial, a
    LocalCluster, a scheduler, and the chunk size) says. ``on_chunk(done, hits)`` hears the
    trials done and the rolling hits so far as chunks arrive; ``say`` where the sweep runs."""
    if int(trials) != trials or trials < 1:
        raise ValueError(f"the number of trials must be a whole number >= 1; got {trials}")
    sweep = sweep or SweepOptions(serial=True)
    chunks = make_chunks(seed, trials, sweep.chunk_size)
    p_arr = None if p is None else np.asarray(p, float)
    done = [0, 0]

    def arrived(_i, outcome):
        done[0] += outcome.count
        done[1] += int(outcome.rolling.hit.sum())
        if on_chunk:
            on_chunk(done[0], done[1])

    with open_sweep(sweep, len(chunks), say) as runner:
        ref = k if runner.in_process else kernel_ref(k)
        tasks = [TrialChunk(ref, c, p_arr, float(sigma), float(k.THROW["open"]), rigid_open) for c in chunks]
        outcomes = runner.map(trial_chunk, tasks, on_result=arrived)
    noise = np.concatenate([o.noise for o in outcomes])
    rolling = Trials.joined([o.rolling for o in outcomes])
    rigid = None if rigid_open is None else Trials.joined([o.rigid for o in outcomes])
    return noise, rolling, rigid


# -- the report of `nhgen throw` -------------------------------------------------------------

SCHEMA = "nhgen.throw/1"
PAPER_HIT_RATE = 0.40  # Senoo, Namiki & Ishikawa: about 40 % of the throws went into the net


def _vector(v):
    return [float(x) for x in v]


def _release_json(throws_: Throws, i: int) -> dict:
    r = throws_.rolled
    out = {"t_open": float(r.t_open[i]), "cause": r.cause[i],
           "t_release": None if not np.isfinite(r.t_release[i]) else float(r.t_release[i])}
    if r.cause[i] in RELEASED:
        v = throws_.velocity[i]
        out.update({"y": float(r.x_release[i, 0]), "y_dot": float(r.x_release[i, 1]),
                    "position": _vector(throws_.position[i]), "velocity": _vector(v),
                    "speed": float(np.linalg.norm(v)), "angle_deg": float(np.degrees(np.arctan2(v[1], v[0]))),
                    "spin": float(throws_.spin[i])})
    f = throws_.flight
    out["landing"] = (None if not np.isfinite(f.t[i]) else
                      {"t_flight": float(f.t[i]), "t": float(r.t_release[i] + f.t[i]),
                       "position": _vector(f.position[i]), "miss": float(throws_.miss[i]), "hit": bool(throws_.hit[i])})
    return out


def _trials_json(noise, rolling: Trials, rigid: Trials | None, seed, sigma, rigid_open) -> dict:
    released = np.isfinite(rolling.t_release)
    out = {"n": int(len(noise)), "seed": int(seed), "timing_noise": float(sigma),
           "hits": int(rolling.hit.sum()), "hit_rate": rolling.hit_rate,
           "causes": rolling.causes(),
           "release_time_std": float(np.std(rolling.t_release[released])) if released.any() else None,
           "miss_median": float(np.median(rolling.miss)),
           "paper_hit_rate": PAPER_HIT_RATE}
    if rigid is not None:
        out["rigid"] = {"t_open": rigid_open, "hits": int(rigid.hit.sum()), "hit_rate": rigid.hit_rate,
                        "miss_median": float(np.median(rigid.miss))}
    else:
        out["rigid"] = None
    return out


def report(k, p=None, trials: int = 0, seed: int = 0, sigma: float = 0.0, spec: str | None = None, progress=None,
           *, sweep: SweepOptions | None = None, on_chunk: Callable | None = None):
    """``(data, lines, runs)``: the ``throw.json`` dictionary (schema :data:`SCHEMA`), the lines
    ``nhgen throw`` prints, and the simulated runs for the plot (``nominal`` Throws,
    ``rolling`` and ``rigid`` :class:`Trials`). The nominal throw opens at the spec's time;
    with ``trials`` > 0, that many more with seeded timing noise ``sigma`` (and the rigid
    baseline with the same noise), run by :func:`timing_trials` on ``sweep`` (None: in this
    process) with ``on_chunk`` hearing the progress. ``data`` does not depend on ``sweep``."""
    import time

    say = progress or (lambda message: None)
    c = k.THROW
    started = time.perf_counter()
    say("simulating the nominal throw")
    nominal = throws(k, [c["open"]], p)
    lim = limits(k, p)
    nominal_s = time.perf_counter() - started
    data = {"schema": SCHEMA, "spec": spec, "throw": {key: c[key] for key in ("open", "duration", "start",
                                                                            "finger_length", "target")},
            "nominal": _release_json(nominal, 0), "limits": lim}
    runs = {"nominal": nominal, "rolling": None, "rigid": None}
    r = nominal.rolled
    lines = [f"hand opens at t = {r.t_open[0]:.4f} s; " + (
        f"the ball leaves at t = {r.t_release[0]:.6f} s ({r.cause[0]}) after rolling "
        f"{1e3 * (r.x_release[0, 0] - c['start']):.1f} mm" if np.isfinite(r.t_release[0]) else
        f"the ball is not thrown ({r.cause[0]})")]
    if r.cause[0] in RELEASED:
        v, pos = nominal.velocity[0], nominal.position[0]
        lines.append(f"release: position ({pos[0]:.4f}, {pos[1]:.4f}) m, velocity ({v[0]:.4f}, {v[1]:.4f}) m/s "
                     f"= {np.hypot(v[0], v[1]):.4f} m/s at {np.degrees(np.arctan2(v[1], v[0])):.2f}° above "
                     f"horizontal, spin {nominal.spin[0]:.2f} rad/s")
        target = c["target"]
        if np.isfinite(nominal.flight.t[0]):
            hit = "hit" if nominal.hit[0] else "miss"
            lines.append(f"landing: crosses x = {target['distance']:g} m at t = "
                         f"{r.t_release[0] + nominal.flight.t[0]:.4f} s, height {nominal.flight.position[0, 1]:.4f} m: "
                         f"{1e3 * nominal.miss[0]:.1f} mm from the net's centre (radius {1e3 * target['radius']:.0f} mm): {hit}")
        else:
            lines.append(f"landing: the ball does not reach the plane x = {target['distance']:g} m")
    lines.append(f"limits: end-effector speed up to {lim['max_speed']:.3f} m/s (limit {lim['speed_limit']:g}), "
                 f"acceleration up to {lim['max_acceleration']:.2f} m/s² (limit {lim['acceleration_limit']:g}): "
                 + ("within" if lim["within"] else "EXCEEDED"))
    trials_s = None
    if trials > 0:
        say(f"simulating {trials} throws with timing noise σ = {1e3 * sigma:g} ms (seed {seed})")
        started = time.perf_counter()
        rigid_open = rigid_nominal(k, float(r.t_release[0]) if np.isfinite(r.t_release[0]) else c["open"], p)
        noise, rolling, rigid = timing_trials(k, trials, seed, sigma, p, rigid_open, sweep=sweep,
                                              on_chunk=on_chunk, say=say)
        trials_s = time.perf_counter() - started
        runs.update(rolling=rolling, rigid=rigid)
        data["trials"] = _trials_json(noise, rolling, rigid, seed, sigma, rigid_open)
        t = data["trials"]
        lines.append(f"trials: {trials} throws, opening time noise σ = {1e3 * sigma:g} ms (seed {seed}): "
                     f"{t['hits']} in the net ({100 * t['hit_rate']:.1f} %; the paper: about "
                     f"{100 * PAPER_HIT_RATE:.0f} %)")
        lines.append("        released by " + ", ".join(f"{name}: {n}" for name, n in t["causes"].items() if n))
        if rigid is not None:
            lines.append(f"rigid baseline (no rolling, the hand lets go at t = {rigid_open:.4f} s ± the same noise): "
                         f"{t['rigid']['hits']} in the net ({100 * t['rigid']['hit_rate']:.1f} %)")
        else:
            lines.append("rigid baseline: no opening time sends a rigidly held ball through the net's centre")
    else:
        data["trials"] = None
    data["timings"] = {"nominal_s": nominal_s, "trials_s": trials_s}
    return data, lines, runs


def plot_throw(k, runs, path, title: str, p=None) -> None:
    """The throw in the arm's plane (the hand's path, the ball rolling and flying, the net), the
    rolling phase (y and N over time) and, with trials, where the balls cross the net's plane."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .figures import save_figure

    c = k.THROW
    nominal = runs["nominal"]
    r = nominal.rolled
    target = c["target"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    ax = axes[0]
    t = np.linspace(0, c["duration"], 400)
    pose = k.hand_pose(t[:, None], p)
    ax.plot(pose[:, 0], pose[:, 1], color="0.5", lw=1, label="hand (end effector)")
    for s in np.linspace(0, c["duration"], 7):
        x, y, phi = k.hand_pose([s], p)[:3]
        ax.plot([x, x + c["finger_length"] * np.cos(phi)], [y, y + c["finger_length"] * np.sin(phi)], color="0.3", lw=2)
    if np.isfinite(r.t_release[0]):
        roll_t = np.linspace(r.t_open[0], r.t_release[0], 60)
        xs = r.sol((roll_t - r.t_open[0])).T
        ball = k.ball_world(roll_t[:, None], xs, p)
        ax.plot(ball[:, 0], ball[:, 1], color="C0", lw=2, label="ball rolling")
    if np.isfinite(nominal.flight.t[0]):
        tf = np.linspace(0, nominal.flight.t[0], 100)[:, None]
        g = _gravity(k, p)
        path_xy = nominal.position[0] + nominal.velocity[0] * tf + 0.5 * g * tf ** 2
        ax.plot(path_xy[:, 0], path_xy[:, 1], color="C1", lw=1.5, label="ball in flight")
    ax.plot([target["distance"]] * 2, [target["height"] - target["radius"], target["height"] + target["radius"]],
            color="C3", lw=4, label="net")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m] (up)")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(title, fontsize=9)

    ax = axes[1]
    end = r.t_release[0] if np.isfinite(r.t_release[0]) else c["duration"]
    ts = np.linspace(r.t_open[0], end, 200)
    xs = r.sol(ts - r.t_open[0]).T if r.sol is not None else np.tile([c["start"], 0.0], (len(ts), 1))
    normal = k.contact_forces(ts[:, None], xs, p)[:, 2]
    held = np.linspace(max(0.0, r.t_open[0] - 0.05), r.t_open[0], 50)
    held_n = k.contact_forces(held[:, None], np.array([c["start"], 0.0]), p)[:, 2]
    ax.plot(np.r_[held, ts], np.r_[held_n, normal], color="C3", label="normal force N [N]")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.axvline(r.t_open[0], color="0.6", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("N [N]")
    ax2 = ax.twinx()
    ax2.plot(np.r_[held, ts], 1e3 * np.r_[np.full(len(held), c["start"]), xs[:, 0]], color="C0", label="y [mm]")
    ax2.set_ylabel("y along the fingers [mm]")
    ax.set_title("held, then rolling until N = 0", fontsize=9)
    lines = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    ax.legend(lines, [h.get_label() for h in lines], fontsize=8, loc="upper left")

    ax = axes[2]
    if runs["rolling"] is not None:
        for name, run, color in (("rolling", runs["rolling"], "C0"), ("rigid", runs["rigid"], "C1")):
            if run is None:
                continue
            heights = run.height[np.isfinite(run.height)]
            ax.hist(heights - target["height"], bins=60, range=(-0.6, 0.6), alpha=0.6, color=color,
                    label=f"{name}: {100 * run.hit_rate:.1f} % in the net")
        ax.axvspan(-target["radius"], target["radius"], color="C3", alpha=0.15, label="net")
        ax.set_xlabel("height at the net's plane − net centre [m]")
        ax.set_ylabel("throws")
        ax.legend(fontsize=8)
        ax.set_title("timing noise trials", fontsize=9)
    else:
        ax.axis("off")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
