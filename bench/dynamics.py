"""Derivation time of a 6-axis arm (PUMA 560 from DH data): this checkout against a baseline, same run.

    python bench/dynamics.py [--baseline 1f6452f] [--timeout 300] [--cpu 0] [--only NAME,…]
                             [--variants puma560,puma560_symbolic_zeros] [--json FILE]

What is timed, per configuration, each in a fresh interpreter pinned to one core (CPU
seconds of the child, stage by stage):

- ``derive``: ``dh_arm(rows, links, **options)`` — M, C, G, friction, tool pose, Jacobian,
  computed-torque law (symbolic parameters: every non-zero length, COM coordinate, mass and
  inertia entry; ``symbolic_zeros``: the zero lengths and COM coordinates as well);
- ``module``: ``dynamics_module`` (the eight kernels' IR, T = ½ q̇ᵀ M q̇ included);
- ``cse``: ``gen.emit.render.module_bodies`` (one CSE per kernel, shared by the backends);
- ``numpy``, ``casadi``: printing each backend's source from those bodies.

Configurations: ``new`` is this checkout's default (``method="fast"``; its derive stage is
split further, :data:`gen.dynamics.bodyjac.STAGES`); ``base`` and ``base_trig0`` are the
baseline revision's ``dh_arm`` — exported with ``git archive``, run by the same interpreter —
with its default options and with ``trig_ops=0`` (no trigsimp: the fastest of its options to
derive). A run past ``--timeout`` CPU seconds of the child (``/proc``; on a shared machine CPU time is
the figure that load does not inflate) is stopped and reported as "> N s", N the CPU seconds
it had used (interpreter start and imports included), with the stages it finished. The PUMA's rows are made here from this checkout's
:mod:`gen.dynamics.presets` and handed to both trees as plain data. ``uptime`` is printed
before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_BASELINE = "1f6452f"  # the dynamics layer before the fast path
STAGE_NAMES = ("derive", "module", "cse", "numpy", "casadi")
CONFIGS = {  # name: (tree, options)
    "new": ("this", {}),
    "base": ("baseline", {}),
    "base_trig0": ("baseline", {"trig_ops": 0}),
}
VARIANTS = ("puma560", "puma560_symbolic_zeros")


def load() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "load average: %.2f, %.2f, %.2f" % os.getloadavg()


def export_revision(revision: str, into: Path) -> Path:
    archive = into / "baseline.tar"
    with open(archive, "wb") as fh:
        subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", revision], stdout=fh, check=True)
    tree = into / "baseline"
    tree.mkdir()
    with tarfile.open(archive) as tar:
        tar.extractall(tree, filter="data")
    archive.unlink()
    return tree


def puma_rows(symbolic_zeros: bool):
    """The preset's rows as plain data: numbers stay numbers (parameters), sympy constants → str."""
    sys.path.insert(0, str(ROOT))
    from gen.dynamics.presets import puma560_rows

    def plain(v):
        return v if isinstance(v, (int, float)) else str(v)

    rows, links = puma560_rows(symbolic_zeros)
    return ([{"a": plain(r.a), "alpha": plain(r.alpha), "d": plain(r.d), "com": [plain(c) for c in r.com]}
             for r in rows],
            [{"mass": plain(lk.mass), "inertia": [plain(v) for v in lk.inertia]} for lk in links])


# -- the child: one configuration, stage by stage ------------------------------------------

def worker(tree: str, payload: str) -> None:
    sys.path.insert(0, tree)
    import sympy

    from gen.dynamics import DH, SpatialLink, dh_arm, dynamics_module
    from gen.emit.render import module_bodies, render_files

    job = json.loads(payload)

    def value(v):
        return sympy.sympify(v) if isinstance(v, str) else v

    rows = [DH(a=value(r["a"]), alpha=value(r["alpha"]), d=value(r["d"]), com=tuple(value(c) for c in r["com"]))
            for r in job["rows"]]
    links = [SpatialLink(value(lk["mass"]), tuple(value(v) for v in lk["inertia"])) for lk in job["links"]]
    options = dict(job["options"])
    split = {}
    if job["split"]:
        options["times"] = split
    clock = time.process_time

    def report(stage, seconds, **extra):
        print(json.dumps({"stage": stage, "cpu": seconds, **extra}), flush=True)

    t = clock()
    arm = dh_arm(rows, links, **options)
    report("derive", clock() - t, split=split, params=len(arm.params))
    t = clock()
    module = dynamics_module("puma560", arm)
    report("module", clock() - t)
    t = clock()
    bodies = module_bodies(module)
    report("cse", clock() - t, temporaries=sum(len(b.temporaries) for b in bodies[1].values()))
    for backend in ("numpy", "casadi"):
        t = clock()
        files = render_files(module, backend, bodies)
        report(backend, clock() - t, chars=sum(len(text) for text in files.values()))


# -- the parent ------------------------------------------------------------------------------

def child_cpu(pid: int) -> float:
    """User + system CPU seconds of a running process (Linux ``/proc``; 0 where unreadable)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


def run(tree: Path, rows, links, options, split, timeout, cpu, scratch: Path, wall_limit: float):
    """``({stage: record}, finished, child CPU seconds)`` of one configuration in a child
    interpreter; past ``timeout`` CPU seconds (or ``wall_limit`` wall seconds) the child is
    killed, its CPU time still counted."""
    payload = json.dumps({"rows": rows, "links": links, "options": options, "split": split})
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", str(tree), payload]
    pin = (lambda: os.sched_setaffinity(0, {cpu})) if cpu is not None and cpu >= 0 else None
    out_path, err_path = scratch / "stdout.txt", scratch / "stderr.txt"
    with open(out_path, "w") as out, open(err_path, "w") as err:
        child = subprocess.Popen(command, stdout=out, stderr=err, preexec_fn=pin)
        start = time.perf_counter()
        try:
            while True:
                pid, status, usage = os.wait4(child.pid, os.WNOHANG)
                if pid:
                    finished = os.waitstatus_to_exitcode(status) == 0
                    if not finished:
                        raise RuntimeError(f"{tree}: the worker failed:\n{err_path.read_text()}")
                    break
                if child_cpu(child.pid) > timeout or time.perf_counter() - start > wall_limit:
                    child.kill()
                    _, _, usage = os.wait4(child.pid, 0)
                    finished = False
                    break
                time.sleep(0.2)
        except BaseException:
            if child.poll() is None:
                child.kill()
                child.wait()
            raise
    records = {}
    for line in out_path.read_text().splitlines():
        if line.startswith("{"):
            record = json.loads(line)
            records[record["stage"]] = record
    return records, finished, usage.ru_utime + usage.ru_stime


def cell(records, stage):
    return f"{records[stage]['cpu']:.2f}" if stage in records else "—"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help=f"git revision (default {DEFAULT_BASELINE})")
    parser.add_argument("--timeout", type=float, default=300.0,
                        help="CPU seconds of the child per configuration (default 300)")
    parser.add_argument("--wall-limit", type=float, default=3600.0,
                        help="wall seconds per configuration whatever the CPU time (default 3600)")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin the children to (default 0; -1: none)")
    parser.add_argument("--only", default="", help="comma-separated configurations (new, base, base_trig0)")
    parser.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated, of {', '.join(VARIANTS)}")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args(argv)
    if args.worker:
        worker(*args.worker)
        return 0
    configs = [c for c in CONFIGS if not args.only or c in args.only.split(",")]
    variants = [v for v in args.variants.split(",") if v]
    print("load before:", load(), flush=True)
    results = []
    with tempfile.TemporaryDirectory(prefix="nhgen-bench-dyn-") as scratch:
        trees = {"this": ROOT}
        if any(CONFIGS[c][0] == "baseline" for c in configs):
            trees["baseline"] = export_revision(args.baseline, Path(scratch))
        for variant in variants:
            rows, links = puma_rows(variant.endswith("symbolic_zeros"))
            for config in configs:
                tree, options = CONFIGS[config]
                start = time.perf_counter()
                records, finished, child_cpu = run(trees[tree], rows, links, options, tree == "this",
                                                   args.timeout, args.cpu, Path(scratch), args.wall_limit)
                wall = time.perf_counter() - start
                total = sum(r["cpu"] for r in records.values())
                results.append({"variant": variant, "config": config, "options": options, "finished": finished,
                                "wall": wall, "cpu_total": total, "child_cpu": child_cpu, "stages": records})
                shown = f"{total:.1f}" if finished else f"> {child_cpu:.0f} (stopped after {wall:.0f} s wall)"
                print(f"{variant:24} {config:11} " + " ".join(f"{s}={cell(records, s)}" for s in STAGE_NAMES)
                      + f"  total CPU s: {shown}", flush=True)
                if "derive" in records and records["derive"].get("split"):
                    print(" " * 37 + "derive split: " + ", ".join(
                        f"{k}={v:.2f}" for k, v in records["derive"]["split"].items()), flush=True)
    print("load after:", load(), flush=True)
    print()
    print("| arm | configuration | derive | module | cse | numpy | casadi | total CPU s | base / new |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for variant in variants:
        new = next((r for r in results if r["variant"] == variant and r["config"] == "new"), None)
        for r in (r for r in results if r["variant"] == variant):
            total = f"{r['cpu_total']:.1f}" if r["finished"] else f"> {r['child_cpu']:.0f} (stopped)"
            if new and new["finished"] and r is not new:
                ratio = (f"{r['cpu_total'] / new['cpu_total']:.0f}×" if r["finished"]
                         else f"> {r['child_cpu'] / new['cpu_total']:.0f}×")
            else:
                ratio = ""
            print(f"| {variant} | {r['config']} | " + " | ".join(cell(r["stages"], s) for s in STAGE_NAMES)
                  + f" | {total} | {ratio} |")
    if args.json:
        args.json.write_text(json.dumps({"load": load(), "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
