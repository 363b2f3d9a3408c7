"""Simulated steps per second of the push_block task: `python bench/push.py [--repeats K]`.

All methods run the same simulator (gen.planners.hybrid.simulate_task: the same PD law, the
same active-set logic, the same LCP solver, K, b and ν⁺ formed by the same small products)
on the same model, examples/push_block.yaml; they differ only in where the per-state blocks
(``step_blocks``: M⁻¹, h, J, J̇ν, gaps, face coordinates, hand kinematics) come from:

- (a) ``generated``: the committed numpy kernels of generated/push_block, one fused
  ``step_blocks`` call per state;
- (a') the same numpy module's nine separate kernels per state (mass_matrix inverted by
  numpy, bias, contact_jacobian, jdot_nu, gaps, face_coordinates, hand, hand_jacobian,
  arm_gravity): what one call a step saves;
- (c) ``compiled C``: the same spec generated with ``--backend numpy,casadi,c`` into a
  temporary folder and loaded through gen.runtime.planner_kernels (ctypes, ``step_blocks``
  bound to one point through ``k.point``; skipped, and said so, when no C compiler builds it);
- (b) ``lambdify`` baseline: ``sympy.lambdify(..., cse=True)`` of the same 78 entries
  (gen.contactdyn.contact_model of the same spec, M⁻¹'s named entries substituted),
  evaluated on the state's floats, once per state.

The trajectories are compared first (max |Δx| over every step must be < 1e-9; the modes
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
    """``step_blocks`` (and the constants simulate_task reads) from one lambdified sympy
    list of the blocks' entries (cse=True), in the generated module's STEP_BLOCKS order."""

    def __init__(self, model, generated):
        for name in ("PARAMS", "CONTACTS", "CONTACT_KINDS", "MU", "FACE_LENGTH", "N_ARM", "DT", "Q_MIN", "Q_MAX",
                     "TAU_MIN", "TAU_MAX", "TASK", "STEP_BLOCKS"):
            setattr(self, name, getattr(generated, name))
        Minv = model.Minv
        for s, e in reversed(model.definitions):  # Mqi_* in terms of Mq_*, then Mq_* in terms of q
            Minv = Minv.xreplace({s: e})
        blocks = {"Minv": Minv, "h": model.h, "J": model.J, "Jdot_nu": model.Jdot_nu, "gaps": model.gaps,
                  "face": model.face, "hand": model.hand, "hand_jacobian": model.hand_jacobian,
                  "arm_gravity": model.arm_gravity}
        entries = []
        for name, shape in self.STEP_BLOCKS:
            matrix = blocks[name]
            entries += [matrix[i, j] for i in range(matrix.rows) for j in range(matrix.cols)]
        args = list(model.xi) + list(model.nu) + list(model.params)
        self._f = sympy.lambdify(args, entries, modules="numpy", cse=True)

    def step_blocks(self, x, p):
        return np.array(self._f(*x.tolist(), *p.tolist()), float)


class SingleKernels:
    """A generated numpy module with ``step_blocks`` assembled from its nine separate kernels."""

    def __init__(self, k):
        self._k = k

    def __getattr__(self, name):
        return getattr(self._k, name)

    def step_blocks(self, x, p):
        k = self._k
        parts = [np.linalg.inv(k.mass_matrix(x, p)), k.bias(x, p), k.contact_jacobian(x, p), k.jdot_nu(x, p),
                 k.gaps(x, p), k.face_coordinates(x, p), k.hand(x, p), k.hand_jacobian(x, p), k.arm_gravity(x, p)]
        return np.concatenate([np.ravel(a) for a in parts])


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
    single = SingleKernels(k)
    a = simulate_task(k, method=args.method)
    b = simulate_task(baseline, method=args.method)
    a1 = simulate_task(single, method=args.method)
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
    for name, other in (("lambdify", b), ("nine-kernel", a1)):
        diff = float(np.max(np.abs(a.x - other.x))) if a.x.shape == other.x.shape else float("inf")
        if diff > 1e-9 or a.modes != other.modes:
            print(f"INVALID: the {name} trajectory differs (max |Δx| = {diff:.3g}, modes equal: "
                  f"{a.modes == other.modes})")
            return 1
    diff = float(np.max(np.abs(a.x - b.x)))
    steps = len(a.modes)
    t_gen, _ = best_of(lambda: simulate_task(k, method=args.method), args.repeats)
    t_lam, _ = best_of(lambda: simulate_task(baseline, method=args.method), args.repeats)
    t_single, _ = best_of(lambda: simulate_task(single, method=args.method), args.repeats)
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
    print(f"  (a') numpy, nine kernels    : {t_single:.3f} s  {steps / t_single:8.0f} steps/s")
    print(f"  (b) lambdify(cse=True)      : {t_lam:.3f} s  {steps / t_lam:8.0f} steps/s  "
          f"(+ {setup:.2f} s to derive and lambdify)")
    if compiled is not None:
        print(f"  (c) generated compiled C    : {t_c:.3f} s  {steps / t_c:8.0f} steps/s")
    else:
        print(f"  (c) generated compiled C    : not measured ({why})")
    print(f"  ratio (a)/(b) steps/s       : {t_lam / t_gen:.2f}x")
    print(f"  ratio (a')/(b) steps/s      : {t_lam / t_single:.2f}x")
    if compiled is not None:
        print(f"  ratio (c)/(b) steps/s       : {t_lam / t_c:.2f}x")
    print(f"  LCP solves alone            : {t_lcp:.3f} s  ({100 * t_lcp / t_gen:.0f}% of (a); {len(problems)} LCPs "
          f"of {', '.join(map(str, sizes))} contacts)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
