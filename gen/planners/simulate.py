"""Simulate a generated driftless system ``ẋ = G(x) u`` under given controls (numpy/scipy only).

    from gen.runtime import load_kernels
    from gen.planners import simulate
    k = load_kernels("generated/sphere_on_sphere")
    traj = simulate(k, x0, [(0.5, [1.0, 0.0]), (0.25, [0.0, -2.0])])
    traj.final                                   # (n,) state after 0.75 time units

Controls are either a list of piecewise-constant segments ``(duration, u)`` — ``u`` in
``k.INPUTS`` order, shape (m,) or (B, m) for a batch — executed in list order (the first
segment acts first), or a callable ``u(t) -> (m,)`` together with the total time ``T``.
Each segment is integrated separately with ``scipy.integrate.solve_ivp`` (DOP853 by
default), so the switching instants are hit exactly.

Kernels: any generated module (``gen.runtime.load_kernels`` or
``gen.runtime.planner_kernels``). A single initial state is integrated through kernels
bound to one point (``k.point`` of a compiled ``c`` module: preallocated buffers, the C
point entry, about a microsecond a call; for a numpy module an adapter with the same
interface), so the right-hand side, the feedback law and the margin events cost the
kernels' work, not numpy's per-call overhead on 5-vectors. A batch uses the batch kernels.

The singular set (chart poles, vanishing radii, a singular curvature sum …) is watched
through terminal events on ``k.domain_margins(x, p) − tol`` (tol = ``k.DOMAIN_TOLERANCE``
unless ``stop_margin`` is given): when a margin crosses it the integration stops and
:class:`PlannerSingularity` is raised, naming the time, the condition of
``k.DOMAIN_CONDITIONS`` and the state. No NaN is ever returned.
"""

from __future__ import annotations

import functools
import inspect
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["PlannerSingularity", "Trajectory", "simulate", "normalize_controls"]


class PlannerSingularity(ValueError):
    """A trajectory (simulated or nominal) reached the singular set of the generated system.

    Same base class (``ValueError``) as the generated modules' ``SingularityError``.

    Attributes:
        t: time (global, from the start of the controls / nominal path) where it happened.
        condition: the ``DOMAIN_CONDITIONS`` entry whose margin failed (or a description).
        condition_index: its index (``None`` when not a domain condition).
        state: the state there, shape (n,).
        batch_index: which initial state of a batch (``None`` for a single one).
        trajectory: the :class:`Trajectory` computed up to that time (``None`` if none).
    """

    def __init__(self, message, *, t=None, condition=None, condition_index=None, state=None,
                 batch_index=None, trajectory=None):
        super().__init__(message)
        self.t = t
        self.condition = condition
        self.condition_index = condition_index
        self.state = state
        self.batch_index = batch_index
        self.trajectory = trajectory



def _solve_ivp():
    """scipy's solve_ivp, imported when first integrating (importing gen.planners, as every
    `nhgen` command does to build its parser, should not cost scipy.integrate's import)."""
    from scipy.integrate import solve_ivp

    return solve_ivp


@dataclass
class Trajectory:
    """Result of :func:`simulate`.

    Attributes:
        t: (N,) accepted solver times, increasing, from 0 to the total duration; every
           segment break appears (twice: end of one segment, start of the next).
        x: (N, n) states at ``t`` — (N, B, n) for a batch of B initial states.
        segments: the control segments as integrated, ``[(duration, u)]`` in time order
           (``u`` an array (m,)/(B, m), or the callable for a callable control).
        final: (n,) (or (B, n)) state at the end.
        breaks: (len(segments) + 1,) segment start times and the final time.
        sol: with ``dense=True``, a callable ``sol(t) -> (n,)`` (or (B, n)) interpolating
           the solution anywhere in [0, breaks[-1]]; otherwise ``None``.
    """

    t: np.ndarray
    x: np.ndarray
    segments: list
    final: np.ndarray
    breaks: np.ndarray = field(default=None)
    sol: Callable | None = field(default=None, repr=False)

    @property
    def duration(self) -> float:
        return float(self.breaks[-1]) if self.breaks is not None and len(self.breaks) else 0.0


def _state_text(k, state) -> str:
    return ", ".join(f"{name}={value:.9g}" for name, value in zip(k.STATE, np.asarray(state).ravel()))


def normalize_controls(k, controls, T=None, width=None) -> list:
    """Check and normalise controls to a list ``[(duration, u)]``.

    ``controls``: list of ``(duration, u)`` (duration >= 0, ``u`` array-like (m,) or (B, m)
    in ``k.INPUTS`` order), or a callable ``u(t)`` (then ``T`` is the total time).
    Zero-length segments are kept (they are skipped when integrating).
    ``width``: the length of u when it is not ``len(k.INPUTS)`` (a feedback law's inputs).
    """
    m = len(k.INPUTS) if width is None else int(width)
    if callable(controls):
        if T is None or not np.isfinite(T) or T < 0:
            raise ValueError("a callable control needs its total time T >= 0")
        return [(float(T), controls)]
    out = []
    for j, item in enumerate(controls):
        try:
            duration, u = item
        except (TypeError, ValueError):
            raise ValueError(f"control segment {j} must be (duration, u); got {item!r}") from None
        duration = float(duration)
        if not np.isfinite(duration) or duration < 0:
            raise ValueError(f"control segment {j}: duration must be finite and >= 0; got {duration}")
        if callable(u):
            out.append((duration, u))
            continue
        u = np.asarray(u, dtype=float)
        if u.ndim == 0 or u.shape[-1] != m or not np.all(np.isfinite(u)):
            raise ValueError(f"control segment {j}: u must be finite with shape (..., {m}) "
                             f"(inputs {k.INPUTS}); got {u.shape}")
        out.append((duration, u))
    return out


class _NumpyPoint:
    """A numpy module's kernel bound to one point, with the interface of a compiled
    module's ``k.point(name, p)``: input buffers ``inputs`` (in argument order, the
    parameters excluded), ``out``, and ``run()`` → how many entries of ``out`` are not finite."""

    def __init__(self, k, name, sizes, p):
        self.inputs = tuple(np.zeros(size) for size in sizes)
        kernel = getattr(k, name)
        checked = "check" in inspect.signature(kernel).parameters
        self._call = functools.partial(kernel, *self.inputs, p, **({"check": False} if checked else {}))
        with np.errstate(all="ignore"):
            self.out = np.array(self._call(), dtype=float)

    def run(self):
        self.out[...] = self._call()
        return 0 if np.all(np.isfinite(self.out)) else int(np.count_nonzero(~np.isfinite(self.out)))


def bind_point(k, name, p=None):
    """Kernel ``name`` of ``k`` bound to one point (``x`` (n,), ``u`` (m,), ``p`` (P,) or None):
    ``k.point(name, p)`` when the module has it (the compiled ``c`` modules), else a
    :class:`_NumpyPoint` over the numpy kernel. The result is not thread-safe."""
    if callable(getattr(k, "point", None)):
        return k.point(name, p)
    n, m = len(k.STATE), len(getattr(k, "INPUTS", ()))
    sizes = {"rhs": (n, m)}.get(name, (n,))
    return _NumpyPoint(k, name, sizes, p)


class _Margins:
    """domain_margins(x) for the flattened batch — and their logarithmic rates along the
    current right-hand side — cached for the repeated event calls of one (t, y)."""

    BIAS = 1e-6  # rate events fire where d(log m)/dt crosses −BIAS·(1 + |f|): local minima

    def __init__(self, k, shape, p, tol, point=None):
        self.k, self.shape, self.p, self.tol = k, shape, p, tol
        self.rows = int(np.prod(shape[:-1], dtype=int)) if len(shape) > 1 else 1
        self.point = point               # domain_margins bound to one point (a single state)
        self.rhs = None                  # f(t, y) of the segment being integrated
        self.guard = {}                  # condition -> ignore rate events up to this time
        self._key, self._value = None, None
        self._rkey, self._rate = None, None

    def _eval(self, ys):
        """margins at flattened states ys (..., rows*n) → (..., rows, C), non-finite → −inf."""
        if self.point is not None and ys.ndim <= 2:
            margins = np.empty(ys.shape[:-1] + self.point.out.shape)
            for i, row in enumerate(ys.reshape(-1, ys.shape[-1])):
                self.point.inputs[0][...] = row
                bad = self.point.run()
                margins.reshape(-1, margins.shape[-1])[i] = self.point.out
            if bad or ys.ndim == 2:
                margins = np.where(np.isfinite(margins), margins, -np.inf)
            return margins.reshape(ys.shape[:-1] + (1, margins.shape[-1]))
        X = ys.reshape(ys.shape[:-1] + self.shape)
        margins = np.asarray(self.k.domain_margins(X, self.p), dtype=float)
        margins = np.where(np.isfinite(margins), margins, -np.inf)
        return margins.reshape(ys.shape[:-1] + (self.rows, margins.shape[-1]))

    def __call__(self, t, y):
        key = (t, y.tobytes())
        if key != self._key:
            self._key, self._value = key, self._eval(y)
            self._first = self._value[0].tolist() if self.rows == 1 else None
        return self._value

    def log_rate(self, t, y):
        """(rows, C): d(log m)/dt along ẏ = rhs(t, y) (central difference), plus the bias."""
        m = self(t, y)
        key = self._key  # the key object of m's (t, y): a new one whenever (t, y) changes
        if key is not self._rkey:
            try:
                f = np.asarray(self.rhs(t, y), dtype=float)
            except PlannerSingularity:
                f = np.full_like(y, np.nan)
            speed = float(np.max(np.abs(f))) if f.size else 0.0
            if not np.isfinite(speed) or speed == 0.0:
                rate = np.full(m.shape, np.inf)
            else:
                delta = 1e-7 * (1.0 + float(np.max(np.abs(y)))) / speed
                both = self._eval(np.stack([y + delta * f, y - delta * f]))
                with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                    rate = (both[0] - both[1]) / (2 * delta) / np.abs(m) + self.BIAS * (1 + speed)
                rate = np.where(np.isfinite(rate), rate, np.inf)
            self._rkey, self._rate = key, rate
        return self._rate

    def event(self, c):
        """Terminal: the smallest margin of condition c falls to tol."""
        def fn(t, y):
            value = self(t, y)
            return (self._first[c] if self._first is not None else float(np.min(value[:, c]))) - self.tol
        fn.terminal = True
        fn.direction = -1
        return fn

    def minimum(self, c):
        """Terminal: a local minimum of condition c's margin (its log-rate turns positive).

        Catches margins that touch zero without crossing it (``abs(det)``), which the
        ``margin − tol`` events cannot see between two solver steps.
        """
        def fn(t, y):
            if t <= self.guard.get(c, -np.inf):
                return 1.0
            b = 0 if self.rows == 1 else int(np.argmin(self(t, y)[:, c]))
            value = float(self.log_rate(t, y)[b, c])
            return value if np.isfinite(value) else 1.0
        fn.terminal = True
        fn.direction = 1
        return fn


def _point_rhs(R, u, law, L, finite, general):
    """f(t, y) of one state on the bound ``rhs`` R (and the bound feedback kernel L):
    copies y in, returns a copy of the result (solve_ivp keeps it). A control u(t) whose
    shape is not (m,) goes through ``general`` (the batch kernels' broadcasting)."""
    X, U = R.inputs
    out, run = R.out, R.run
    if law is None and not callable(u) and np.shape(u) == U.shape:
        U[...] = u

        def f(t, y):
            X[...] = y
            if run():
                finite(out, t, y)
            return out.copy()
        return f

    def f(t, y):
        w = np.asarray(u(t), dtype=float) if callable(u) else u
        if L is not None:
            if w.shape != L.out.shape[-1:]:
                return general(t, y)
            L.inputs[0][...] = y
            L.run()                      # a non-finite L(x) makes the rhs non-finite: seen below
            np.dot(L.out, w, out=U)
        elif law is not None:
            U[...] = np.einsum("...ij,...j->...i", law(y), w)
        elif w.shape == U.shape:
            U[...] = w
        else:
            return general(t, y)
        X[...] = y
        if run():
            finite(out, t, y)
        return out.copy()
    return f


def simulate(k, x0, controls, p=None, rtol=1e-11, atol=1e-12, dense=False, *, T=None,
             method="DOP853", stop_margin=None, max_step=np.inf, watch_minima=True, feedback=None,
             skip_conditions=()) -> Trajectory:
    """Integrate ``ẋ = k.rhs(x, u, p)`` from ``x0`` under ``controls``.

    Arguments:
        k: a generated kernel module, numpy or c (``gen.runtime.load_kernels``).
        x0: initial state, (n,) in ``k.STATE`` order, or (B, n) for a batch integrated together.
        controls: ``[(duration, u)]`` piecewise-constant segments, first segment first; ``u``
            (m,) in ``k.INPUTS`` order (or (B, m), or a callable ``u(t)`` of the global
            time); or a callable ``u(t)`` with ``T`` the total time.
        p: parameters in ``k.PARAMS`` order (None: defaults).
        rtol, atol: solve_ivp tolerances.
        dense: keep a dense interpolant (``Trajectory.sol``).
        T: total time, only for a callable ``controls``.
        method: solve_ivp method (DOP853, RK45, Radau, …).
        stop_margin: stop when a domain margin falls to this value (default
            ``k.DOMAIN_TOLERANCE``).
        watch_minima: also stop at local minima of a margin that reach ``stop_margin``
            (margins such as ``abs(det)`` touch zero without changing sign, so the plain
            ``margin − tol`` events would step over them); the integration is restarted
            at every harmless local minimum.
        feedback: a state-feedback input map ``L(x) -> (..., m, m')``: a callable, or the
            name of a kernel of ``k`` (``"input_map"``: evaluated bound to one point, like the
            right-hand side); the controls are then ``w`` (m',) and the system is driven by
            ``u = L(x) w`` (the triangular planner's ``ω = L(x) w``).
        skip_conditions: indices of ``DOMAIN_CONDITIONS`` not watched in this call (the
            triangular planner crosses the chart pole in the continued chart, §7.4).

    Returns:
        :class:`Trajectory`.

    Raises:
        PlannerSingularity: the trajectory reached the singular set (message names the
            time, the condition and the state); also if the solver fails.
    """
    x0 = np.asarray(x0, dtype=float)
    n = len(k.STATE)
    if x0.ndim not in (1, 2) or x0.shape[-1] != n:
        raise ValueError(f"x0 must have shape ({n},) or (B, {n}) (state {k.STATE}); got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be finite; got {x0}")
    batch = x0.ndim == 2
    shape = x0.shape
    # one state: the kernels bound to one point (see the module docstring)
    single = not batch and (p is None or np.ndim(p) == 1)
    law, law_point = feedback, None
    if isinstance(feedback, str):
        if feedback not in getattr(k, "KERNELS", ()):
            raise ValueError(f"feedback {feedback!r} is not a kernel of the module (KERNELS: {getattr(k, 'KERNELS', ())})")
        if single:
            law_point = bind_point(k, feedback, p)
        law = functools.partial(getattr(k, feedback), p=p, check=False)
    width = None
    if law is not None:
        width = np.shape(law(x0))[-1]
    segments = normalize_controls(k, controls, T, width)
    tol = float(getattr(k, "DOMAIN_TOLERANCE", 1e-9) if stop_margin is None else stop_margin)
    conditions = tuple(getattr(k, "DOMAIN_CONDITIONS", ()))
    rhs_point = bind_point(k, "rhs", p) if single else None
    margins = _Margins(k, shape, p, tol, bind_point(k, "domain_margins", p) if single and conditions else None)
    C = len(conditions)
    watched = [c for c in range(C) if c not in set(skip_conditions)]
    events = [margins.event(c) for c in watched]
    if watch_minima:
        events += [margins.minimum(c) for c in watched]

    ts, xs, sols = [np.zeros(1)], [x0.reshape(1, *shape)], []
    breaks = [0.0]

    def fail(t_global, y, c, j, t_local):
        state = y.reshape(shape)
        values = margins(t_global, y)[:, c]
        b = int(np.argmin(values))
        where = state[b] if batch else state
        traj = Trajectory(np.concatenate(ts), np.concatenate(xs), segments[:0 if j is None else j + 1],
                          state.copy(), np.array(breaks + [t_global]))
        lead = f"simulate: at t = {t_global:.9g}"
        if j is not None:
            lead += f" (segment {j}, {t_local:.6g} into it)"
        if batch:
            lead += f", batch index {b}"
        raise PlannerSingularity(
            f"{lead} the trajectory reaches the singular set: {conditions[c]} "
            f"(margin {values[b]:.3g} <= {tol:g}); state ({_state_text(k, where)})",
            t=t_global, condition=conditions[c], condition_index=c, state=where.copy(),
            batch_index=b if batch else None, trajectory=traj)

    y = x0.reshape(-1).copy()
    if conditions:
        bad = [b for b in np.argwhere(~(margins(0.0, y) > tol)) if b[1] in watched]
        if len(bad):
            fail(0.0, y, int(bad[0][1]), None, 0.0)

    t0 = 0.0
    for j, (duration, u) in enumerate(segments):
        if duration == 0:
            breaks.append(t0)
            continue

        def finite(out, t, yy, j=j):
            if not np.all(np.isfinite(out)):
                state = yy.reshape(shape)
                m = margins(t, yy)
                hint = ""
                if m.size:
                    b, c = np.unravel_index(int(np.argmin(m)), m.shape)
                    hint = f" (smallest margin: {conditions[c]}, {m[b, c]:.3g})"
                raise PlannerSingularity(
                    f"simulate: at t = {t:.9g} (segment {j}) the right-hand side is not finite{hint}; "
                    f"state ({_state_text(k, state[0] if batch else state)})",
                    t=t, state=state.copy())
            return out

        def drive(yy, w):
            if law is None:
                return w
            return np.einsum("...ij,...j->...i", law(yy), w)

        def general(t, yy, u=u, finite=finite):
            y2 = yy.reshape(shape)
            w = np.asarray(u(t), dtype=float) if callable(u) else u
            out = k.rhs(y2, drive(y2, w), p, check=False)
            return finite(out, t, yy).reshape(-1)

        f = general
        if rhs_point is not None:
            f = _point_rhs(rhs_point, u, law, law_point, finite, general)

        margins.rhs, margins.guard = f, {}
        margins._rkey = None           # rates belong to one right-hand side
        t_end, t_a = t0 + duration, t0
        while True:
            sol = _solve_ivp()(f, (t_a, t_end), y, method=method, rtol=rtol, atol=atol,
                            events=events or None, dense_output=dense, max_step=max_step)
            ts.append(sol.t)
            xs.append(sol.y.T.reshape(len(sol.t), *shape))
            if dense and sol.sol is not None:
                sols.append((t_a, float(sol.t[-1]), sol.sol))
            if sol.status == 1:
                hits = sorted((sol.t_events[e][0], e) for e in range(len(events)) if len(sol.t_events[e]))
                t_hit, e = hits[0]
                y_hit = sol.y_events[e][0]
                ts.append(np.array([t_hit]))
                xs.append(y_hit.reshape(1, *shape))
                c = watched[e % len(watched)]
                if e < len(watched) or np.min(margins(t_hit, y_hit)[:, c]) <= tol:
                    fail(t_hit, y_hit, c, j, t_hit - t0)
                # a harmless local minimum: continue from it
                margins.guard[c] = t_hit + 1e-12 * (1.0 + abs(t_hit))
                y, t_a = y_hit.copy(), t_hit
                if t_end - t_a <= 1e-15 * (1.0 + abs(t_end)):
                    break
                continue
            if sol.status != 0:
                state = sol.y[:, -1].reshape(shape)
                raise PlannerSingularity(
                    f"simulate: the integrator failed at t = {sol.t[-1]:.9g} (segment {j}): "
                    f"{sol.message}; state ({_state_text(k, state[0] if batch else state)})",
                    t=float(sol.t[-1]), state=state.copy())
            y = sol.y[:, -1].copy()
            break
        t0 = t_end
        breaks.append(t0)

    final = y.reshape(shape)
    t_all, x_all = np.concatenate(ts), np.concatenate(xs)
    dense_fn = None
    if dense:
        def dense_fn(t, _sols=tuple(sols), _x0=x0, _final=final):
            t = float(t)
            if not _sols:
                return _x0.copy()
            for lo, hi, s in _sols:
                if t <= hi:
                    return s(min(max(t, lo), hi)).reshape(shape)
            return _final.copy()
    return Trajectory(t_all, x_all, segments, final.copy(), np.array(breaks), dense_fn)
