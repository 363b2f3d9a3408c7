"""Planning times on the generated kernels, numpy against the compiled C ones: `python bench/planning.py`.

One run, one machine, the same generated kernels: every example is generated with the numpy
and c backends into a temporary folder (the numpy output is the one in generated/), the
C library built (or found) in the user's cache. Compiled kernels run on one thread
(``set_threads(1)``): numpy's kernels are single-threaded too.

1. Single-point overheads (µs a call, best of 5 × 20 000): the C point entry timed inside C
   by a small driver (the floor: the kernel's own work), a raw ctypes call of it on
   preallocated buffers, a bound kernel ``k.point(kernel)`` (``run()`` on its buffers, and
   ``ev(x, u)`` copying the arguments in), the ordinary wrapper on 1-D arguments
   (``check=False``), and the numpy kernel.
2. The plans, on numpy and on C, with their phases:
   * triangular (Bicchi et al. 1995, harmonic_on_plane, Remark 1-A, 12 intervals): the dense
     root search (``plan_triangular(simulate=False)``), the independent simulation
     (``simulate_plan``) and the whole ``plan_triangular``; the old search (121
     Levenberg–Marquardt starts, ``search="grid-lm"``) on numpy alongside (issue 10);
   * Lafferriere–Sussmann steering of chained_form (exact, one pass), sphere_on_sphere and
     sphere_on_plane (0.3 rad in every coordinate, iterated): the whole ``steer_ls`` and, of
     it, the final simulation of the plan.
   Each figure is the best of 3 (the grid-lm search once); the ratio is numpy ÷ C. "error"
   is the endpoint error of the plan's independent simulation.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shlex
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from gen.emit import write_tree_atomic  # noqa: E402
from gen.pipeline import generate  # noqa: E402
from gen.planners.ls import steer_ls  # noqa: E402
from gen.planners.simulate import simulate  # noqa: E402
from gen.planners.triangular import plan_triangular, simulate_plan  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("harmonic_on_plane", "sphere_on_sphere", "sphere_on_plane", "chained_form")
TRI = (np.array([0, 0, -np.pi / 4, np.pi / 4, 0]), np.array([2, 1, np.pi / 4, -np.pi / 4, 0]))
START = np.array([0.1, -0.2, 0.15, 0.3, 0.0])
LS_CASES = (("chained_form", np.zeros(4), np.array([1.0, 0.5, -0.5, 0.3])),
            ("sphere_on_sphere", START, START + 0.3), ("sphere_on_plane", START, START + 0.3))

# Times the point entry inside C: no Python, no ctypes; the kernel's own work per call.
DRIVER = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
typedef int (*point2)(const double *, const double *, double *);
typedef int (*point3)(const double *, const double *, const double *, double *);
int main(int argc, char **argv)
{
    void *lib = dlopen(argv[1], RTLD_NOW);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    void *f = dlsym(lib, argv[2]);
    int nargs = atoi(argv[3]);
    long calls = atol(argv[4]);
    double a[64] = {0}, b[64] = {0}, c[64] = {0}, out[256];
    for (int i = 0; i < 64; i++) { a[i] = 0.1 + 0.05 * i; b[i] = 0.3 - 0.02 * i; c[i] = 0.5 + 0.1 * i; }
    double best = 1e30, sink = 0;
    for (int rep = 0; rep < 5; rep++) {
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (long i = 0; i < calls; i++) {
            a[0] += 1e-12;  /* a dependency the compiler cannot hoist */
            if (nargs == 2) ((point2)f)(a, c, out); else ((point3)f)(a, b, c, out);
            sink += out[0];
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double s = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
        if (s < best) best = s;
    }
    printf("%.6f %g\n", 1e6 * best / calls, sink);
    return 0;
}
"""


def best_of(fn, repeats=3):
    best, result = float("inf"), None
    for _ in range(repeats):
        began = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - began)
    return best, result


def per_call(fn, number=20000):
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6


def c_floor(ck, kernel, nargs, build_dir):
    """µs a call of nhgen_<name>_<kernel>_point timed inside C, or None if the driver does not build."""
    source, exe = build_dir / "driver.c", build_dir / "driver"
    if not exe.exists():
        source.write_text(DRIVER, encoding="utf-8")
        cc = shlex.split(os.environ.get("CC") or "cc")
        if subprocess.run(cc + ["-O2", "-o", str(exe), str(source), "-ldl"], capture_output=True).returncode:
            return None
    run = subprocess.run([str(exe), ck.BUILD_INFO["path"], f"nhgen_{ck._NAME}_{kernel}_point", str(nargs),
                          "200000"], capture_output=True, text=True)
    return float(run.stdout.split()[0]) if run.returncode == 0 else None


def overheads(folders, build_dir):
    rows = []
    for name, kernel in (("harmonic_on_plane", "rhs"), ("sphere_on_sphere", "rhs"), ("sphere_on_sphere", "domain_margins")):
        nk, ck = (load_kernels(folders[name], b) for b in ("numpy", "c"))
        x = START.copy()
        u = np.array([0.3, -0.2])
        args = (x, u) if kernel == "rhs" else (x,)
        p = np.array(tuple(nk.PARAMS.values()), float)
        out = np.empty(ck.point(kernel).out.shape)
        raw = getattr(ctypes.PyDLL(ck.BUILD_INFO["path"]), f"nhgen_{ck._NAME}_{kernel}_point")
        raw.restype = ctypes.c_int
        pointers = [ctypes.c_void_p(a.ctypes.data) for a in (*args, p, out)]
        ev = ck.point(kernel)
        for buffer, a in zip(ev.inputs, args):
            buffer[...] = a
        extra = {"check": False} if kernel == "rhs" else {}
        numpy_fn, c_fn = getattr(nk, kernel), getattr(ck, kernel)
        assert np.array_equal(ev(*args), c_fn(*args, **extra)) and np.allclose(ev(*args), numpy_fn(*args, **extra),
                                                                                  rtol=1e-13, atol=1e-13)
        rows.append((f"{name} {kernel}", {
            "C work (driver)": c_floor(ck, kernel, len(pointers) - 1, build_dir),
            "raw ctypes": per_call(lambda: raw(*pointers)),
            "ev.run()": per_call(ev.run),
            "ev(x[, u])": per_call(lambda: ev(*args)),
            "wrapper 1-D": per_call(lambda: c_fn(*args, **extra)),
            "numpy kernel": per_call(lambda: numpy_fn(*args, **extra), number=2000),
        }))
    return rows


def triangular_rows(folders):
    rows = []
    x0, xf = TRI
    for backend in ("numpy", "c"):
        k = load_kernels(folders["harmonic_on_plane"], backend)
        getattr(k, "set_threads", lambda n: None)(1)
        search, plan = best_of(lambda: plan_triangular(k, x0, xf, T=1.0, simulate=False))
        sim, _ = best_of(lambda: simulate_plan(k, x0, plan))
        total, full = best_of(lambda: plan_triangular(k, x0, xf, T=1.0))
        rows.append((backend, search, sim, total, full))
    k = load_kernels(folders["harmonic_on_plane"], "numpy")
    old, old_plan = best_of(lambda: plan_triangular(k, x0, xf, T=1.0, search="grid-lm", simulate=False), repeats=1)
    return rows, (old, old_plan)


def ls_rows(folders):
    rows = []
    for name, a, b in LS_CASES:
        for backend in ("numpy", "c"):
            k = load_kernels(folders[name], backend)
            getattr(k, "set_threads", lambda n: None)(1)
            total, result = best_of(lambda: steer_ls(k, a, b))
            sim, _ = best_of(lambda: simulate(k, a, result.controls, rtol=1e-12, atol=1e-13))  # as steer_ls
            rows.append((name, backend, total, sim, result))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="nhgen-bench-planning-") as tmp:
        tmp = Path(tmp)
        folders = {}
        for name in EXAMPLES:
            generated = generate(ROOT / "examples" / f"{name}.yaml", ("numpy", "c"))
            write_tree_atomic(tmp / name, generated.files)
            folders[name] = tmp / name
            ck = load_kernels(folders[name], "c")
            if not ck.compiled():
                sys.exit(f"bench/planning.py: the C kernels of {name} did not build: {ck.BUILD_ERROR}")
        (tmp / "build").mkdir()
        print(f"uptime: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")

        print("\n1. single-point calls, µs a call (overhead = figure − C work)")
        for label, figures in overheads(folders, tmp / "build"):
            floor = figures["C work (driver)"]
            cells = "  ".join(f"{key} {value:.3f}" + (f" (+{value - floor:.3f})" if floor is not None and key not in
                                                      ("C work (driver)", "numpy kernel") else "")
                              for key, value in figures.items() if value is not None)
            print(f"  {label:34s} {cells}")

        print("\n2a. triangular plan, harmonic_on_plane, Remark 1-A (one thread), seconds")
        (tri, (old, old_plan)) = triangular_rows(folders)
        print(f"  {'kernels':8s} {'search':>8s} {'simulation':>11s} {'plan_triangular':>16s}  {'roots':>5s} "
              f"{'Σ|λ|':>8s} {'error':>9s}")
        for backend, search, sim, total, plan in tri:
            print(f"  {backend:8s} {search:8.3f} {sim:11.3f} {total:16.3f}  {plan.roots_found:5d} "
                  f"{np.sum(np.abs(plan.lambdas)):8.4f} {plan.final_error:9.1e}")
        (_, ns, nsim, nt, _), (_, cs, csim, ct, _) = tri
        print(f"  {'ratio':8s} {ns / cs:7.2f}× {nsim / csim:10.2f}× {nt / ct:15.2f}×  (numpy ÷ C)")
        print(f"  old search (grid-lm, numpy): {old:.2f} s, {old_plan.roots_found} root(s), "
              f"Σ|λ| {np.sum(np.abs(old_plan.lambdas)):.2f} — {old / ct:.0f}× the compiled plan_triangular")

        print("\n2b. Lafferriere–Sussmann steering (one thread), seconds")
        print(f"  {'system':18s} {'kernels':8s} {'steer_ls':>9s} {'of it: final simulation':>24s}  "
              f"{'passes':>6s} {'waypoints':>9s} {'error':>9s}")
        ls = ls_rows(folders)
        for name, backend, total, sim, result in ls:
            print(f"  {name:18s} {backend:8s} {total:9.3f} {sim:24.3f}  {result.iterations:6d} "
                  f"{result.subdivisions:9d} {result.error:9.1e}")
        for i in range(0, len(ls), 2):
            (name, _, nt, nsim, _), (_, _, ct, csim, _) = ls[i], ls[i + 1]
            print(f"  {name:18s} {'ratio':8s} {nt / ct:8.2f}× {nsim / csim:23.2f}×  (numpy ÷ C)")
        print(f"\nuptime: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")


if __name__ == "__main__":
    main()
