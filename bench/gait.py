"""Gait planning time on the generated four-finger kernels: `python bench/gait.py [--all]`.

Plans (and simulates, with force closure checked) the 60° turn about (−1, 1, 1) of
examples/four_fingers_sphere.yaml — target < 10 s — and with ``--all`` also 180° about z and
two full turns about x. Each line: wall and process CPU time (best of ``--repeats``), segments,
steps, lifts, orientation error, contact-coordinate error at the goal and along the way, worst
force-closure margin. Baseline, in the same run: replaying the plan's steps on the full stratum kernels
(``vector_fields_<S>`` over the whole state, DOP853 at the planner's tolerances) — the cost of
simulating the plan alone, with no planning, closure or clearance work; its end must match
the plan's. The load average is printed first.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from gen.planners.gait import plan_gait  # noqa: E402
from gen.planners.strata import flow, lift, stratum_field  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = {"60° about (-1,1,1)": ([-1, 1, 1], 60.0), "180° about z": ([0, 0, 1], 180.0),
         "720° about x": ([1, 0, 0], 720.0)}
TARGET_S = 10.0


def replay(k, plan):
    """The plan's steps flowed one after the other on the stratum kernels: the final state."""
    x = plan.x0.copy()
    for step in plan.steps:
        if step.kind in ("lift", "lower"):
            x = x + (step.duration if step.kind == "lift" else -step.duration) * lift(k, step.finger)(x)
        else:
            x = flow(stratum_field(k, step.stratum, step.inputs), x, step.duration, 1e-12, 1e-13)
    return x


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--all", action="store_true", help="also 180° about z and two turns about x")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    k = load_kernels(ROOT / "generated" / "four_fingers_sphere")
    names = list(CASES) if args.all else list(CASES)[:1]
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()), flush=True)
    ok = True
    for name in names:
        axis, degrees = CASES[name]
        best, cpu, plan = float("inf"), float("inf"), None
        for _ in range(args.repeats if name == names[0] else 1):
            began, began_cpu = time.perf_counter(), time.process_time()
            plan = plan_gait(k, axis, np.radians(degrees))
            best = min(best, time.perf_counter() - began)
            cpu = min(cpu, time.process_time() - began_cpu)
        began = time.perf_counter()
        end = replay(k, plan)
        base = time.perf_counter() - began
        lifts = sum(1 for step in plan.steps if step.kind == "lift")
        line = (f"{name:>20}: {best:6.2f} s (CPU {cpu:.2f} s), {plan.segments} segments, {len(plan.steps)} steps, {lifts} lifts, "
                f"orientation error {plan.orientation_error:.2g} rad, contact error {plan.contact_error:.2g} "
                f"(along {plan.contact_error_along:.2g}), worst margin {plan.worst_margin:.3f}; "
                f"baseline replay {base:.2f} s (plan/replay {best / base:.2f}, replay end off by "
                f"{np.max(np.abs(end - plan.final)):.1g})")
        if name == names[0]:
            line += f" (target < {TARGET_S:g} s: {'met' if best < TARGET_S else 'MISSED'})"
            ok = best < TARGET_S
        print(line, flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
