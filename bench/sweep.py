"""SKIP's Algorithm 1 at scale through gen.sweep: `python bench/sweep.py [-n N] [--chunk-size C] [--backend c]`.

N samples of the example's box Σ (examples/planar3r_regrasp.yaml) drawn and checked (adaptive
check, ε_p = 1e-3, SKIP's defaults but for the slope bound, ``--smax grid`` by default) on its kernels — the committed numpy ones of
generated/planar3r_regrasp/ (default), or with ``--backend c`` the compiled ones: the example
generated with the numpy and c backends into a temporary folder (generated/ has no c output)
and its C library built (or found in the build cache) before anything is timed; ``--kernels
DIR`` names another generated folder instead. Three ways, in the same run:

- (s) serial: every chunk in this process (no dask);
- (2) a LocalCluster of 2 worker processes, 1 thread each;
- (1) a LocalCluster of 1 worker: the same work as (s) plus everything dask adds (task
  submission, pickling of the tasks and results, the scheduler's round trips, the kernels
  loaded on the worker) — *the scheduling overhead* is ``(t1 − ts)/ts`` in wall time, and
  the same in CPU seconds (this process plus the workers' processes, ``process_time``),
  which other jobs on a shared machine disturb less; "in chunks" is the CPU time of the
  computing thread inside the chunks only (``thread_time``), so the difference is dask's.

Both clusters are started (and their workers made to load the kernels, by a one-chunk
warm-up sweep) before the clock runs; the start-up time is printed apart. ``--repeats R``
runs R rounds of (s), (2), (1) in turn and takes the best of each, so slow drifts of a
shared machine's load hit the three alike. All three runs must give
bit-identical feasible sets (checked). Targets (issue 15): ts/t2 ≥ 1.7 and overhead ≤ 5 %.

The slope bound is ``--smax grid`` (1.5 × the largest |∂Ψ/∂λ| on 257 λ, one batched kernel
call) unless ``--smax certified`` is asked for: the certified bound runs the emitted
``dpsi_dlam`` on intervals in numpy (gen/planners/interval.py) whatever the backend, at about
12 ms of CPU a sample here against 0.24 ms for a whole grid check on the compiled kernels,
so at N = 10⁶ it would take hours per configuration. What is measured is the sweep layer's
scaling (the same chunks, serially and on the clusters), which either bound exercises alike.

On the compiled kernels every way computes on one thread: the serial run's module is set to
one thread (``set_threads(1)``; its batch kernels default to all cores) and each worker keeps
its kernels to one (:mod:`gen.sweep.kernels`), so (2) against (s) is two cores against one.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout
EXAMPLE = ROOT / "examples" / "planar3r_regrasp.yaml"

from gen.emit import write_tree_atomic  # noqa: E402
from gen.pipeline import generate  # noqa: E402
from gen.planners.skip import feasibility_search  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402
from gen.spec import load_spec  # noqa: E402
from gen.sweep import BLOCK, SweepOptions, local_cluster  # noqa: E402


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=10).stdout.strip()
    except OSError:
        return "uptime unavailable: load " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def run(k, box, n, seed, sweep, smax, client=None):
    """(wall s, CPU s of this process + of the workers' processes, result)."""
    workers_before = client.run(time.process_time) if client else {}
    cpu, began = time.process_time(), time.perf_counter()
    r = feasibility_search(k, box.lower, box.upper, n_samples=n, seed=seed, sweep=sweep, smax=smax)
    wall, cpu = time.perf_counter() - began, time.process_time() - cpu
    if client:
        after = client.run(time.process_time)
        cpu += sum(after[w] - workers_before[w] for w in after if w in workers_before)
    return wall, cpu, r


def kernels(folder, backend, scratch: Path):
    """The loaded kernels: ``folder``'s ``backend`` output; for ``c`` without a folder, the
    example generated with numpy + c into ``scratch`` (seconds, printed). A c module whose
    library does not build stops the bench (no silent numpy fallback)."""
    if folder is None and backend == "c":
        began = time.perf_counter()
        write_tree_atomic(scratch / EXAMPLE.stem, generate(EXAMPLE, ("numpy", "c")).files)
        folder = scratch / EXAMPLE.stem
        print(f"generated {EXAMPLE.name} with the numpy and c backends into {folder} "
              f"({time.perf_counter() - began:.1f} s)")
    folder = Path(folder) if folder is not None else ROOT / "generated" / EXAMPLE.stem
    k = load_kernels(folder, backend)
    if hasattr(k, "build"):
        began = time.perf_counter()
        k.build()
        if not k.compiled():
            raise SystemExit(f"bench/sweep.py: the C kernels of {folder} did not build: {k.BUILD_ERROR}")
        k.set_threads(1)  # the serial run on one core, as each worker (module docstring)
        path = (getattr(k, "BUILD_INFO", None) or {}).get("path", "?")
        print(f"C library: {path} (built or found in the cache in {time.perf_counter() - began:.1f} s)")
    return folder, k


def same(a, b) -> bool:
    return (np.array_equal(a.index, b.index) and np.array_equal(a.feasible, b.feasible)
            and a.evaluations == b.evaluations and a.gave_up == b.gave_up)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=1_000_000, help="samples N [1e6]")
    ap.add_argument("--chunk-size", type=int, default=10_000, help=f"samples per task, a multiple of {BLOCK} [1e4]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kernels", default=None, metavar="DIR",
                    help="generated module folder [generated/planar3r_regrasp; with --backend c: generated afresh]")
    ap.add_argument("--backend", default="numpy", choices=("numpy", "c"),
                    help="numpy [default] or c (the compiled kernels, built before the clock runs)")
    ap.add_argument("--smax", default="grid", choices=("grid", "certified"),
                    help="the adaptive check's slope bound [grid; certified: hours at N = 1e6, see above]")
    ap.add_argument("--repeats", type=int, default=1, help="rounds of (s), (2), (1), interleaved; best of [1]")
    args = ap.parse_args(argv)
    import distributed

    box = load_spec(EXAMPLE).regrasp
    with tempfile.TemporaryDirectory(prefix="nhgen-bench-sweep-") as scratch:
        folder, k = kernels(args.kernels, args.backend, Path(scratch))
        bench(k, box, folder, args, distributed)


def bench(k, box, folder, args, distributed):
    """The three ways, ``args.repeats`` rounds, and the ratios (module docstring)."""
    began_all = time.perf_counter()
    n, chunk = args.n, args.chunk_size
    print(f"N = {n} samples, chunk {chunk} ({-(-n // chunk)} chunks), seed {args.seed}, S_max {args.smax}, "
          f"kernels {folder} [{args.backend}]; dask {distributed.__version__}, numpy {np.__version__}, {os.cpu_count()} CPUs")
    print(f"load before: {uptime()}")

    with contextlib.ExitStack() as stack:
        clusters = {}
        for workers in (2, 1):  # both started first, so the rounds below interleave the three ways
            began = time.perf_counter()
            cluster = stack.enter_context(local_cluster(workers))  # the command's own recipe
            warm = SweepOptions(scheduler=cluster.scheduler_address, chunk_size=BLOCK)
            feasibility_search(k, box.lower, box.upper, n_samples=BLOCK * workers, seed=args.seed + 1,
                               max_steps=1, smax=args.smax, sweep=warm)  # every worker imports the kernels
            clients = stack.enter_context(distributed.Client(cluster))
            clusters[workers] = (cluster.scheduler_address, clients)
            print(f"cluster of {workers}: start + warm-up {time.perf_counter() - began:.1f} s")
        best = {}
        reference = None
        for round_ in range(1, args.repeats + 1):
            for label, sweep, client in (("s", SweepOptions(serial=True, chunk_size=chunk), None),
                                         *((w, SweepOptions(scheduler=a, chunk_size=chunk), c)
                                           for w, (a, c) in clusters.items())):
                t, c, r = run(k, box, n, args.seed, sweep, args.smax, client)
                reference = reference or r
                if not same(r, reference):
                    raise SystemExit(f"({label}): the feasible set differs from the serial run")
                name = "serial   " if label == "s" else f"{label} worker{'s' if label > 1 else ' '}"
                print(f"round {round_} ({label}) {name} {t:8.2f} s wall {c:8.2f} s CPU ({r.worker_cpu_seconds:7.2f} "
                      f"in chunks)  {n / t:6.0f} checks/s  {len(r.index)} feasible  [{uptime()}]")
                if label not in best or t < best[label][0]:
                    best[label] = (t, c, r.worker_cpu_seconds)
    (t_s, c_s, k_s), (t_2, c_2, _), (t_1, c_1, k_1) = best["s"], best[2], best[1]
    speedup, overhead = t_s / t_2, (t_1 - t_s) / t_s
    print(f"\nbest of {args.repeats} rounds (all runs identical to the serial feasible set):")
    print(f"CPU seconds (client + workers' processes): (1) over (s) {100 * (c_1 - c_s) / c_s:+.1f} %, "
          f"(2) over (s) {100 * (c_2 - c_s) / c_s:+.1f} %; in chunks only, (1) over (s) {100 * (k_1 - k_s) / k_s:+.1f} %")
    print(f"speed-up ts/t2 = {speedup:.2f}x (target >= 1.7: {'met' if speedup >= 1.7 else 'NOT met'})")
    print(f"scheduling overhead (t1 - ts)/ts = {100 * overhead:+.1f} % (target <= 5 %: "
          f"{'met' if overhead <= 0.05 else 'NOT met'})")
    print(f"load after: {uptime()}; the whole bench took {time.perf_counter() - began_all:.1f} s")


if __name__ == "__main__":
    main()
