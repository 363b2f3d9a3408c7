"""Simulated steps per second of the push_block task: `python bench/push.py [--repeats K]`.

Both methods run the same simulator (gen.planners.hybrid.simulate_task: the same PD law, the
same active-set logic, the same LCP solver) on the same model, examples/push_block.yaml;
they differ only in where the per-step quantities come from:

- (a) ``generated``: the committed numpy kernels of generated/push_block (step_matrix,
  step_vector, velocity_update, gaps, face_coordinates, hand, hand_jacobian, arm_gravity);
- (c) ``compiled C``: the same spec generated with ``--backend numpy,casadi,c`` into a
  temporary folder and loaded through gen.runtime.planner_kernels (ctypes; skipped, and said
  so, when no C compiler builds it);
- (b) ``lambdify`` baseline: ``sympy.lambdify(..., cse=True)`` of the same M, h, J, J̇ν,
  gaps, face coordinates and hand kinematics (gen.contactdyn.contact_model of the same spec),
  evaluated once per state (cached), with K = J M⁻¹ Jᵀ Δt, b = J ν + (J M⁻¹ (τ̄ − h) + J̇ν) Δt
  and ν⁺ = ν + Δt M⁻¹ (τ̄ − h + Jᵀ F) by ``numpy.linalg.solve`` each step.

The two trajectories are compared first (max |Δx| over every step must be < 1e-9; the modes
must be equal), then each method is timed as the best of ``--repeats`` whole runs (CPU time of
this process). The LCP solver's share is timed separately (the recorded per-step K, b re-solved).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout

import sympy  # noqa: E402

from gen.contactdyn import contact_model  # noqa: E402
from gen.pipeline import generate  # noqa: E402
from gen.planners import hybrid  # noqa: E402
from gen.planners.hybrid import simulate_task  # noqa: E402
from gen.planners.lcp import solve_contacts  # noqa: E402
from gen.runtime import load_kernels, planner_kernels  # noqa: E402
from gen.spec import load_spec  # noqa: E402

EXAMPLE = ROOT / "examples" / "push_block.yaml"
FOLDER = ROOT / "generated" / "push_block"


class LambdifyKernels:
    """The kernel functions simulate_task calls, from per-entry lambdified sympy (cse=True)."""

    def __init__(self, model, generated):
        for name in ("PARAMS", "CONTACTS", "CONTACT_KINDS", "MU", "FACE_LENGTH", "N_ARM", "DT", "Q_MIN", "Q_MAX",
                     "TAU_MIN", "TAU_MAX", "TASK"):
            setattr(self, name, getattr(generated, name))
        defs = dict(model.definitions)
        M = model.M.xreplace({s: e for s, e in defs.items() if s.name.startswith("Mq_")})
        args = list(model.xi) + list(model.nu) + list(model.params)
        self.N, self.n = model.N, model.n_arm
        exprs = [M, model.h, model.J, model.Jdot_nu, model.gaps, model.face, model.hand, model.hand_jacobian,
                 model.arm_gravity]
        self._f = sympy.lambdify(args, exprs, modules="numpy", cse=True)
        self._dt_index = list(model.params).index(model.dt)
        self._key = None

    def _eval(self, x, p):
        key = (x.tobytes(), p.tobytes())
        if key != self._key:
            M, h, J, Jd, gaps, face, hand, Jq, G = self._f(*x, *p)
            self._values = (np.array(M, float), np.array(h, float).ravel(), np.array(J, float),
                            np.array(Jd, float).ravel(), np.array(gaps, float).ravel(), np.array(face, float).ravel(),
                            np.array(hand, float).ravel(), np.array(Jq, float), np.array(G, float).ravel())
            self._key = key
        return self._values

    def step_matrix(self, x, p):
        M, _, J, *_ = self._eval(x, p)
        return J @ np.linalg.solve(M, J.T) * p[self._dt_index]

    def step_vector(self, x, u, p):
        M, h, J, Jd, *_ = self._eval(x, p)
        force = np.concatenate([u, np.zeros(self.N - self.n)]) - h
        return J @ x[self.N:] + (J @ np.linalg.solve(M, force) + Jd) * p[self._dt_index]

    def velocity_update(self, x, u, F, p):
        M, h, J, *_ = self._eval(x, p)
        force = np.concatenate([u, np.zeros(self.N - self.n)]) - h + J.T @ F
        return x[self.N:] + p[self._dt_index] * np.linalg.solve(M, force)

    def gaps(self, x, p):
        return self._eval(x, p)[4]

    def face_coordinates(self, x, p):
        return self._eval(x, p)[5]

    def contact_jacobian(self, x, p):
        return self._eval(x, p)[2]

    def hand(self, x, p):
        return self._eval(x, p)[6]

    def hand_jacobian(self, x, p):
        return self._eval(x, p)[7]

    def arm_gravity(self, x, p):
        return self._eval(x, p)[8]


def best_of(fn, repeats):
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.process_time()
        result = fn()
        best = min(best, time.process_time() - start)
    return best, result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--method", choices=("lemke", "pgs"), default="lemke")
    args = parser.parse_args(argv)
    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    k = load_kernels(FOLDER)
    start = time.process_time()
    baseline = LambdifyKernels(contact_model(load_spec(EXAMPLE).contact), k)
    setup = time.process_time() - start
    a = simulate_task(k, method=args.method)
    b = simulate_task(baseline, method=args.method)
    compiled, why = None, ""
    with tempfile.TemporaryDirectory() as tmp:
        try:
            files = generate(EXAMPLE, backends=("numpy", "casadi", "c")).files
            folder = Path(tmp) / "push_block"
            folder.mkdir()
            for name, text in files.items():
                (folder / name).write_text(text, encoding="utf-8")
            compiled = planner_kernels(folder, "c").module
        except Exception as err:  # no compiler, no build: the row says why
            why = f"{type(err).__name__}: {err}"
        if compiled is not None:
            c = simulate_task(compiled, method=args.method)
            diff_c = float(np.max(np.abs(a.x - c.x))) if a.x.shape == c.x.shape else float("inf")
            if diff_c > 1e-9 or a.modes != c.modes:
                why, compiled = f"INVALID: compiled trajectory differs (max |Δx| = {diff_c:.3g})", None
            else:
                t_c, _ = best_of(lambda: simulate_task(compiled, method=args.method), args.repeats)
    diff = float(np.max(np.abs(a.x - b.x))) if a.x.shape == b.x.shape else float("inf")
    if diff > 1e-9 or a.modes != b.modes:
        print(f"INVALID: the two trajectories differ (max |Δx| = {diff:.3g}, modes equal: {a.modes == b.modes})")
        return 1
    steps = len(a.modes)
    t_gen, _ = best_of(lambda: simulate_task(k, method=args.method), args.repeats)
    t_lam, _ = best_of(lambda: simulate_task(baseline, method=args.method), args.repeats)
    # the solver's share: the LCPs of one run, recorded, then solved again on their own
    problems = []

    def recording(K, bb, mu, method, **options):
        problems.append((K, bb, mu))
        return solve_contacts(K, bb, mu, method, **options)

    hybrid.solve_contacts = recording
    try:
        simulate_task(k, method=args.method)
    finally:
        hybrid.solve_contacts = solve_contacts
    t_lcp, _ = best_of(lambda: [solve_contacts(K, bb, mu, args.method) for K, bb, mu in problems], args.repeats)
    sizes = sorted({len(mu) for _, _, mu in problems})
    print(f"load: {load}")
    print(f"push_block, {steps} steps of {k.PARAMS['dt']:g} s, LCP solver {args.method}; trajectories agree "
          f"(max |Δx| = {diff:.2g}); best of {args.repeats} runs, CPU time")
    print(f"  (a) generated numpy kernels : {t_gen:.3f} s  {steps / t_gen:8.0f} steps/s")
    print(f"  (b) lambdify(cse=True)      : {t_lam:.3f} s  {steps / t_lam:8.0f} steps/s  "
          f"(+ {setup:.2f} s to derive and lambdify)")
    if compiled is not None:
        print(f"  (c) generated compiled C    : {t_c:.3f} s  {steps / t_c:8.0f} steps/s")
    else:
        print(f"  (c) generated compiled C    : not measured ({why})")
    print(f"  ratio (a)/(b) steps/s       : {t_lam / t_gen:.2f}x")
    if compiled is not None:
        print(f"  ratio (c)/(b) steps/s       : {t_lam / t_c:.2f}x")
    print(f"  LCP solves alone            : {t_lcp:.3f} s  ({100 * t_lcp / t_gen:.0f}% of (a); {len(problems)} LCPs "
          f"of {', '.join(map(str, sizes))} contacts)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
