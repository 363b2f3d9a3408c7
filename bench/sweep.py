"""SKIP's Algorithm 1 at scale through gen.sweep: `python bench/sweep.py [-n N] [--chunk-size C]`.

N samples of the example's box Σ (examples/planar3r_regrasp.yaml, its committed kernels, or
``--kernels DIR --backend c``) drawn and checked (adaptive check, ε_p = 1e-3, SKIP's defaults)
three ways, in the same run:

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
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout

from gen.planners.skip import feasibility_search  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402
from gen.spec import load_spec  # noqa: E402
from gen.sweep import BLOCK, SweepOptions, local_cluster  # noqa: E402


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=10).stdout.strip()
    except OSError:
        return "uptime unavailable: load " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def run(k, box, n, seed, sweep, client=None):
    """(wall s, CPU s of this process + of the workers' processes, result)."""
    workers_before = client.run(time.process_time) if client else {}
    cpu, began = time.process_time(), time.perf_counter()
    r = feasibility_search(k, box.lower, box.upper, n_samples=n, seed=seed, sweep=sweep)
    wall, cpu = time.perf_counter() - began, time.process_time() - cpu
    if client:
        after = client.run(time.process_time)
        cpu += sum(after[w] - workers_before[w] for w in after if w in workers_before)
    return wall, cpu, r


def same(a, b) -> bool:
    return (np.array_equal(a.index, b.index) and np.array_equal(a.feasible, b.feasible)
            and a.evaluations == b.evaluations and a.gave_up == b.gave_up)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=1_000_000, help="samples N [1e6]")
    ap.add_argument("--chunk-size", type=int, default=10_000, help=f"samples per task, a multiple of {BLOCK} [1e4]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kernels", default=str(ROOT / "generated" / "planar3r_regrasp"), help="generated module folder")
    ap.add_argument("--backend", default="numpy", help="numpy [default] or c (built on first use)")
    ap.add_argument("--repeats", type=int, default=1, help="rounds of (s), (2), (1), interleaved; best of [1]")
    args = ap.parse_args(argv)
    import distributed

    box = load_spec(ROOT / "examples" / "planar3r_regrasp.yaml").regrasp
    k = load_kernels(args.kernels, args.backend)
    if hasattr(k, "build"):
        k.build()
    n, chunk = args.n, args.chunk_size
    print(f"N = {n} samples, chunk {chunk} ({-(-n // chunk)} chunks), seed {args.seed}, kernels {args.kernels} "
          f"[{args.backend}]; dask {distributed.__version__}, numpy {np.__version__}, {os.cpu_count()} CPUs")
    print(f"load before: {uptime()}")

    with contextlib.ExitStack() as stack:
        clusters = {}
        for workers in (2, 1):  # both started first, so the rounds below interleave the three ways
            began = time.perf_counter()
            cluster = stack.enter_context(local_cluster(workers))  # the command's own recipe
            warm = SweepOptions(scheduler=cluster.scheduler_address, chunk_size=BLOCK)
            feasibility_search(k, box.lower, box.upper, n_samples=BLOCK * workers, seed=args.seed + 1,
                               max_steps=1, sweep=warm)  # every worker imports the kernels
            clients = stack.enter_context(distributed.Client(cluster))
            clusters[workers] = (cluster.scheduler_address, clients)
            print(f"cluster of {workers}: start + warm-up {time.perf_counter() - began:.1f} s")
        best = {}
        reference = None
        for round_ in range(1, args.repeats + 1):
            for label, sweep, client in (("s", SweepOptions(serial=True, chunk_size=chunk), None),
                                         *((w, SweepOptions(scheduler=a, chunk_size=chunk), c)
                                           for w, (a, c) in clusters.items())):
                t, c, r = run(k, box, n, args.seed, sweep, client)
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
    print(f"load after: {uptime()}")


if __name__ == "__main__":
    main()
