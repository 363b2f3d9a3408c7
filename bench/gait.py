"""Finger gaiting on examples/four_fingers_sphere.yaml: `python bench/gait.py [--all] [--replay]`.

The load average (``uptime``) is printed first; then, each against its baseline in the same run:

1. **Derivation of the extended stratified system** (eq. (14)) and of the CFS equations of its
   backward P. Hall coordinates, from the stratified system (built first, not timed). nhgen:
   ``gen.grasp.extended.extended_system`` (each soft finger's bracket [omega_x_i, omega_y_i]
   on its own five contact coordinates) and ``gen.grasp.kernels.finger_cfs`` (the CFS matrix
   of the free nilpotent algebra of order 2 on one finger's 4 generators, shared by the four
   fingers: their fields commute with each other's and with the pose's). Baselines, the
   same brackets and CFS equations without those shortcuts: the brackets by
   ``gen.lie.brackets.lie_bracket`` over the whole 31-dimensional state, and the CFS matrix of
   one free nilpotent algebra of order 2 on the fingers' 16 generators together (the pose split
   off: the strongest alternative) and on all 22 real generators of the extended system (no
   split). Each variant runs in a fresh process (no sympy cache shared), once; CPU seconds.
2. **Planning** (and simulating, with force closure, clearance and fingertip distances checked)
   the 60° turn about (−1, 1, 1) — target < 10 s — best of ``--repeats``, against the baseline
   planner in the same run: the same five steps with the flows of every finger realised by
   ``gen.planners.ls.realize_coordinates`` (eq. (11)'s bracket motions for every coordinate
   refined by Gauss–Newton, rolling and sliding flows interleaved: a lift for nearly every
   sliding flow), once. With ``--all`` also 180° about z and two full turns about x (nhgen's
   planner only, once each). ``--replay`` adds the replay of each plan's steps on the full
   stratum kernels (``vector_fields_<S>``, DOP853): its end must match the plan's.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "four_fingers_sphere.yaml"
CASES = {"60° about (-1,1,1)": ([-1, 1, 1], 60.0), "180° about z": ([0, 0, 1], 180.0),
         "720° about x": ([1, 0, 0], 720.0)}
TARGET_S = 10.0
DERIVATIONS = {
    "nhgen (own coordinates, CFS per finger m = 4)": "nhgen",
    "baseline: full-state brackets, CFS of the fingers together (m = 16)": "fingers",
    "baseline: full-state brackets, CFS of all real generators (m = 22)": "all",
}


def derive(variant: str):
    """(CPU seconds, wall seconds, CFS rows) of one derivation variant (module doc), in this process."""
    sys.path.insert(0, str(ROOT))
    import sympy

    from gen.grasp.extended import extended_system
    from gen.grasp.kernels import finger_cfs
    from gen.grasp.system import build_grasp_system
    from gen.lie.brackets import lie_bracket
    from gen.lie.cfs import cfs_matrix
    from gen.lie.hall import HallBasis
    from gen.spec import load_spec
    from gen.symbols import symbol

    spec = load_spec(EXAMPLE)
    gs = build_grasp_system(spec)
    models = {f.name: f.contact for f in spec.fingers}
    sympy.core.cache.clear_cache()
    began, began_cpu = time.perf_counter(), time.process_time()
    if variant == "nhgen":
        ext = extended_system(gs, spec)
        _, kernels = finger_cfs(ext, gs, models, lambda name, args, matrix, shape, doc: matrix)
        rows = sum(matrix.rows for matrix in kernels)
    else:
        for f in gs.fingers:
            if models[f] == "soft_finger":
                lie_bracket(gs.bottom.column(f"omega_x_{f}"), gs.bottom.column(f"omega_y_{f}"), gs.states)
        m = 4 * len(gs.fingers) + (6 if variant == "all" else 0)
        basis = HallBasis(m, 2)
        h = [symbol(f"h{i + 1}") for i in range(len(basis))]
        v = sympy.Matrix([symbol(f"v{i + 1}") for i in range(len(basis))])
        rows = (cfs_matrix(basis, h) * v).rows
    return time.process_time() - began_cpu, time.perf_counter() - began, rows


def replay(k, plan):
    """The plan's steps flowed one after the other on the stratum kernels: the final state."""
    from gen.planners.strata import flow, lift, stratum_field

    x = plan.x0.copy()
    for step in plan.steps:
        if step.kind in ("lift", "lower"):
            x = x + (step.duration if step.kind == "lift" else -step.duration) * lift(k, step.finger)(x)
        else:
            x = flow(stratum_field(k, step.stratum, step.inputs), x, step.duration, 1e-12, 1e-13)
    return x


def timed_plan(k, axis, degrees, repeats, realisation):
    from gen.planners.gait import plan_gait

    best, cpu, plan = float("inf"), float("inf"), None
    for _ in range(repeats):
        began, began_cpu = time.perf_counter(), time.process_time()
        plan = plan_gait(k, axis, np.radians(degrees), realisation=realisation)
        best = min(best, time.perf_counter() - began)
        cpu = min(cpu, time.process_time() - began_cpu)
    return best, cpu, plan


def describe(plan):
    lifts = sum(1 for step in plan.steps if step.kind == "lift")
    return (f"{plan.segments} segments, {len(plan.steps)} steps, {lifts} lifts, orientation error "
            f"{plan.orientation_error:.2g} rad, contact error {plan.contact_error:.2g} (along "
            f"{plan.contact_error_along:.2g}), worst margin {plan.worst_margin:.3f}, fingertips "
            f"{plan.fingertip_distance:.3g} apart")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--all", action="store_true", help="also 180° about z and two turns about x")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many plans of the 60° case")
    parser.add_argument("--replay", action="store_true", help="also replay each plan on the stratum kernels")
    parser.add_argument("--skip-derivation", action="store_true")
    args = parser.parse_args(argv)
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()), flush=True)
    if not args.skip_derivation:
        print("derivation of the extended system and its CFS equations (CPU s, fresh process each):", flush=True)
        context = multiprocessing.get_context("spawn")
        results = {}
        for name, variant in DERIVATIONS.items():
            with context.Pool(1) as pool:
                results[variant] = pool.apply(derive, (variant,))
            cpu, wall, rows = results[variant]
            ratio = "" if variant == "nhgen" else f"  ({cpu / results['nhgen'][0]:.1f}x nhgen)"
            print(f"  {name:>68}: {cpu:7.2f} s CPU ({wall:.2f} s wall), {rows} CFS rows{ratio}", flush=True)

    from gen.runtime import load_kernels

    k = load_kernels(ROOT / "generated" / "four_fingers_sphere")
    names = list(CASES) if args.all else list(CASES)[:1]
    ok = True
    print("planning (plan + simulation + checks):", flush=True)
    for n, name in enumerate(names):
        axis, degrees = CASES[name]
        best, cpu, plan = timed_plan(k, axis, degrees, args.repeats if n == 0 else 1, "grouped")
        line = f"  {name:>20}: {best:6.2f} s (CPU {cpu:.2f} s), {describe(plan)}"
        if n == 0:
            line += f" (target < {TARGET_S:g} s: {'met' if best < TARGET_S else 'MISSED'})"
            ok = best < TARGET_S
        print(line, flush=True)
        if n == 0:
            base, base_cpu, base_plan = timed_plan(k, axis, degrees, 1, "single")
            print(f"  {'baseline (LS realisation)':>20}: {base:6.2f} s (CPU {base_cpu:.2f} s), {describe(base_plan)}; "
                  f"baseline / nhgen {base / best:.2f} wall, {base_cpu / cpu:.2f} CPU", flush=True)
        if args.replay:
            began = time.perf_counter()
            end = replay(k, plan)
            print(f"  {'replay':>20}: {time.perf_counter() - began:6.2f} s, end off by "
                  f"{np.max(np.abs(end - plan.final)):.1g}", flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
