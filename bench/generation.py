"""Generation time of every bundled example: this checkout against a baseline revision, same run.

    python bench/generation.py [--baseline 432afc0] [--repeat 3] [--cpu 0] [--only a,b] [--json FILE]

For each ``examples/*.yaml``: ``python cli.py generate EXAMPLE -o TMP -q`` (the command a user
runs, interpreter start and imports included, default backends numpy + casadi) by this
checkout and by the baseline revision — exported with ``git archive`` into a temporary folder,
so both run from the same interpreter on the same machine, one after the other, pinned to
one core (``--cpu``; ``os.sched_setaffinity``). Per example and generator: the best of
``--repeat`` wall times and CPU times (user + system of the child), the ratio baseline / now,
and whether the two generators wrote the same bytes (files that differ are listed).

Everything is written under one temporary folder, removed at the end; ``--json`` also writes
the figures. ``uptime``'s load is printed before and after: on a shared machine the wall
times are only as good as the load allows, the CPU times less affected.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_BASELINE = "432afc0"  # the merge base before generation was made fast


def load() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        one, five, fifteen = os.getloadavg()
        return f"load average: {one:.2f}, {five:.2f}, {fifteen:.2f}"


def export_revision(revision: str, into: Path) -> Path:
    """The tree of ``revision`` of this repository, unpacked into ``into`` (git archive)."""
    archive = into / "baseline.tar"
    with open(archive, "wb") as fh:
        subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", revision], stdout=fh, check=True)
    tree = into / "baseline"
    tree.mkdir()
    with tarfile.open(archive) as tar:
        tar.extractall(tree, filter="data")
    archive.unlink()
    return tree


def run_once(tree: Path, example: Path, out: Path, cpu: int | None):
    """(wall seconds, CPU seconds) of one ``cli.py generate`` by the checkout at ``tree``."""
    shutil.rmtree(out, ignore_errors=True)
    command = [sys.executable, str(tree / "cli.py"), "generate", str(example), "-o", str(out), "-q"]
    pin = (lambda: os.sched_setaffinity(0, {cpu})) if cpu is not None else None
    start = time.perf_counter()
    child = subprocess.Popen(command, cwd=tree, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             preexec_fn=pin)
    try:
        _, status, usage = os.wait4(child.pid, 0)
    except BaseException:  # interrupted: do not leave the generation running
        child.kill()
        child.wait()
        raise
    wall = time.perf_counter() - start
    stderr = child.stderr.read().decode(errors="replace")
    child.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{tree.name}: generating {example.name} failed:\n{stderr}")
    return wall, usage.ru_utime + usage.ru_stime


def tree_files(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and "__pycache__" not in p.parts}


def compare(a: Path, b: Path) -> list[str]:
    """Files that differ (or exist on one side only) between two output folders."""
    fa, fb = tree_files(a), tree_files(b)
    return sorted(name for name in fa.keys() | fb.keys() if fa.get(name) != fb.get(name))


def warm_up(tree: Path, scratch: Path, cpu) -> None:
    """One generation per tree first, so both have their bytecode caches (``__pycache__``,
    git-ignored) and a warm page cache before anything is timed."""
    run_once(tree, ROOT / "examples" / "chained_form.yaml", scratch / "warm", cpu)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help=f"git revision to compare with (default {DEFAULT_BASELINE})")
    parser.add_argument("--repeat", type=int, default=3, help="runs per example and generator; best is kept (default 3)")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin the runs to (default 0; -1: no pinning)")
    parser.add_argument("--only", default="", help="comma-separated example names (default: all)")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # so the temporary folder is removed
    cpu = None if args.cpu < 0 else args.cpu
    examples = sorted((ROOT / "examples").glob("*.yaml"))
    if args.only:
        wanted = {n.strip() for n in args.only.split(",") if n.strip()}
        examples = [e for e in examples if e.stem in wanted]
    before = load()
    print(f"load before: {before}")
    results = []
    with tempfile.TemporaryDirectory(prefix="nhgen-bench-generation-") as tmp:
        scratch = Path(tmp)
        baseline = export_revision(args.baseline, scratch)
        trees = {"now": ROOT, "baseline": baseline}
        for tree in trees.values():
            warm_up(tree, scratch, cpu)
        for example in examples:
            row = {"example": example.stem}
            outs = {}
            for label, tree in trees.items():
                walls, cpus = [], []
                for _ in range(args.repeat):
                    out = scratch / f"out-{label}"
                    wall, cpu_s = run_once(tree, example, out, cpu)
                    walls.append(wall)
                    cpus.append(cpu_s)
                outs[label] = scratch / f"kept-{label}"
                shutil.rmtree(outs[label], ignore_errors=True)
                shutil.move(str(scratch / f"out-{label}"), outs[label])
                row[label] = {"wall": min(walls), "cpu": min(cpus), "walls": walls, "cpus": cpus}
            row["differing_files"] = compare(outs["now"], outs["baseline"])
            results.append(row)
            print(f"  {example.stem}: now {row['now']['wall']:.2f} s, baseline {row['baseline']['wall']:.2f} s",
                  flush=True)
    after = load()
    print(f"load after:  {after}\n")
    print(f"`cli.py generate EXAMPLE -q` (numpy + casadi), best of {args.repeat}, "
          f"{'pinned to core ' + str(cpu) if cpu is not None else 'not pinned'}; baseline {args.baseline}\n")
    print("| example | now wall s | now CPU s | baseline wall s | baseline CPU s | wall ratio | CPU ratio | same output |")
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for row in results:
        now, base = row["now"], row["baseline"]
        same = "yes" if not row["differing_files"] else "no: " + ", ".join(row["differing_files"])
        print(f"| {row['example']} | {now['wall']:.2f} | {now['cpu']:.2f} | {base['wall']:.2f} | {base['cpu']:.2f} "
              f"| {base['wall'] / now['wall']:.1f}× | {base['cpu'] / now['cpu']:.1f}× | {same} |")
    total_now = sum(r["now"]["wall"] for r in results)
    total_base = sum(r["baseline"]["wall"] for r in results)
    print(f"| **total** | **{total_now:.1f}** | | **{total_base:.1f}** | | **{total_base / total_now:.1f}×** | | |")
    slowest = max(results, key=lambda r: r["now"]["wall"])
    print(f"\nslowest now: {slowest['example']} {slowest['now']['wall']:.2f} s wall")
    if args.json:
        args.json.write_text(json.dumps({"baseline": args.baseline, "repeat": args.repeat, "cpu": cpu,
                                         "load_before": before, "load_after": after, "results": results},
                                        indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
