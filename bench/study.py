"""The reconstruction study on gen.sweep, serial against two workers: `python bench/study.py [--seeds S] [--steps K] [--runs R]`.

A small study of examples/harmonic_on_plane.yaml's object (the committed numpy kernels of
generated/harmonic_on_plane/): noise levels 0 and 0.003 × ``--seeds`` (default 4) seeds = 8
explorations of ``--steps`` samples (default 20 000, dt = 0.001) in ``--runs`` grasps (default
2: the turned object's kernels are generated into a temporary folder first, not timed), each
fitted at N = 5, 7, 9 × λ = 0, 0.002, 0.05, GCV — the shape of `nhgen study`'s defaults.

Two ways, in the same run:

- (s) serial: every exploration in this process (no dask), one BLAS thread (as every chunk
  runs: gen.reconstruct.blas);
- (2) the command's own LocalCluster of 2 worker processes, 1 thread each, one exploration per
  task; started (and each worker made to load the kernels by a one-exploration warm-up)
  before the clock runs, its start-up printed apart.

The rows of (2) must be bit-identical to (s) (checked). ``--repeats R`` runs R rounds of (s)
and (2) in turn and takes the best of each. The load (`uptime`) is printed before, after
and with every run.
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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout

from gen.reconstruct.rotate import axis_rotation, turned_kernels  # noqa: E402
from gen.reconstruct.study import StudyGrid, run_study  # noqa: E402
from gen.runtime import load_kernels  # noqa: E402
from gen.sweep import SweepOptions, local_cluster  # noqa: E402

TRUE = {(0, 0): 1.0, (1, 0): 0.4, (2, 0): 0.1}  # examples/harmonic_on_plane.yaml's object (orthonormal)
TURNS = (("x", 90.0), ("y", 90.0))  # nhgen explore --runs: run 2, run 3


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=10).stdout.strip()
    except OSError:
        return "uptime unavailable: load " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4, help="seeds per noise level [4: 8 explorations]")
    ap.add_argument("--steps", type=int, default=20_000, help="samples per exploration [20000]")
    ap.add_argument("--runs", type=int, default=2, choices=(1, 2, 3), help="grasps per exploration [2]")
    ap.add_argument("--repeats", type=int, default=1, help="rounds of (s), (2), interleaved; best of [1]")
    args = ap.parse_args(argv)
    import distributed

    k = load_kernels(ROOT / "generated" / "harmonic_on_plane")
    grid = StudyGrid(noises=(0.0, 0.003), seeds=args.seeds, degrees=(5, 7, 9), lambdas=(0.0, 0.002, 0.05, "gcv"),
                     steps=args.steps, dt=0.001, runs=args.runs)
    print(f"{grid.tasks} explorations of {grid.steps} samples in {grid.runs} run(s), "
          f"{len(grid.degrees) * len(grid.lambdas)} fits each; dask {distributed.__version__}, {os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory(prefix="nhgen-bench-study-") as work, contextlib.ExitStack() as stack:
        shape = {"coefficients": [(l, s, f) for (l, s), f in TRUE.items()]}
        began = time.perf_counter()
        turned = [(axis_rotation(a, d), turned_kernels(shape, axis_rotation(a, d), f"turn{j}", work))
                  for j, (a, d) in enumerate(TURNS[:grid.runs - 1], start=2)]
        print(f"turned kernels generated in {time.perf_counter() - began:.1f} s (not timed below)")
        print(f"load before: {uptime()}")
        began = time.perf_counter()
        cluster = stack.enter_context(local_cluster(2))  # the command's own recipe
        warm = StudyGrid(noises=(0.0,), seeds=2, degrees=(2,), lambdas=(0.0,), steps=200, dt=0.001, runs=grid.runs)
        run_study(k, TRUE, warm, turned=turned, sweep=SweepOptions(scheduler=cluster.scheduler_address))
        print(f"cluster of 2: start + warm-up {time.perf_counter() - began:.1f} s")
        best, reference = {}, None
        for round_ in range(1, args.repeats + 1):
            for label, sweep in (("s", SweepOptions(serial=True)), ("2", SweepOptions(scheduler=cluster.scheduler_address))):
                began = time.perf_counter()
                study = run_study(k, TRUE, grid, turned=turned, sweep=sweep)
                wall = time.perf_counter() - began
                reference = reference or study
                if study.rows != reference.rows:
                    raise SystemExit(f"({label}): the rows differ from the serial run")
                name = "serial   " if label == "s" else "2 workers"
                print(f"round {round_} ({label}) {name} {wall:7.2f} s wall, {wall / grid.tasks:5.2f} s per exploration  "
                      f"[{uptime()}]")
                best[label] = min(best.get(label, wall), wall)
    failed = sum(1 for r in reference.rows if r.note)
    print(f"\nbest of {args.repeats}: serial {best['s']:.2f} s, 2 workers {best['2']:.2f} s, "
          f"speed-up {best['s'] / best['2']:.2f}x; rows bit-identical ({len(reference.rows)} fits, {failed} failed)")
    print(f"load after: {uptime()}")


if __name__ == "__main__":
    main()
