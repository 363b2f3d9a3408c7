"""Generation time of the regrasp kernels: the spatial PUMA 560 example against the planar 3-R
one, same run: `python bench/regrasp_generation.py [--repeat 1]`.

Each example is generated in a fresh interpreter (CPU seconds of the child, stage by stage;
on a shared machine CPU time is the figure that load does not inflate):

- ``arm``: the arm's M, C, G, friction, tool pose and Jacobian (the spatial path's torques come
  from the Newton–Euler recursion, :mod:`gen.dynamics.newton_euler`, but the arm is built whole) (``gen.dynamics.presets.puma560``
  with symbolic parameters, every non-zero length, COM coordinate, mass and inertia entry; the
  planar example's ``planar_arm``);
- ``motion``: the regrasp motion's definitions (:func:`gen.regrasp.spatial.spatial_regrasp_motion`,
  :func:`gen.regrasp.regrasp_motion`);
- ``psi``: Ψ, ∂Ψ/∂λ and the other kernels' IR (:func:`gen.regrasp.spatial_constraints.spatial_regrasp_module`,
  :func:`gen.regrasp.regrasp_module`);
- ``cse``: :func:`gen.emit.render.module_bodies` (one CSE per kernel, shared by the backends; the
  spatial kernels carry their definitions through and CSE their outputs only);
- ``numpy``, ``casadi``: printing each backend's source.

The total is what ``nhgen generate`` of the example costs beyond interpreter start and
imports (the ``imports`` column). The ratio spatial/planar says what the 6-axis arm costs over
the planar path of the same kind. ``uptime`` is printed before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGES = ("imports", "arm", "motion", "psi", "cse", "numpy", "casadi")
EXAMPLES = {"spatial": "examples/puma560_regrasp.yaml", "planar": "examples/planar3r_regrasp.yaml"}

CHILD = r"""
import json, sys, time
t = time.process_time()
times = {}
def stage(name):
    global t
    now = time.process_time()
    times[name] = now - t
    t = now
from gen.spec import load_spec
from gen.emit.render import module_bodies, render_files
spec = load_spec(sys.argv[1])
r = spec.regrasp
stage("imports")
if r.preset is not None:
    from gen.dynamics import presets
    from gen.regrasp.spatial import dh_chain_points, spatial_regrasp_motion
    from gen.regrasp.spatial_constraints import spatial_regrasp_module
    arm = getattr(presets, r.preset)(gravity=r.gravity)
    rows, _ = getattr(presets, r.preset + "_rows")()
    stage("arm")
    motion = spatial_regrasp_motion(arm, r.task, dh_chain_points(rows, arm), rows=rows, **r.options)
    stage("motion")
    module = spatial_regrasp_module(spec.name, motion)
else:
    from gen.dynamics import Link, planar_arm
    from gen.regrasp import regrasp_module, regrasp_motion
    arm = planar_arm([Link(*link) for link in r.links], gravity=r.gravity)
    stage("arm")
    motion = regrasp_motion(arm, r.task, **r.options)
    stage("motion")
    module = regrasp_module(spec.name, motion)
stage("psi")
bodies = module_bodies(module)
stage("cse")
sizes = {}
for backend in ("numpy", "casadi"):
    files = render_files(module, backend, bodies)
    sizes[backend] = sum(len(text) for text in files.values())
    stage(backend)
print(json.dumps({"times": times, "sizes": sizes, "constraints": len(module.constants["CONSTRAINTS"]),
                  "sigma": len(module.constants["SIGMA"])}))
"""


def load() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "load average: %.2f, %.2f, %.2f" % os.getloadavg()


def run(spec: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", CHILD, str(ROOT / spec)], capture_output=True, text=True,
                         cwd=str(ROOT), env=env)
    if out.returncode != 0:
        raise SystemExit(f"{spec}: the child failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs per example; the best total is reported")
    parser.add_argument("--json", help="also write the results to this file")
    args = parser.parse_args(argv)
    print(f"load before: {load()}")
    results = {}
    for name, spec in EXAMPLES.items():
        runs = [run(spec) for _ in range(args.repeat)]
        results[name] = min(runs, key=lambda r: sum(v for k, v in r["times"].items() if k != "imports"))
    print(f"load after:  {load()}")
    print(f"{'':8s}" + "".join(f"{s:>9s}" for s in STAGES) + f"{'total':>9s}  Ψ entries  σ   source (numpy)")
    for name, r in results.items():
        t = r["times"]
        total = sum(v for k, v in t.items() if k != "imports")
        r["total"] = total
        print(f"{name:8s}" + "".join(f"{t[s]:9.2f}" for s in STAGES) + f"{total:9.2f}  {r['constraints']:9d}"
              f"  {r['sigma']:2d}  {r['sizes']['numpy'] / 1e6:.2f} MB")
    ratio = results["spatial"]["total"] / results["planar"]["total"]
    print(f"spatial / planar total: {ratio:.1f}x; spatial total {results['spatial']['total']:.1f} s CPU "
          f"(the issue's bound: 60 s)")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
