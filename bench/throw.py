"""Simulated throws per second: `python bench/throw.py [--trials N] [--baseline-trials M]`.

examples/throw_ball.yaml's throw with the hand's opening time perturbed by seeded Gaussian
noise (σ = 5 ms, seed 0): each throw is held until it opens, rolls until the normal force
reaches zero (or the fingertips, or the palm), then flies to the net's plane.

- (a) nhgen: ``gen.planners.throw.throws`` on the generated numpy kernels
  (generated/throw_ball/): all N throws in one DOP853 integration (each in its own time since
  its opening), the events on the dense output, the flights batched the same way;
- (a') the same functions one throw at a time (N calls with one opening time each);
- (b) baseline: the same ODE and events from the same sympy model (``gen.throw``'s derivation,
  definitions substituted) through ``sympy.lambdify(..., "numpy", cse=True)``, integrated one
  throw at a time with ``scipy.integrate.solve_ivp`` (DOP853, the same tolerances) and its
  terminal events (scipy root-finds them on each step's dense output), the release state and
  the flight to the net's plane the same way (an event at x = distance).

Before anything is compared the release times of (a) and (b) must agree to 1e-8 s and the
hits must be the same on the baseline's throws. After one warm-up call each, times are best of
3 ((a') one run), (a') and (b) on the first M throws (M ≤ N); throws per second = throws / time.
Prints the load (``uptime``) before and after.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout

import sympy  # noqa: E402

from gen.planners import throw as T  # noqa: E402
from gen.planners.throw import ATOL, RTOL  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402
from gen.spec import load_spec  # noqa: E402
from gen.symbols import symbol  # noqa: E402
from gen.throw import throw_module  # noqa: E402

EXAMPLE = ROOT / "examples" / "throw_ball.yaml"
FOLDER = ROOT / "generated" / "throw_ball"
SIGMA, SEED = 0.005, 0


def _substituted(kernel):
    """The kernel's outputs with its definitions substituted (plain expressions of its arguments)."""
    expr = sympy.Matrix(kernel.output)
    for s, e in reversed(kernel.definitions):
        expr = expr.xreplace({s: e})
    return expr


def lambdified(module):
    """Scalar numpy functions of (t, y, y_dot, *p) from the module's sympy model: rhs (2),
    contact_forces (3), ball_world (7)."""
    kernels = {kern.name: kern for kern in module.kernels}
    t, y, yd = symbol("t"), symbol("y"), symbol("y_dot")
    params = [symbol(n) for n in module.params]
    out = {}
    for name in ("rhs", "contact_forces", "ball_world"):
        expr = _substituted(kernels[name])
        out[name] = sympy.lambdify([t, y, yd, *params], list(expr), "numpy", cse=True)
    return out


def baseline_throw(f, p, c, t_open):
    """One throw by solve_ivp with scipy's own events; returns (t_release, cause, hit)."""
    from scipy.integrate import solve_ivp

    rhs, forces, world = f["rhs"], f["contact_forces"], f["ball_world"]

    def fun(t, z):
        return rhs(t, z[0], z[1], *p)

    def normal(t, z):
        return forces(t, z[0], z[1], *p)[2]

    def tip(t, z):
        return z[0] - c["finger_length"]

    def palm(t, z):
        return z[0]

    for event, direction in ((normal, -1), (tip, 1), (palm, -1)):
        event.terminal, event.direction = True, direction
    z0 = [c["start"], 0.0]
    if normal(t_open, z0) <= 0:
        t_rel, z_rel, cause = t_open, z0, "at opening"
    else:
        sol = solve_ivp(fun, (t_open, c["duration"]), z0, method="DOP853", rtol=RTOL, atol=ATOL,
                        events=(normal, tip, palm))
        hits = [(ev[0], i) for i, ev in enumerate(sol.t_events) if len(ev)]
        if not hits:
            return math.nan, "end of motion", False
        t_rel, i = min(hits)
        z_rel = sol.y_events[i][0]
        cause = ("normal force", "fingertip", "palm")[i]
        if cause == "palm":
            return t_rel, cause, False
    state = world(t_rel, z_rel[0], z_rel[1], *p)
    pos, vel = np.array(state[:3], float), np.array(state[3:6], float)
    g = np.array([0.0, -p[list(T_PARAMS).index("g")], 0.0])
    target = c["target"]
    if vel[0] <= 0:
        return t_rel, cause, False

    def plane(s, z):
        return z[0] - target["distance"]

    plane.terminal, plane.direction = True, 1
    flight = solve_ivp(lambda s, z: np.r_[z[3:], g], (0.0, 10.0), np.r_[pos, vel], method="DOP853",
                       rtol=RTOL, atol=ATOL, events=plane)
    if not len(flight.t_events[0]):
        return t_rel, cause, False
    landing = flight.y_events[0][0]
    miss = math.hypot(landing[1] - target["height"], landing[2])
    return t_rel, cause, miss <= target["radius"]


T_PARAMS: dict = {}


def best_of(fn, repeats=3):
    best, result = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("--baseline-trials", type=int, default=100)
    args = parser.parse_args(argv)
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    print(f"cpus: {os.cpu_count()}, numpy {np.__version__}, sympy {sympy.__version__}")
    k = load_kernels(FOLDER)
    c = k.THROW
    T_PARAMS.update(k.PARAMS)
    p = list(k.PARAMS.values())
    noise = SIGMA * np.random.default_rng(SEED).standard_normal(args.trials)
    t_open = np.clip(c["open"] + noise, 0.0, c["duration"] * (1 - 1e-9))

    start = time.perf_counter()
    module = throw_module(load_spec(EXAMPLE), "0" * 64)
    f = lambdified(module)
    setup = time.perf_counter() - start
    m = min(args.baseline_trials, args.trials)
    baseline_throw(f, p, c, t_open[0])  # warm-up: first calls of the lambdified functions, scipy imports
    T.throws(k, t_open[:2])
    base_time, base = best_of(lambda: [baseline_throw(f, p, c, t) for t in t_open[:m]])
    ours_time, ours = best_of(lambda: T.throws(k, t_open))
    single_time, _ = best_of(lambda: [T.throws(k, [t]) for t in t_open[:m]], 1)

    t_base = np.array([b[0] for b in base])
    agree = np.nanmax(np.abs(t_base - ours.rolled.t_release[:m]))
    same_cause = all(b[1] == a for b, a in zip(base, ours.rolled.cause[:m]))
    same_hits = all(b[2] == bool(a) for b, a in zip(base, ours.hit[:m]))
    print(f"agreement on {m} throws: max |Δ t_release| = {agree:.2e} s, same causes: {same_cause}, "
          f"same hits: {same_hits}")
    if not (agree < 1e-8 and same_cause and same_hits):
        print("INVALID: the baseline and nhgen disagree; no ratio")
        return 1
    rate_ours = args.trials / ours_time
    rate_single = m / single_time
    rate_base = m / base_time
    print(f"(a)  nhgen batched, {args.trials} throws: {ours_time:.3f} s = {rate_ours:,.0f} throws/s "
          f"(hit rate {ours.hit.mean():.3f})")
    print(f"(a') nhgen one at a time, {m} throws: {single_time:.3f} s = {rate_single:,.1f} throws/s")
    print(f"(b)  lambdify(cse=True) + solve_ivp per throw, {m} throws: {base_time:.3f} s = {rate_base:,.1f} throws/s "
          f"(lambdify setup {setup:.1f} s, not counted)")
    print(f"ratios: (a)/(b) = {rate_ours / rate_base:.1f}x, (a')/(b) = {rate_single / rate_base:.1f}x")
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
